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
from scipy.spatial import cKDTree

from ..errors import SceneError
from ..files.series import scene_keys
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
OPTIONAL = {"particles.contact_law": "hertz_mindlin", "particles.classes": None,
            "particles.fraction_by": "volume", "drum.lifters": 0, "drum.lifter_height": None,
            "drum.lifter_thermal": "wall"}
#: a size mixture: particles.classes, a list of {radius (m), fraction}
#: tables (fractions by particles.fraction_by, summing to 1), instead of
#: particles.radius; at most this many classes (each is paired within
#: itself: a continuous distribution is to be binned into a few classes)
MAX_CLASSES = 16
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
#: a size mixture's random fill: candidate places tried per particle, in batches
FILL_TRIES, FILL_BATCH = 20000, 100
GRAVITY = 9.81   # m/s^2


def key_value(scene, name):
    """The value of the key `name` ("section.key") of a validated scene,
    OPTIONAL's where the scene leaves it out."""
    section, key = name.split(".")
    return scene[section].get(key, OPTIONAL.get(name))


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
                                 f"be {_allowed_text(ok, unit)}")
    _check_classes(scene["particles"])
    _check_lifters(scene)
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


def lifter_plates(scene):
    """[(4, 3) m]: each lifter's corners, a flat plate in a plane through
    the axis (zero thickness: two facets), from inside the shell (its
    facets' mid-radius) to drum.lifter_height from the shell, along the whole
    length; lifter k at the angle 2 pi k / drum.lifters."""
    d = scene["drum"]
    n = d.get("lifters", 0)
    outer = d["radius"] * math.cos(math.pi / d["segments"])
    inner = d["radius"] - d.get("lifter_height") if n else outer
    plates = []
    for k in range(n):
        c, s = math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)
        plates.append(np.array([[outer * c, outer * s, 0.0], [inner * c, inner * s, 0.0],
                                [inner * c, inner * s, d["length"]],
                                [outer * c, outer * s, d["length"]]]))
    return plates


def clear_of_lifters(x, r, scene):
    """(N,) bool: spheres (centres x (N, 3) m, radii r m) farther than a
    tenth of their radius beyond touching from every lifter plate."""
    ok = np.ones(len(x), bool)
    for p in lifter_plates(scene):
        a, b = p[0, :2], p[1, :2]                   # the plate in the cross-section
        ab = b - a
        t = np.clip((x[:, :2] - a) @ ab / (ab @ ab), 0, 1)
        d = np.linalg.norm(x[:, :2] - (a + t[:, None] * ab), axis=1)
        ok &= d > 1.1 * np.broadcast_to(r, len(x))
    return ok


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


def _steps(seconds, dt):
    return int(round(seconds / dt))


def _mass(p, r):
    """kg, of a sphere of radius r (m) of the particles' density."""
    volume = 4 / 3 * math.pi * r ** 3
    return p["density"] * volume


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
        mass = _mass(p, p["radius"])
        out.update(particle_mass=mass,                       # kg
                   heat_capacity=mass * p["specific_heat"])  # J/K
    else:
        out["classes"] = [{"radius": r, "count": n,          # m, particles
                           "heat_capacity": _mass(p, r) * p["specific_heat"]}   # J/K
                          for r, n in classes]
    return out


def lattice_sites(scene):
    """(M, 3) float, m: the loose lattice the drum is filled from, lowest first.

    A cubic lattice of spacing FILL_SPACING diameters inside the cylinder
    (axis z from 0 to length, centred on x = y = 0), keeping one radius plus a
    gap from the wall and the end caps."""
    r, R, L = radius_range(scene)[1], scene["drum"]["radius"], scene["drum"]["length"]
    s = FILL_SPACING * 2 * r
    inner = R - r * (1 + 2 * (FILL_SPACING - 1)) - _facet_sag(scene)
    g = np.arange(-inner, inner + 1e-12, s)
    z = np.arange(r * FILL_SPACING, L - r * FILL_SPACING + 1e-12, s)
    X, Y, Z = np.meshgrid(g, g, z, indexing="ij")
    sites = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    sites = sites[np.hypot(sites[:, 0], sites[:, 1]) <= inner]
    return sites[np.lexsort((sites[:, 0], sites[:, 2], sites[:, 1]))]


def fill(scene, rng):
    """(sites (N, 3) m, radii (N,) m): where the particles start, loose,
    before they settle.  One size: the lowest sites of :func:`lattice_sites`,
    moved by up to 2 % of the radius at random (rng) to break the lattice's
    symmetry.  A size mixture: placed at random in the drum (rng), the
    largest first, each kept clear of the wall, the end caps and the others
    by a tenth of its radius: the classes mixed at random."""
    classes = size_classes(scene)
    if len(classes) == 1:
        r, n = classes[0]
        sites = free_sites(scene)[:n]
        return sites + rng.uniform(-0.02, 0.02, sites.shape) * r, np.full(n, r)
    radii = np.sort(np.repeat([r for r, _ in classes], [n for _, n in classes]))[::-1]
    R, L = scene["drum"]["radius"] - _facet_sag(scene), scene["drum"]["length"]
    x = np.empty((len(radii), 3))
    tree, m = None, 0       # the first m placed in a k-d tree, the rest checked one by one
    for k, r in enumerate(radii.tolist()):
        if k - m > max(64, m):
            tree, m = cKDTree(x[:k]), k
        gap, rho_max = 0.1 * r, R - 1.1 * r
        if rho_max <= 0 or L - 2.2 * r <= 0:
            raise SceneError(f"particles of radius {r} m do not fit a drum of radius "
                             f"{scene['drum']['radius']} m and length {L} m")
        for _ in range(FILL_TRIES // FILL_BATCH):
            rho = rho_max * np.sqrt(rng.uniform(size=FILL_BATCH))
            phi = rng.uniform(0, 2 * np.pi, FILL_BATCH)
            c = np.column_stack([rho * np.cos(phi), rho * np.sin(phi),
                                 rng.uniform(1.1 * r, L - 1.1 * r, FILL_BATCH)])
            # within reach: every placed sphere that could be too close
            near = (tree.query_ball_point(c, radii[0] + r + gap + 1e-9 * R) if tree is not None
                    else [[]] * len(c))
            for i in np.flatnonzero(clear_of_lifters(c, r, scene)).tolist():
                j = np.concatenate([np.asarray(near[i], np.int64), np.arange(m, k)])
                if np.all(np.linalg.norm(c[i] - x[j], axis=1) >= radii[j] + r + gap):
                    x[k] = c[i]
                    break
            else:
                continue
            break
        else:
            raise SceneError(f"the fill does not fit the drum: {k} of {len(radii)} particles "
                             f"placed, none more of radius {r} m in {FILL_TRIES} tries (a "
                             "larger drum, or fewer particles)")
    return x, radii


def free_sites(scene):
    """:func:`lattice_sites` clear of the lifters, lowest first."""
    sites = lattice_sites(scene)
    if scene["drum"].get("lifters", 0):
        sites = sites[clear_of_lifters(sites, radius_range(scene)[1], scene)]
    return sites


def _facet_sag(scene):
    """How far the polygonal drum wall comes inside the ideal circle, m."""
    return scene["drum"]["radius"] * (1 - math.cos(math.pi / scene["drum"]["segments"]))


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


def _check_fill(scene, derived):
    n = scene["particles"]["count"]
    r, R, L = radius_range(scene)[1], scene["drum"]["radius"], scene["drum"]["length"]
    if 2 * r * FILL_SPACING > L - 2 * r:
        raise SceneError(f"particles of radius {r} m do not fit a drum {L} m long")
    mixture = len(size_classes(scene)) > 1
    sites = free_sites(scene)
    if not mixture and len(sites) < n:
        raise SceneError(f"the fill does not fit the drum: {n} particles of radius {r} m, "
                         f"room for {len(sites)} in the initial lattice of a "
                         f"drum of radius {R} m and length {L} m")
    if derived["fill_fraction"] > 0.9:
        raise SceneError(f"the settled bed would fill {derived['fill_fraction']:.0%} of the drum "
                         "(at most 90%)")
    if mixture:
        fill(scene, np.random.default_rng(scene["scene"]["seed"]))     # raises if it does not


def rayleigh_time(scene):
    """Rayleigh time step of the (smallest) particles, s."""
    p = scene["particles"]
    shear = p["young"] / (2 * (1 + p["poisson"]))
    return math.pi * radius_range(scene)[0] * math.sqrt(p["density"] / shear) / (0.1631 * p["poisson"] + 0.8766)


def _check_dem_step(scene, derived):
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


def initial_temperatures(sc, x):
    """T(t0) (N,) K of spheres at x (N, 3) m: hot, the half of the particles
    on the left (smaller x), cold the rest (or the whole bed cold:
    thermal.initial = "uniform")."""
    th = sc["thermal"]
    if th["initial"] == "uniform":
        return np.full(len(x), th["cold_temperature"])
    return np.where(x[:, 0] < np.median(x[:, 0]), th["hot_temperature"], th["cold_temperature"])


def outside_drum(x, scene):
    """(N,) bool: the particles (centres x (N, 3), m) outside the drum's
    cylinder (radius, 0 <= z <= length) or at a non-finite position."""
    r = np.hypot(x[:, 0], x[:, 1])
    z = x[:, 2]
    return ~(np.isfinite(r) & np.isfinite(z)) | (r > scene["drum"]["radius"]) | (z < 0) | \
        (z > scene["drum"]["length"])


def shell_conductance(scene, radius=None):
    """Conductance of one sphere-shell contact, W/K, of a sphere of `radius`
    (m; default the largest) (0 without wall_conduction)."""
    if "wall_conduction" not in scene["scene"]["effects"]:
        return 0.0
    p, w = scene["particles"], scene["wall"]
    if radius is None:
        radius = radius_range(scene)[1]
    return float(wall_conductance(radius, p["conductivity"], w["conductivity"], 0.0))


def _check_thermal_step(scene, derived):
    dt = scene["time"]["dt"]
    # per size class: its heat capacity against its largest conductances (a
    # sphere against the shell touches two facets at most); the tightest
    p = scene["particles"]
    limit = min(THERMAL_FRACTION * (_mass(p, r) * p["specific_heat"])
                / (MAX_COORDINATION * max_conductance(scene, r) + 2 * shell_conductance(scene, r))
                for r, _ in size_classes(scene))
    if dt > limit:
        raise SceneError(f"time.dt = {dt} s is above the explicit heat-conduction limit "
                         f"{limit:.3g} s (C / ({MAX_COORDINATION} H_max + 2 H_wall)); the "
                         "heat engine would break the maximum principle")
    # the shell's exchange, once every sample_every steps (the recorder's pace)
    n = scene["time"]["sample_every"]
    if "wall_conduction" in scene["scene"]["effects"] and n > 1:
        step = min(_mass(p, r) * p["specific_heat"] / (2 * shell_conductance(scene, r))
                   for r, _ in size_classes(scene))
        if n * dt > THERMAL_FRACTION * step:
            raise SceneError(f"time.sample_every = {n}: the shell's exchange, once every "
                             f"{n} steps of {dt} s, is above its explicit limit {step:.3g} s "
                             "(C / (2 H_wall)): sample more often")


def to_json(scene):
    """The scene as JSON text (stored in every recording)."""
    return json.dumps(scene, sort_keys=True)


#: time keys that change nothing before t0: runs that differ only by these
#: share a saved bed
AFTER_T0 = ("tau", "recorded_periods", "reference_periods", "sample_every", "position_every",
            "perturbation", "perturb_at", "twin")


#: what else acts from t0 only: the initial temperatures and the heated shell
FROM_T0 = {"thermal": ("initial",), "wall": ("temperature", "conductivity"),
           "drum": ("lifter_thermal",)}


def twin_refused(sc, recorded):
    """Why a twin from the state at t1 with the scene `sc` is refused (its
    recording's scene `recorded`, JSON text; "" for none stored), or None."""
    ours, theirs = scene_keys(to_json(sc)), scene_keys(recorded)
    keys = sorted(k for k in set(ours) | set(theirs) if ours.get(k) != theirs.get(k))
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
