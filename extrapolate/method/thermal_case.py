"""Thermal cases chosen at extrapolation time, on a recording made for another.

Without thermo-mechanical coupling (switched off in the DEM here) the flow
does not depend on temperatures, so one recording's contacts serve every
thermal case of the same flow: another conductivity, heat capacity,
conductance law or initial temperature field.  The conductances are then
computed from the recorded overlaps (``/record/contacts/overlap``) and radii
with the law (:mod:`extrapolate.conductance`), and T(t1) is not the DEM's
but the recorded periods replayed from the case's T(t0).
"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ..errors import RecordingError, SettingError
from .conductance import AREA_LAWS, LAWS, stiffness_factor

AXES = {"x": 0, "y": 1, "z": 2}
#: layers of `layers:AXIS` when no count is given
LAYERS = 4


@dataclasses.dataclass
class ThermalCase:
    """What differs from the recording's own thermal case (None: the recording's)."""
    conductivity: float | None = None    # W/(m K), every particle
    specific_heat: float | None = None   # J/(kg K): heat capacity = mass x this
    law: str | None = None               # a name of conductance.LAWS
    initial: str | None = None           # halves:AXIS, layers:AXIS[:COUNT], or FILE.npy
    young: float | None = None           # Pa, the real material's (the stiffness correction)
    poisson: float | None = None         # the real material's, with young (None: the DEM's)

    @property
    def given(self):
        return any(v is not None for v in dataclasses.astuple(self))

    def describe(self):
        """The case as JSON text (only what was given)."""
        return json.dumps({k: v for k, v in dataclasses.asdict(self).items() if v is not None})

    def check(self):
        """Refuse values no thermal case can have (before anything is read)."""
        for name, low in (("conductivity", 0.0), ("specific_heat", None)):
            v = getattr(self, name)
            if v is None:
                continue
            if not math.isfinite(v) or (v < low if low is not None else v <= 0):
                raise ValueError(f"--{name.replace('_', '-')} must be finite and "
                                 f"{'>= 0' if low is not None else '> 0'}, got {v}")
        if self.law is not None and self.law not in LAWS:
            raise ValueError(f"unknown conductance law {self.law!r}; choose one of "
                             f"{', '.join(LAWS)}")
        if self.initial is not None:
            _parse(self.initial)
        if self.young is not None and not (math.isfinite(self.young) and self.young > 0):
            raise ValueError(f"--young must be a finite modulus > 0 Pa, got {self.young}")
        if self.poisson is not None:
            if self.young is None:
                raise ValueError("--poisson is the real material's, with --young")
            if not -1 < self.poisson < 0.5:
                raise ValueError(f"--poisson must be in (-1, 0.5), got {self.poisson}")


def _parse(spec):
    """(kind, axis, count) of an initial field's SPEC."""
    if spec.endswith(".npy"):
        return "file", None, None
    kind, _, rest = spec.partition(":")
    axis, _, count = rest.partition(":")
    if kind not in ("halves", "layers") or axis not in AXES or (count and kind == "halves"):
        raise SettingError("initial", f"{{setting}} {spec!r}: expected halves:AXIS, "
                           "layers:AXIS[:COUNT] (AXIS x, y or z) or a .npy file of temperatures")
    if count and not (count.isdigit() and int(count) >= 2):
        raise SettingError("initial", f"{{setting}} {spec!r}: the count of layers must be a "
                           "whole number >= 2")
    return kind, AXES[axis], int(count) if count else LAYERS


def _scene_section(rec, name):
    """The section `name` of the scene the recording names (drum.py's), or {}."""
    try:
        return dict(json.loads(rec.scene)[name])
    except (ValueError, KeyError, TypeError):
        return {}


def _scene_thermal(rec):
    """The [thermal] section of the scene the recording names, or {}."""
    return _scene_section(rec, "thermal")


#: the exponent of the contact force in the overlap, per scene contact law
FORCE_EXPONENT = {"hertz_mindlin": 1.5, "linear": 1.0}


def _stiffness(rec, law, case):
    """The factor on the recorded overlaps of the stiffness correction to
    case.young (:func:`~extrapolate.method.conductance.stiffness_factor`),
    the DEM's modulus, Poisson's ratio and contact law from the recording's
    scene; refused for a law that does not depend on the contact's area or
    a recording that does not name its material."""
    if law not in AREA_LAWS:
        raise ValueError(f"--young corrects the contact's area, and the {law} law does not "
                         f"depend on it: choose an area law (--law {' or '.join(AREA_LAWS)})")
    p = _scene_section(rec, "particles")
    if "young" not in p or "poisson" not in p:
        raise RecordingError(f"{rec.path}: its scene does not name the DEM's particles.young "
                             "and particles.poisson (drum.py's scenes do): the stiffness "
                             "correction needs the modulus the DEM ran at")
    exponent = FORCE_EXPONENT[p.get("contact_law", "hertz_mindlin")]
    nu = float(p["poisson"]) if case.poisson is None else case.poisson
    return stiffness_factor(float(p["young"]), float(p["poisson"]), case.young, nu, exponent)


def hot_and_cold(rec):
    """(hot, cold), K: the scene's temperatures if the recording names them
    (drum.py's scene), else the largest and smallest of T(t0)."""
    th = _scene_thermal(rec)
    if "hot_temperature" in th and "cold_temperature" in th:
        return float(th["hot_temperature"]), float(th["cold_temperature"])
    return float(rec.T0.max()), float(rec.T0.min())


def initial_field(spec, x0, hot, cold):
    """(N,) K, the temperatures at t0 that `spec` asks for.

    x0 : (N, 3) m, positions at t0.  halves:AXIS: the half of the particles
    with the smaller coordinate along AXIS hot, the rest cold (as drum.py
    sets them); layers:AXIS:COUNT: COUNT layers of equal counts along AXIS,
    hot first, alternating; FILE.npy: N temperatures in particle order."""
    kind, axis, count = _parse(spec)
    n = len(x0)
    if kind == "file":
        try:
            T = np.load(spec)
        except (OSError, ValueError) as e:
            raise SettingError("initial", f"{{setting}} {spec}: cannot be read ({e})") from None
        if T.shape != (n,) or T.dtype.kind not in "iuf" or not np.all(np.isfinite(T)):
            raise SettingError("initial", f"{{setting}} {spec}: expected {n} finite "
                               f"temperatures (K), got shape {T.shape}, dtype {T.dtype}")
        if np.any(T <= 0):
            k = int(np.flatnonzero(T <= 0)[0])
            raise SettingError("initial", f"{{setting}} {spec}: temperatures are absolute, "
                               f"> 0 K; got {T[k]} at index {k}")
        return T.astype(np.float64)
    c = x0[:, axis]
    if kind == "halves":
        return np.where(c < np.median(c), hot, cold).astype(np.float64)
    layer = np.empty(n, np.int64)
    layer[np.argsort(c, kind="stable")] = np.arange(n) * count // n
    return np.where(layer % 2 == 0, hot, cold).astype(np.float64)


def apply(rec, case):
    """A copy of the Recording `rec` carrying the thermal case `case`: its
    conductivities, heat capacities, law (conductances then computed from
    the overlaps as the rows are read) and T(t0); its temperatures after
    t0 unknown (None) until replayed."""
    if not rec.thermal:
        raise RecordingError(f"{rec.path}: no contacts recorded (a scene without conduction): "
                             "no thermal case can be extrapolated from it")
    if rec.parts:
        raise RecordingError(f"{rec.path} pooled with {len(rec.parts) - 1} replicate(s): "
                             "recordings pooled are extrapolated for their DEM's own thermal "
                             "case only (not yet another's, nor a DEM's without a heat engine)")
    why = ("a thermal case other than the recording's" if case.given else
           "a recording whose DEM ran without a heat engine (no T(t1))")
    if not rec.has_overlap:
        raise RecordingError(f"{rec.path}: no /record/contacts/overlap: the conductances of "
                             f"{why} are computed from the overlaps, and cannot be")
    # the law asked for, else the one the recording's DEM used (a compact
    # recording's own, or its scene's), else YADE's default
    law = (case.law or rec.conductance_law
           or _scene_thermal(rec).get("conductance_law", "yade"))
    if rec.wall_temperature is not None:
        missing = [name for name, ok in (("root attribute 'wall_conductivity'",
                                          rec.wall_conductivity is not None),
                                         ("/record/wall/overlap", rec.has_wall_overlap)) if not ok]
        if missing:
            raise RecordingError(f"{rec.path}: no {' and no '.join(missing)}: the wall "
                                 f"conductances of {why} are computed from them, and cannot be")
        if law != "yade":
            raise ValueError(f"conductance law {law!r}: it has no limit against a wall (a body "
                             f"of infinite radius), and {rec.path} has a wall held at "
                             f"{rec.wall_temperature} K: use the yade law")
    out = dataclasses.replace(rec)
    out.conductance_law = out.wall_conductance_law = law
    if case.young is not None:
        out.overlap_scale = _stiffness(rec, law, case)
    if case.conductivity is not None:
        out.conductivity = np.full(rec.n, float(case.conductivity))
    if case.specific_heat is not None:
        out.heat_capacity = rec.mass * float(case.specific_heat)
    if case.initial is not None:
        out.T0 = initial_field(case.initial, rec.x0, *hot_and_cold(rec))
    out.T1, out.inner_T = None, None
    return out

