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

from ..errors import SceneError
from ..method.conductance import ENGINE_LAWS
from ..files.series import differing_keys, scene_keys
from . import bed_geometry, stability
from .scene_schema import (BY_EFFECT, DEFAULTS, EFFECTS, MAX_CLASSES, OPTIONAL, SCHEMA, allowed,
                           allowed_text, key_value, size_classes, sphere_mass)

#: most DEM steps of one run (fill to the last reference period): at 1e-6 s
#: of computing per step, the smallest drum's, a run of more would take
#: over 11 days; more than this is a time.dt far too small for the times asked
MAX_STEPS = 10**12


GRAVITY = 9.81   # m/s^2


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
    _check_keys(scene)
    _check_classes(scene["particles"])
    _check_lifters(scene)
    _check_effects(scene)
    scene["derived"] = derived = _derive(scene)
    _check_steps(scene, derived)
    _check_period(scene, derived)
    _check_replicate(scene)
    bed_geometry.check_fill(scene, derived)
    stability.check_dem_step(scene, derived)
    if "conduction" in scene["scene"]["effects"]:
        stability.check_thermal_step(scene, derived)
    return scene


def _check_keys(scene):
    """Every section and key known, the defaults filled in, every value of
    its type and within its range (SceneError)."""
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
                    effect is not None and effect not in scene["scene"]["effects"])
                    or (f"{section}.{key}" == "particles.radius" and "classes" in got)):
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
                                 f"be {allowed_text(ok, unit)}")


def _check_effects(scene):
    """The effects known and consistent with the laws and the spin-up
    (SceneError)."""
    effects = scene["scene"]["effects"]
    for e in effects:
        if e not in EFFECTS:
            raise SceneError(f"unknown effect {e!r} in scene.effects; known: {', '.join(EFFECTS)}")
    law = scene["thermal"]["conductance_law"]
    if "conduction" in effects and law not in ENGINE_LAWS:
        raise SceneError(f"thermal.conductance_law = {law!r} with the effect conduction: YADE's "
                         f"heat engine conducts by {' or '.join(ENGINE_LAWS)} only; leave "
                         "conduction out of scene.effects (the recording then holds the "
                         f"{law} law's conductances, from the overlaps), or record with yade "
                         f"and replay with `extrapolate run --law {law}`")
    if "wall_conduction" in effects:
        if "conduction" not in effects:
            raise SceneError("the effect wall_conduction needs conduction (the heat engine)")
        if scene["thermal"]["conductance_law"] != "yade":
            raise SceneError(f"thermal.conductance_law = "
                             f"{scene['thermal']['conductance_law']!r} has no limit against a "
                             "wall (a body of infinite radius): wall_conduction needs 'yade'")
    if key_value(scene, "thermal.initial") == "uniform" and "wall_conduction" not in effects:
        raise SceneError("thermal.initial = 'uniform' with no wall_conduction in scene.effects: "
                         "nothing would conduct; use 'halves' (hot and cold), or add "
                         "wall_conduction (a heated shell)")
    if key_value(scene, "particles.contact_law") == "linear" and "rolling_resistance" in effects:
        raise SceneError("the effect rolling_resistance is the Hertz-Mindlin law's rolling "
                         "moment: particles.contact_law = 'linear' has none")
    if "rotation" in effects and scene["time"]["spin_up"] < 1:
        raise SceneError("time.spin_up must be at least 1 rotation before the recorded "
                         f"period starts, got {scene['time']['spin_up']}")


def _check_classes(p):
    """particles.classes: radius or classes, not both; each class a table
    {radius > 0 m, fraction > 0}, radii distinct, fractions summing to 1,
    at least one particle each."""
    if "classes" not in p:
        return
    if "radius" in p:
        raise SceneError("give particles.radius (one size) or particles.classes (a size "
                         "mixture), not both")
    classes = p["classes"]
    if not 1 <= len(classes) <= MAX_CLASSES:
        raise SceneError(f"particles.classes must list 1 to {MAX_CLASSES} size classes, got "
                         f"{len(classes)} (a continuous distribution: bin it into classes)")
    for k, c in enumerate(classes):
        if not isinstance(c, dict) or set(c) != {"radius", "fraction"}:
            raise SceneError(f"particles.classes[{k}] must be a table of radius (m) and "
                             f"fraction, got {c!r}")
        for key in ("radius", "fraction"):
            v = c[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                    or v <= 0:
                raise SceneError(f"particles.classes[{k}].{key} must be a finite number > 0, "
                                 f"got {v!r}")
            c[key] = float(v)
    radii = [c["radius"] for c in classes]
    if len(set(radii)) < len(radii):
        raise SceneError(f"particles.classes: radii {radii} repeat one (a class is one radius)")
    total = sum(c["fraction"] for c in classes)
    if abs(total - 1) > 1e-9:
        raise SceneError(f"particles.classes: the fractions sum to {total}, not 1")
    for (r, n) in size_classes({"particles": p}):
        if n < 1:
            raise SceneError(f"particles.classes: the class of radius {r} m gets no particle of "
                             f"{p['count']} ({p.get('fraction_by', 'volume')} fractions)")


def _check_lifters(scene):
    """drum.lifters N >= 1 needs drum.lifter_height, at most half the drum's
    radius; lifter keys without lifters are refused."""
    d = scene["drum"]
    if not d.get("lifters", 0):
        extra = [k for k in ("lifter_height", "lifter_thermal") if k in d]
        if extra:
            raise SceneError(f"drum.{extra[0]} without drum.lifters >= 1")
        return
    if "lifter_height" not in d:
        raise SceneError("missing scene key drum.lifter_height (m), needed by drum.lifters")
    if d["lifter_height"] > 0.5 * d["radius"]:
        raise SceneError(f"drum.lifter_height = {d['lifter_height']} m is more than half the "
                         f"drum radius {d['radius']} m")


def _steps(seconds, dt):
    return int(round(seconds / dt))


def _derive(scene):
    p, t, d = scene["particles"], scene["time"], scene["drum"]
    dt, period = t["dt"], d["rotation_period"]
    classes = size_classes(scene)
    volume = sum(n * (4 / 3 * math.pi * r ** 3) for r, n in classes)
    tau_steps = _steps(t["tau"] * period, dt)
    out = {
        "angular_velocity": 2 * math.pi / period,            # rad/s
        "settle_steps": _steps(t["settle"], dt),
        "spin_up_steps": _steps(t["spin_up"] * period, dt),
        "tau_steps": tau_steps,
        "tau": tau_steps * dt,                               # s
        "record_steps": tau_steps * t["recorded_periods"],   # [t0, t1]
        "fill_fraction": volume / 0.6 / (math.pi * d["radius"] ** 2 * d["length"]),
    }
    if len(classes) == 1:
        mass = sphere_mass(p, p["radius"])
        out.update(particle_mass=mass,                       # kg
                   heat_capacity=mass * p["specific_heat"])  # J/K
    else:
        out["classes"] = [{"radius": r, "count": n,          # m, particles
                           "heat_capacity": sphere_mass(p, r) * p["specific_heat"]}   # J/K
                          for r, n in classes]
    return out


def _key(scene, dotted):
    section, key = dotted.split(".")
    return scene[section][key]


def _check_steps(scene, derived):
    """A run of more than MAX_STEPS DEM steps is a step far too small."""
    steps = (derived["settle_steps"] + derived["spin_up_steps"] + derived["record_steps"]
             + derived["tau_steps"] * scene["time"]["reference_periods"])
    if steps > MAX_STEPS:
        periods = {"time.recorded_periods": derived["record_steps"],
                   "time.reference_periods":
                   derived["tau_steps"] * scene["time"]["reference_periods"]}
        key = max(periods, key=periods.get)
        if steps - periods[key] <= MAX_STEPS and scene["time"][key.split(".")[1]] > 1000:
            raise SceneError(f"{key} = {_key(scene, key)} makes the run {steps:.3g} DEM steps "
                             f"of {scene['time']['dt']} s, more than {MAX_STEPS:.0e}: far too "
                             "many periods")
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


#: a twin's or a replicate's perturbation is below this fraction of the
#: smallest radius: a nudge that chaos amplifies (1e-7 m in every measure
#: here), not a displacement that makes overlaps the DEM cannot take
PERTURBATION_LIMIT = 0.01


def _check_replicate(scene):
    """A twin's or a replicate's perturbation is a nudge (below
    PERTURBATION_LIMIT of the smallest radius); a replicate (perturbed at
    the bed) is moved and decorrelated, by whole lifter spacings;
    time.decorrelate is a replicate's alone (SceneError)."""
    t = scene["time"]
    smallest = min(r for r, n in size_classes(scene) if n)
    if t["perturbation"] >= PERTURBATION_LIMIT * smallest:
        raise SceneError(f"time.perturbation = {t['perturbation']:g} m: a twin or a replicate "
                         f"is nudged, below {PERTURBATION_LIMIT:.0%} of the smallest radius "
                         f"({smallest:g} m; 1e-7 m is what docs/trust.md measures with), not "
                         "moved into overlaps the DEM cannot take")
    d = t.get("decorrelate", 0)
    if t["perturb_at"] == "bed" and not (t["perturbation"] > 0 and d > 0):
        raise SceneError("time.perturb_at = \"bed\" makes a replicate: give time.perturbation "
                         "> 0 m and time.decorrelate > 0 periods (3 make its recorded periods "
                         "independent samples, docs/trust.md section 18)")
    if d and t["perturb_at"] != "bed":
        raise SceneError(f"time.decorrelate = {d} periods runs a replicate's perturbed bed "
                         "before t0: give time.perturb_at = \"bed\" (and time.perturbation)")
    if d and not bed_geometry.whole_spacings(scene, d):
        fit = bed_geometry.decorrelation(scene, d)
        raise SceneError(f"time.decorrelate = {d} periods of {t['tau']} rotations turns the drum "
                         f"by {d * t['tau']:g} rotations, not a whole number of its "
                         f"{scene['drum']['lifters']} lifters' spacing: the replicate's periods "
                         "would start with the lifters where the others' do not (its seams "
                         "would pair beds at two angles)"
                         + (f": give time.decorrelate = {fit}" if fit else ""))


def to_json(scene):
    """The scene as JSON text (stored in every recording)."""
    return json.dumps(scene, sort_keys=True)


#: time keys that change nothing before t0: runs that differ only by these
#: share a saved bed
AFTER_T0 = ("tau", "recorded_periods", "reference_periods", "sample_every", "position_every",
            "perturbation", "perturb_at", "twin", "decorrelate")


#: what else acts from t0 only: the initial temperatures and the heated shell
FROM_T0 = {"thermal": ("initial",), "wall": ("temperature", "conductivity"),
           "drum": ("lifter_thermal",)}


def twin_refused(sc, recorded):
    """Why a twin from the state at t1 with the scene `sc` is refused (its
    recording's scene `recorded`, JSON text; "" for none stored), or None."""
    ours, theirs = scene_keys(to_json(sc)), scene_keys(recorded)
    keys = differing_keys(ours, theirs)
    if theirs and keys:
        return (f"its scene differs in {', '.join(keys)}: a twin runs the saved state's scene "
                "and takes only time.reference_periods, perturbation, perturb_at and twin")
    return None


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
