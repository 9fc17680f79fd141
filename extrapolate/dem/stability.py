"""The stability limits a scene must keep: the DEM step against the
Rayleigh time, the explicit heat step against the largest conductances
(sphere-sphere and sphere-shell), and the rolling stiffness YADE takes for
every contact.  Units: s, W/K, N m/rad.
"""
from __future__ import annotations

import math

from ..errors import SceneError
from ..method.conductance import conductance, wall_conductance
from .scene_schema import radius_range, size_classes, sphere_mass


#: DEM step as a fraction of the Rayleigh time, above which a scene is refused.
#: Measured: the paper's drum (Hertz-Mindlin, restitution 0.2, r = 5 mm)
#: blew up in YADE within a second of rotation at dt = 1e-4 s (0.23 T_R) and
#: ran stably at 5e-5 s (0.115 T_R).
RAYLEIGH_FRACTION = 0.15


#: the explicit heat step is refused above this fraction of its limit
THERMAL_FRACTION = 1.0


#: most contacts a sphere has in a dense packing, and the largest overlap
#: (relative to the radius) assumed when bounding the conductance
MAX_COORDINATION = 12


MAX_RELATIVE_OVERLAP = 0.05


def rayleigh_time(scene):
    """Rayleigh time step of the (smallest) particles, s."""
    p = scene["particles"]
    shear = p["young"] / (2 * (1 + p["poisson"]))
    return math.pi * radius_range(scene)[0] * math.sqrt(p["density"] / shear) / (0.1631 * p["poisson"] + 0.8766)


def check_dem_step(scene, derived):
    limit = RAYLEIGH_FRACTION * rayleigh_time(scene)
    dt = scene["time"]["dt"]
    if dt > limit:
        raise SceneError(f"time.dt = {dt} s is above the DEM stability limit {limit:.3g} s "
                         f"({RAYLEIGH_FRACTION} x the Rayleigh time)")


def max_conductance(scene, radius=None):
    """Upper bound of one contact's conductance, W/K, for the scene's law:
    two of its spheres at the largest overlap assumed (a sphere of
    `radius`, m, against each class, if given)."""
    p = scene["particles"]
    k, law = p["conductivity"], scene["thermal"]["conductance_law"]
    if radius is None:
        radius = radius_range(scene)[1]
    return max(float(conductance(radius, r, k, k, 2 * min(radius, r) * MAX_RELATIVE_OVERLAP,
                                 law)) for r, _ in size_classes(scene))


def rolling_stiffness(scene):
    """Rolling stiffness (N m/rad) of the elastic-plastic rolling model,
    k_r = 2.25 k_n mu_r^2 R*^2 (Ai et al. 2011), with the Hertz normal
    stiffness k_n at an overlap of 1e-3 radii between two of the scene's
    (smallest) spheres (R* = r / 2, E* = E / (2 (1 - nu^2))): YADE takes
    one rolling stiffness for every contact."""
    p = scene["particles"]
    r = radius_range(scene)[0]
    r_eff = r / 2
    e_eff = p["young"] / (2 * (1 - p["poisson"] ** 2))
    kn = 2 * e_eff * math.sqrt(r_eff * 1e-3 * r)
    return 2.25 * kn * p["rolling_friction"] ** 2 * r_eff ** 2


def shell_conductance(scene, radius=None):
    """Conductance of one sphere-shell contact, W/K, of a sphere of `radius`
    (m; default the largest) (0 without wall_conduction)."""
    if "wall_conduction" not in scene["scene"]["effects"]:
        return 0.0
    p, w = scene["particles"], scene["wall"]
    if radius is None:
        radius = radius_range(scene)[1]
    return float(wall_conductance(radius, p["conductivity"], w["conductivity"], 0.0))


def check_thermal_step(scene, derived):
    dt = scene["time"]["dt"]
    # per size class: its heat capacity against its largest conductances (a
    # sphere against the shell touches two facets at most); the tightest
    p = scene["particles"]
    limit = min(THERMAL_FRACTION * (sphere_mass(p, r) * p["specific_heat"])
                / (MAX_COORDINATION * max_conductance(scene, r) + 2 * shell_conductance(scene, r))
                for r, _ in size_classes(scene))
    if dt > limit:
        raise SceneError(f"time.dt = {dt} s is above the explicit heat-conduction limit "
                         f"{limit:.3g} s (C / ({MAX_COORDINATION} H_max + 2 H_wall)); the "
                         "heat engine would break the maximum principle")
    # the shell's exchange, once every sample_every steps (the recorder's pace)
    n = scene["time"]["sample_every"]
    if "wall_conduction" in scene["scene"]["effects"] and n > 1:
        step = min(sphere_mass(p, r) * p["specific_heat"] / (2 * shell_conductance(scene, r))
                   for r, _ in size_classes(scene))
        if n * dt > THERMAL_FRACTION * step:
            raise SceneError(f"time.sample_every = {n}: the shell's exchange, once every "
                             f"{n} steps of {dt} s, is above its explicit limit {step:.3g} s "
                             "(C / (2 H_wall)): sample more often")
