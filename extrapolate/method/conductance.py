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


def paper(r1, r2, k1, k2, overlap):
    """The seed paper's law (Haydar et al. 2023, Eq. 2; LIGGGHTS' ``fix
    heat/gran/conduction`` with ``contact_area overlap``): H = 4 k1 k2 /
    (k1 + k2) sqrt(A), A = pi rc^2 the area of the circle where the two
    spheres intersect at the recorded overlap (:func:`lens_radius_squared`,
    the area LIGGGHTS computes from the centres' distance).  The geometric
    lens, not Hertz's pi R* overlap (half of it for small overlaps), because
    it is the area the paper's code conducted through.  0 where either
    conductivity is 0."""
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where((k1 > 0) & (k2 > 0), 4 * k1 * k2 / (k1 + k2), 0.0)
    return mean * np.sqrt(np.pi * lens_radius_squared(r1, r2, overlap))


#: the laws, by the name a scene gives in thermal.conductance_law
LAWS = {"yade": yade, "kern": kern, "paper": paper}
#: the laws YADE's heat engine has (useKernMethod); the others are the
#: toolkit's, computed from the recorded overlaps
ENGINE_LAWS = ("yade", "kern")
#: the laws that conduct through the contact's area, which a softened DEM
#: makes too large (the stiffness correction, :func:`stiffness_factor`)
AREA_LAWS = ("kern", "paper")


def stiffness_factor(young_dem, poisson_dem, young, poisson, exponent=1.5):
    """The factor on a recorded overlap that gives the overlap of the real
    material at the same contact force: (E*_dem / E*)^(1 / exponent), E* =
    E / (1 - nu^2) of like spheres, the force growing as overlap^exponent
    (1.5 Hertz's, 1 a linear spring): LIGGGHTS' ``area_correction``, on the
    overlap before the area.  young in Pa.  An enduring contact holds the
    same force in either material; an impact does not (the real one is
    shorter and shallower: docs/scenes.md)."""
    soft = young_dem / (1 - poisson_dem ** 2)
    real = young / (1 - poisson ** 2)
    return float((soft / real) ** (1 / exponent))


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
