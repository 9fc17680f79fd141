"""The scene file's schema: every key, its type, unit and range, the keys
an effect needs, those a scene may leave out; and what the keys say about
the particles (their size classes, a sphere's mass).  Pure Python: a scene
is checked against it before any DEM step.  Units: SI (m, s, kg, K, Pa, W).
"""
from __future__ import annotations

import math

import numpy as np

from ..method.conductance import LAWS


EFFECTS = ("gravity", "rotation", "rolling_resistance", "conduction", "wall_conduction")


#: the contact laws: Hertz-Mindlin with restitution (YADE's
#: Law2_ScGeom_MindlinPhys_Mindlin), or linear elastic-frictional
#: (Law2_ScGeom_FrictPhys_CundallStrack: normal stiffness from young and the
#: radii, shear stiffness = poisson x normal, no damping: elastic collisions)
CONTACT_LAWS = ("hertz_mindlin", "linear")


#: every key: section -> key -> (type, unit, allowed values or None): a
#: bound "> 0", ">= 1", an interval "(-1, 0.5)" (brackets inclusive), or
#: a tuple of choices
SCHEMA = {
    "scene": {
        "name": (str, "", None),
        "effects": (list, "", None),
        "seed": (int, "", None),
    },
    "particles": {
        "count": (int, "", ">= 1"),
        "radius": (float, "m", "> 0"),
        "density": (float, "kg/m^3", "> 0"),
        "young": (float, "Pa", "> 0"),
        "poisson": (float, "", "(-1, 0.5)"),
        "friction": (float, "", ">= 0"),
        "rolling_friction": (float, "", ">= 0"),
        "restitution": (float, "", "(0, 1]"),
        "conductivity": (float, "W/(m K)", "> 0"),
        "specific_heat": (float, "J/(kg K)", "> 0"),
        "contact_law": (str, "", CONTACT_LAWS),
        "classes": (list, "", None),
        "fraction_by": (str, "", ("number", "volume")),
    },
    "wall": {
        "friction": (float, "", ">= 0"),
        "restitution": (float, "", "(0, 1]"),
        "young": (float, "Pa", "> 0"),
        "poisson": (float, "", "(-1, 0.5)"),
        "temperature": (float, "K", "> 0"),
        "conductivity": (float, "W/(m K)", ">= 0"),
    },
    "drum": {
        "radius": (float, "m", "> 0"),
        "length": (float, "m", "> 0"),
        "rotation_period": (float, "s", "> 0"),
        "segments": (int, "", "[8, 10000]"),
        "lifters": (int, "", "[0, 64]"),
        "lifter_height": (float, "m", "> 0"),
        "lifter_thermal": (str, "", ("wall", "adiabatic")),
    },
    "thermal": {
        "hot_temperature": (float, "K", "> 0"),
        "cold_temperature": (float, "K", "> 0"),
        "conductance_law": (str, "", tuple(LAWS)),
        "initial": (str, "", ("halves", "uniform")),
    },
    "time": {
        "dt": (float, "s", "> 0"),
        "settle": (float, "s", ">= 0"),
        "spin_up": (float, "rotations", ">= 0"),
        "tau": (float, "rotations", "> 0"),
        "recorded_periods": (int, "", ">= 1"),
        "sample_every": (int, "DEM steps", ">= 1"),
        "position_every": (int, "DEM steps", ">= 1"),
        "reference_periods": (int, "", ">= 0"),
        "perturbation": (float, "m", ">= 0"),
        "perturb_at": (str, "", ("t0", "t1", "bed")),
        "twin": (int, "", ">= 0"),
        "decorrelate": (int, "periods", ">= 0"),
    },
}


def allowed(v, spec) -> bool:
    """Whether the value v is within `spec` (see SCHEMA)."""
    if isinstance(spec, tuple):
        return v in spec
    if spec[0] in "([":
        low, high = (float(x) for x in spec[1:-1].split(","))
        return ((low <= v) if spec[0] == "[" else (low < v)) and (
            (v <= high) if spec[-1] == "]" else (v < high))
    op, bound = spec.split()
    return v >= float(bound) if op == ">=" else v > float(bound)


def allowed_text(spec, unit):
    if isinstance(spec, tuple):
        return "one of " + ", ".join(repr(c) for c in spec)
    return (f"in {spec}" if spec[0] in "([" else spec) + (f" {unit}" if unit else "")


#: keys a scene may leave out, with the value they then take.
#: time.perturbation: every particle is moved by a random vector of this
#: length at t0, after the hot and cold halves are set (a twin run, the
#: yardstick of chaos; 0: none)
#: time.perturb_at: when ("t0", or "t1": after the recorded period, so that
#: the twin's reference periods start where the extrapolation starts; or
#: "bed": the spun-up bed, time.decorrelate periods before t0, a replicate
#: whose recorded periods are a sample of the flow's of their own);
#: time.twin: which of independent perturbation vectors (0, 1, 2, ...);
#: time.recorded_periods: R consecutive periods of length tau recorded in
#: [t0, t1] (t1 = t0 + R tau), each with its boundary state, for an
#: extrapolation that chains them
#: thermal.initial: T(t0) as hot and cold halves (the paper's case), or the
#: whole bed at thermal.cold_temperature ("uniform": a bed heated through the shell)
DEFAULTS = {"time.perturbation": 0.0, "time.perturb_at": "t0", "time.twin": 0,
            "time.recorded_periods": 1, "thermal.initial": "halves"}


#: time.decorrelate: periods of tau run from the spun-up bed perturbed
#: (time.perturb_at = "bed") before t0: how far a replicate is from the others
#: when its recording starts (docs/trust.md section 18: 3 make its periods
#: independent samples)
#: keys a scene may leave out and that then stay out (so that the scenes,
#: recordings and saved beds made before the key existed keep their text),
#: with the value they stand for: read them with :func:`key_value`
OPTIONAL = {"particles.contact_law": "hertz_mindlin", "particles.classes": None,
            "particles.fraction_by": "volume", "drum.lifters": 0, "drum.lifter_height": None,
            "drum.lifter_thermal": "wall", "time.decorrelate": 0}


#: a size mixture: particles.classes, a list of {radius (m), fraction}
#: tables (fractions by particles.fraction_by, summing to 1), instead of
#: particles.radius; at most this many classes (each is paired within
#: itself: a continuous distribution is to be binned into a few classes)
MAX_CLASSES = 16


#: keys needed only by an effect: the shell's temperature (K) and
#: conductivity (W/(m K)) by wall_conduction (the end caps stay adiabatic)
BY_EFFECT = {"wall.temperature": "wall_conduction", "wall.conductivity": "wall_conduction"}


def key_value(scene, name):
    """The value of the key `name` ("section.key") of a validated scene,
    OPTIONAL's where the scene leaves it out."""
    section, key = name.split(".")
    return scene[section].get(key, OPTIONAL.get(name))


def size_classes(scene):
    """[(radius m, count), ...]: the scene's size classes (one for
    particles.radius), counts rounded to sum to particles.count (fractions
    by number, or by volume: count fractions proportional to fraction / r^3)."""
    p = scene["particles"]
    if "classes" not in p:
        return [(p["radius"], p["count"])]
    r = np.array([c["radius"] for c in p["classes"]])
    f = np.array([c["fraction"] for c in p["classes"]])
    if p.get("fraction_by", OPTIONAL["particles.fraction_by"]) == "volume":
        f = f / r ** 3
    want = p["count"] * f / f.sum()
    n = np.floor(want).astype(int)
    n[np.argsort(n - want)[:p["count"] - n.sum()]] += 1     # largest remainders
    return [(float(a), int(b)) for a, b in zip(r, n)]


def radius_range(scene):
    """(smallest, largest) radius, m."""
    radii = [r for r, _ in size_classes(scene)]
    return min(radii), max(radii)


def sphere_mass(p, r):
    """kg, of a sphere of radius r (m) of the particles' density."""
    volume = 4 / 3 * math.pi * r ** 3
    return p["density"] * volume
