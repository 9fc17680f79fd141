"""Sphere-sphere conductance laws, as YADE's ThermalEngine computes them,
and their limit against a wall.

Each law is a function of arrays: radii r1, r2 (m), conductivities k1, k2
(W/(m K)) and overlap (m) in, conductance H (W/K) out, with
d = r1 + r2 - overlap the distance between the centres.  A wall is a body
of infinite radius (:func:`wall_conductance`).
"""
from __future__ import annotations

import numpy as np


def yade(r1, r2, k1, k2, overlap):
    """YADE's default law: 2 (k1 + k2) r1 r2 / d."""
    d = r1 + r2 - overlap
    return 2 * (k1 + k2) * r1 * r2 / d


def lens_radius_squared(r1, r2, overlap):
    """rc^2 (m^2), rc the radius of the circle where the spheres intersect."""
    d = r1 + r2 - overlap
    x = (d * d - r2 * r2 + r1 * r1) / (2 * d)       # from centre 1 to the circle's plane
    return r1 * r1 - x * x


def kern(r1, r2, k1, k2, overlap):
    """Kern & Bland's lens law (YADE's useKernMethod): 2 (k1 + k2) rc^2 / d."""
    d = r1 + r2 - overlap
    return 2 * (k1 + k2) * lens_radius_squared(r1, r2, overlap) / d


#: the laws, by the name a scene gives in thermal.conductance_law
LAWS = {"yade": yade, "kern": kern}


def conductance(r1, r2, k1, k2, overlap, law="yade"):
    """H (W/K) of each contact under the law called `law`."""
    if law not in LAWS:
        raise ValueError(f"unknown conductance law {law!r}; choose one of {', '.join(LAWS)}")
    return LAWS[law](*(np.asarray(a, np.float64) for a in (r1, r2, k1, k2, overlap)))


def wall_conductance(r, k, k_wall, overlap, law="yade"):
    """H (W/K) of sphere-wall contacts: the law with the wall as a body of
    infinite radius and conductivity k_wall.  YADE's law tends to
    2 (k + k_wall) r; Kern's has no such limit (it falls as 1 / d with the
    centres' distance d), and is refused."""
    if law not in LAWS:
        raise ValueError(f"unknown conductance law {law!r}; choose one of {', '.join(LAWS)}")
    if law != "yade":
        raise ValueError(f"the {law} law has no limit against a wall (a body of infinite "
                         "radius): use the yade law with wall conduction")
    r, k, k_wall, overlap = (np.asarray(a, np.float64) for a in (r, k, k_wall, overlap))
    return 2 * (k + k_wall) * r * np.ones_like(overlap)
