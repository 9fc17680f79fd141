"""Scene files (TOML): the rotating drum, its particles and what to simulate.

A scene names the effects it calls for; the YADE script builds exactly the
engines those effects need.  Everything here is pure Python so that bad input
is refused, with a message naming the key, before any DEM step, and so that it
can be tested without YADE.  Units: SI (m, s, kg, K, Pa, W).
"""
from __future__ import annotations

import copy
import json
import math
import tomllib

import numpy as np

from ..method.conductance import LAWS, conductance, wall_conductance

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
        "perturb_at": (str, "", ("t0", "t1")),
        "twin": (int, "", ">= 0"),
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


def _allowed_text(spec, unit):
    if isinstance(spec, tuple):
        return "one of " + ", ".join(repr(c) for c in spec)
    return (f"in {spec}" if spec[0] in "([" else spec) + (f" {unit}" if unit else "")


#: keys a scene may leave out, with the value they then take.
#: time.perturbation: every particle is moved by a random vector of this
#: length at t0, after the hot and cold halves are set (a twin run, the
#: yardstick of chaos; 0: none)
#: time.perturb_at: when ("t0", or "t1": after the recorded period, so that
#: the twin's reference periods start where the extrapolation starts);
#: time.twin: which of independent perturbation vectors (0, 1, 2, ...);
#: time.recorded_periods: R consecutive periods of length tau recorded in
#: [t0, t1] (t1 = t0 + R tau), each with its boundary state, for an
#: extrapolation that chains them
#: thermal.initial: T(t0) as hot and cold halves (the paper's case), or the
#: whole bed at thermal.cold_temperature ("uniform": a bed heated through the shell)
DEFAULTS = {"time.perturbation": 0.0, "time.perturb_at": "t0", "time.twin": 0,
            "time.recorded_periods": 1, "thermal.initial": "halves"}
#: keys a scene may leave out and that then stay out (so that the scenes,
#: recordings and saved beds made before the key existed keep their text),
#: with the value they stand for: read them with :func:`key_value`
OPTIONAL = {"particles.contact_law": "hertz_mindlin"}
#: keys needed only by an effect: the shell's temperature (K) and
#: conductivity (W/(m K)) by wall_conduction (the end caps stay adiabatic)
BY_EFFECT = {"wall.temperature": "wall_conduction", "wall.conductivity": "wall_conduction"}

#: most DEM steps of one run (fill to the last reference period): at 1e-6 s
#: of computing per step, the smallest drum's, a run of more would take
#: over 11 days; more than this is a time.dt far too small for the times asked
MAX_STEPS = 10**12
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
#: lattice spacing of the initial fill, in diameters
FILL_SPACING = 1.05
GRAVITY = 9.81   # m/s^2


def key_value(scene, name):
    """The value of the key `name` ("section.key") of a validated scene,
    OPTIONAL's where the scene leaves it out."""
    section, key = name.split(".")
    return scene[section].get(key, OPTIONAL.get(name))


class SceneError(ValueError):
    """A scene that cannot be run, with the reason."""


def load(path, overrides=None):
    """Read, override and validate a scene file; returns a plain dict.

    overrides : {"section.key": value} applied before validation (yade-batch
    table columns and command-line ``section.key=value`` use this).
    """
    try:
        with open(path, "rb") as f:
            scene = tomllib.load(f)
    except FileNotFoundError:
        raise SceneError(f"scene file {path} not found") from None
    except IsADirectoryError:
        raise SceneError(f"scene file {path} is a folder: give a .toml file") from None
    except OSError as e:
        raise SceneError(f"scene file {path}: cannot be read ({e.strerror or e})") from None
    except UnicodeDecodeError:
        raise SceneError(f"scene file {path} is not text (a TOML file is UTF-8 text)") from None
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"scene file {path}: {e}") from None
    return validate(apply_overrides(scene, overrides or {}))


def apply_overrides(scene, overrides):
    scene = copy.deepcopy(scene)
    for name, value in overrides.items():
        if "." not in name:
            raise SceneError(f"override {name!r}: expected section.key")
        section, key = name.split(".", 1)
        if section not in SCHEMA or key not in SCHEMA[section]:
            raise SceneError(f"override {name!r}: unknown scene key")
        scene.setdefault(section, {})[key] = value
    return scene


def parse_value(text):
    """A command-line override value: TOML syntax (numbers, "strings", [lists])."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def validate(scene):
    """Check every key, type and limit; returns the scene with derived values
    under ``derived`` (seconds, step counts, capacities).  Raises SceneError."""
    for section in scene:
        if section not in SCHEMA and section != "derived":
            raise SceneError(f"unknown scene section [{section}]")
    for name, value in DEFAULTS.items():
        section, key = name.split(".")
        if isinstance(scene.get(section), dict):
            scene[section].setdefault(key, value)
    for section, keys in SCHEMA.items():
        got = scene.get(section)
        if got is None:
            raise SceneError(f"missing scene section [{section}]")
        for key in got:
            if key not in keys:
                raise SceneError(f"unknown scene key {section}.{key}")
        for key, (typ, unit, ok) in keys.items():
            effect = BY_EFFECT.get(f"{section}.{key}")
            if key not in got and (f"{section}.{key}" in OPTIONAL or (
                    effect is not None and effect not in scene["scene"]["effects"])):
                continue
            if key not in got:
                raise SceneError(f"missing scene key {section}.{key}"
                                 + (f" ({unit})" if unit else "")
                                 + (f", needed by the effect {effect}" if effect else ""))
            v = got[key]
            if typ is float and isinstance(v, int) and not isinstance(v, bool):
                v = got[key] = float(v)
            if not isinstance(v, typ) or isinstance(v, bool):
                raise SceneError(f"scene key {section}.{key} must be {typ.__name__}, got {v!r}")
            if typ is float and not math.isfinite(v):
                raise SceneError(f"scene key {section}.{key} must be finite, got {v!r}")
            if ok is not None and not allowed(v, ok):
                raise SceneError(f"scene key {section}.{key} = {v!r}"
                                 + (f" {unit}" if unit else "") + " is out of range: it must "
                                 f"be {_allowed_text(ok, unit)}")
    effects = scene["scene"]["effects"]
    for e in effects:
        if e not in EFFECTS:
            raise SceneError(f"unknown effect {e!r} in scene.effects; known: {', '.join(EFFECTS)}")
    if "wall_conduction" in effects:
        if "conduction" not in effects:
            raise SceneError("the effect wall_conduction needs conduction (the heat engine)")
        if scene["thermal"]["conductance_law"] != "yade":
            raise SceneError(f"thermal.conductance_law = "
                             f"{scene['thermal']['conductance_law']!r} has no limit against a "
                             "wall (a body of infinite radius): wall_conduction needs 'yade'")
    if key_value(scene, "particles.contact_law") == "linear" and "rolling_resistance" in effects:
        raise SceneError("the effect rolling_resistance is the Hertz-Mindlin law's rolling "
                         "moment: particles.contact_law = 'linear' has none")
    if "rotation" in effects and scene["time"]["spin_up"] < 1:
        raise SceneError("time.spin_up must be at least 1 rotation before the recorded "
                         f"period starts, got {scene['time']['spin_up']}")
    scene["derived"] = derived = _derive(scene)
    _check_steps(scene, derived)
    _check_period(scene, derived)
    _check_fill(scene, derived)
    _check_dem_step(scene, derived)
    if "conduction" in effects:
        _check_thermal_step(scene, derived)
    return scene


def _steps(seconds, dt):
    return int(round(seconds / dt))


def _derive(scene):
    p, t, d = scene["particles"], scene["time"], scene["drum"]
    dt, period = t["dt"], d["rotation_period"]
    volume = 4 / 3 * math.pi * p["radius"] ** 3
    mass = p["density"] * volume
    tau_steps = _steps(t["tau"] * period, dt)
    return {
        "particle_mass": mass,                               # kg
        "heat_capacity": mass * p["specific_heat"],          # J/K
        "angular_velocity": 2 * math.pi / period,            # rad/s
        "settle_steps": _steps(t["settle"], dt),
        "spin_up_steps": _steps(t["spin_up"] * period, dt),
        "tau_steps": tau_steps,
        "tau": tau_steps * dt,                               # s
        "record_steps": tau_steps * t["recorded_periods"],   # [t0, t1]
        "fill_fraction": p["count"] * volume / 0.6 / (math.pi * d["radius"] ** 2 * d["length"]),
    }


def lattice_sites(scene):
    """(M, 3) float, m: the loose lattice the drum is filled from, lowest first.

    A cubic lattice of spacing FILL_SPACING diameters inside the cylinder
    (axis z from 0 to length, centred on x = y = 0), keeping one radius plus a
    gap from the wall and the end caps."""
    r, R, L = scene["particles"]["radius"], scene["drum"]["radius"], scene["drum"]["length"]
    s = FILL_SPACING * 2 * r
    inner = R - r * (1 + 2 * (FILL_SPACING - 1)) - _facet_sag(scene)
    g = np.arange(-inner, inner + 1e-12, s)
    z = np.arange(r * FILL_SPACING, L - r * FILL_SPACING + 1e-12, s)
    X, Y, Z = np.meshgrid(g, g, z, indexing="ij")
    sites = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    sites = sites[np.hypot(sites[:, 0], sites[:, 1]) <= inner]
    return sites[np.lexsort((sites[:, 0], sites[:, 2], sites[:, 1]))]


def _facet_sag(scene):
    """How far the polygonal drum wall comes inside the ideal circle, m."""
    return scene["drum"]["radius"] * (1 - math.cos(math.pi / scene["drum"]["segments"]))


def _check_steps(scene, derived):
    """A run of more than MAX_STEPS DEM steps is a step far too small."""
    steps = (derived["settle_steps"] + derived["spin_up_steps"] + derived["record_steps"]
             + derived["tau_steps"] * scene["time"]["reference_periods"])
    if steps > MAX_STEPS:
        raise SceneError(f"time.dt = {scene['time']['dt']} s makes the run {steps:.3g} DEM "
                         f"steps (settle, spin-up, recorded and reference periods), more than "
                         f"{MAX_STEPS:.0e}: a step far too small for the times asked")


def _check_period(scene, derived):
    """The recorded period must last at least one DEM step and hold at
    least one contact sample."""
    t, steps = scene["time"], derived["tau_steps"]
    if steps < 1:
        raise SceneError(f"time.tau = {t['tau']} rotations is {t['tau'] * scene['drum']['rotation_period']:.3g} s, "
                         f"shorter than one DEM step (time.dt = {t['dt']} s)")
    if "conduction" in scene["scene"]["effects"] and t["sample_every"] > steps:
        raise SceneError(f"time.sample_every = {t['sample_every']} DEM steps is longer than the "
                         f"recorded period time.tau ({steps} steps): not one contact sample")


def _check_fill(scene, derived):
    n = scene["particles"]["count"]
    r, R, L = scene["particles"]["radius"], scene["drum"]["radius"], scene["drum"]["length"]
    if 2 * r * FILL_SPACING > L - 2 * r:
        raise SceneError(f"particles of radius {r} m do not fit a drum {L} m long")
    sites = len(lattice_sites(scene))
    if sites < n:
        raise SceneError(f"the fill does not fit the drum: {n} particles of radius {r} m, "
                         f"room for {sites} in the initial lattice of a drum of radius {R} m "
                         f"and length {L} m")
    if derived["fill_fraction"] > 0.9:
        raise SceneError(f"the settled bed would fill {derived['fill_fraction']:.0%} of the drum "
                         "(at most 90%)")


def rayleigh_time(scene):
    """Rayleigh time step of the particles, s."""
    p = scene["particles"]
    shear = p["young"] / (2 * (1 + p["poisson"]))
    return math.pi * p["radius"] * math.sqrt(p["density"] / shear) / (0.1631 * p["poisson"] + 0.8766)


def _check_dem_step(scene, derived):
    limit = RAYLEIGH_FRACTION * rayleigh_time(scene)
    dt = scene["time"]["dt"]
    if dt > limit:
        raise SceneError(f"time.dt = {dt} s is above the DEM stability limit {limit:.3g} s "
                         f"({RAYLEIGH_FRACTION} x the Rayleigh time)")


def max_conductance(scene):
    """Upper bound of one contact's conductance, W/K, for the scene's law:
    two of its spheres at the largest overlap assumed."""
    p = scene["particles"]
    r, k = p["radius"], p["conductivity"]
    return float(conductance(r, r, k, k, 2 * r * MAX_RELATIVE_OVERLAP,
                             scene["thermal"]["conductance_law"]))


def rolling_stiffness(scene):
    """Rolling stiffness (N m/rad) of the elastic-plastic rolling model,
    k_r = 2.25 k_n mu_r^2 R*^2 (Ai et al. 2011), with the Hertz normal
    stiffness k_n at an overlap of 1e-3 radii between two of the scene's
    spheres (R* = r / 2, E* = E / (2 (1 - nu^2)))."""
    p = scene["particles"]
    r_eff = p["radius"] / 2
    e_eff = p["young"] / (2 * (1 - p["poisson"] ** 2))
    kn = 2 * e_eff * math.sqrt(r_eff * 1e-3 * p["radius"])
    return 2.25 * kn * p["rolling_friction"] ** 2 * r_eff ** 2


def outside_drum(x, scene):
    """(N,) bool: the particles (centres x (N, 3), m) outside the drum's
    cylinder (radius, 0 <= z <= length) or at a non-finite position."""
    r = np.hypot(x[:, 0], x[:, 1])
    z = x[:, 2]
    return ~(np.isfinite(r) & np.isfinite(z)) | (r > scene["drum"]["radius"]) | (z < 0) | \
        (z > scene["drum"]["length"])


def shell_conductance(scene):
    """Conductance of one sphere-shell contact, W/K (0 without wall_conduction)."""
    if "wall_conduction" not in scene["scene"]["effects"]:
        return 0.0
    p, w = scene["particles"], scene["wall"]
    return float(wall_conductance(p["radius"], p["conductivity"], w["conductivity"], 0.0))


def _check_thermal_step(scene, derived):
    dt = scene["time"]["dt"]
    # a sphere against the shell touches two facets at most
    total = MAX_COORDINATION * max_conductance(scene) + 2 * shell_conductance(scene)
    limit = THERMAL_FRACTION * derived["heat_capacity"] / total
    if dt > limit:
        raise SceneError(f"time.dt = {dt} s is above the explicit heat-conduction limit "
                         f"{limit:.3g} s (C / ({MAX_COORDINATION} H_max + 2 H_wall)); the "
                         "heat engine would break the maximum principle")


def to_json(scene):
    """The scene as JSON text (stored in every recording)."""
    return json.dumps(scene, sort_keys=True)


#: time keys that change nothing before t0: runs that differ only by these
#: share a saved bed
AFTER_T0 = ("tau", "recorded_periods", "reference_periods", "sample_every", "position_every",
            "perturbation", "perturb_at", "twin")


#: what else acts from t0 only: the initial temperatures and the heated shell
FROM_T0 = {"thermal": ("initial",), "wall": ("temperature", "conductivity")}


def bed_key(sc):
    """What fixes the spun-up bed: the scene but its derived values, AFTER_T0
    and FROM_T0 (and the effect wall_conduction, which starts at t0)."""
    s = {k: v for k, v in sc.items() if k not in ("derived", "time")}
    s["time"] = {k: v for k, v in sc["time"].items() if k not in AFTER_T0}
    for section, keys in FROM_T0.items():
        s[section] = {k: v for k, v in s[section].items() if k not in keys}
    s["scene"] = dict(s["scene"], effects=[e for e in s["scene"]["effects"]
                                           if e != "wall_conduction"])
    return json.dumps(s, sort_keys=True)
