"""Whether the extrapolation of a recording can be trusted, and the
interval each answer carries: a check a user can afford, from one DEM run
(:func:`check`: from the recorded periods and, where the recording has
them, its reference periods), and the answer of an extrapolation
(:func:`answer`: its heating times with their interval, which `run` keeps
in the extrapolation as a cache).

The measures are made in their own modules: statistics on arrays
(:mod:`.estimators`), the assumption's check and the pairing's bias
(:mod:`.cross_validation`), the interval (:mod:`.jackknife`), what
accuracy costs (:mod:`.cost`); their words in :mod:`.verdicts`.  A bias
says that the assumption does not hold; it does not say by how much, nor
in which direction, the extrapolation's heating times are off (measured:
docs/trust.md).
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from ..files.inputs import open_inputs
from ..files.table_store import scratch
from ..observables import JUDGED_FRACTIONS, TIMED_FRACTIONS, fall_times, has_spread, hot_labels
from .cost import Cost, cost
from .cross_validation import (BIAS_KEYS, MIN_RECORDED, Debiased, PeriodTables, bias_sigma,
                               cross_check, debiased)
from .estimators import JACKKNIFE_BLOCK, TOLERANCE, Bias, bias, log_decay, sampling_error
from .jackknife import (interval_and_bias, jackknife, observable,
                        observables_of, time_jackknife)
from .verdicts import check_text


#: fewest reference periods the check runs on
MIN_FIELDS = 6


@dataclasses.dataclass
class Recorded:
    """The check from the recorded periods alone: `bias`, the Bias of the
    cross-validation (:func:`cross_check`); `late_decay`, the late decay of
    log std(T) per period of the cycle of the recorded periods (the default
    extrapolation's); `sampling`, its relative standard error from the
    sample of recorded periods (:func:`jackknife`, blocks of
    JACKKNIFE_BLOCK; None below two blocks): the relative half-width, one
    standard deviation, of the interval on late heating times of std(T);
    `times`: :func:`time_jackknife`, the heating times (periods after t1)
    and the relative error of each, which the answers carry."""
    bias: Bias
    late_decay: float
    sampling: float | None
    times: dict

    @property
    def widest(self):
        """(key, relative error): of the times to JUDGED_FRACTIONS, the one the
        jackknife knows least well (None if it gives none)."""
        sized = {f"{f:.0%}" for f in JUDGED_FRACTIONS}
        known = {k: e for k, (_, e) in self.times.items()
                 if e is not None and k.split()[-1] in sized}
        return max(known.items(), key=lambda kv: kv[1]) if known else None


def recorded_check(rec, tables, bias=None):
    """The Recorded check of the Recording `rec` with `tables` (PeriodTables);
    bias: its cross-validation's Bias, if known."""
    late = jackknife(rec, tables, block=JACKKNIFE_BLOCK, names=("std",))["std"]
    return Recorded(cross_check(rec, tables).bias if bias is None else bias, *late,
                    time_jackknife(rec, tables))


def _checkable(rec, recording):
    """Refuse a recording the check cannot read (ValueError, one line)."""
    if not rec.complete:
        raise ValueError(f"{recording}: incomplete: nothing to check")
    if not rec.thermal or rec.T1 is None:
        raise ValueError(f"{recording}: no temperatures of the DEM after t0 (a recording "
                         "without heat engine): the check compares with the DEM's")
    if rec.wall_temperature is not None:
        raise ValueError(f"{recording}: a wall held at a temperature: the check measures the "
                         "decay of the bed's spread, which the wall feeds (not done yet); "
                         "`extrapolate heating REC EXT --twin TWIN` judges a heated bed "
                         "against its twins")
    if not has_spread(rec.T1):
        raise ValueError(f"{recording}: the bed is at one temperature at t1 "
                         f"({rec.T1.max():g} K): its spread has nothing to decay, nothing to check")
    for r in range(1, rec.recorded_periods if rec.inner_T is not None else 1):
        T = rec.boundary_temperature(r)
        if not has_spread(T):             # conduction evens a bed out, never in finite time
            raise ValueError(f"{recording}: /record/boundaries/temperature[{r - 1}]: the bed at "
                             f"one temperature ({T.max():g} K) at recorded boundary {r}, "
                             "between boundaries where it has a spread: a damaged recording")


def interval_applies(attrs, rec_periods, tables):
    """Whether an extrapolation (its root attributes) is the default one the
    interval was measured for: the cycle of every recorded period, one a
    period, the recording's own thermal case."""
    return (attrs.get("chain") == "cycle" and int(attrs.get("group", 1)) == 1
            and int(attrs.get("recorded_periods", 0)) == rec_periods
            and str(attrs.get("thermal_case", "{}")) in ("{}", "") and tables == rec_periods)


def answer_periods(attrs, recorded_periods):
    """The periods the interval of an extrapolation (its root attributes)
    is measured over: the times it reaches, its periods and half as many
    again, after the recorded periods."""
    return int(1.5 * int(attrs["periods"])) + recorded_periods


def interval_attributes(recording, attrs, tables, scheme_name="exact", found=None):
    """Root attributes that keep, in the extrapolation being written (its
    attributes `attrs`, `tables` collision tables), the interval
    :func:`answer` would measure for it: {"interval": JSON of {"scheme",
    "max_periods", "recording_id", "times": :func:`interval` or None,
    "bias": :func:`pairing_bias` or None}}, or {} where the interval is not
    measured (another chain, grouping or thermal case).  found: the
    recording's :class:`Debiased`, if known."""
    R = int(attrs["recorded_periods"])
    if not interval_applies(attrs, R, tables):
        return {}
    periods, scale = answer_periods(attrs, R), float(attrs.get("conductance_scale", 1.0))
    times, bias = interval_and_bias(recording, scheme_name, periods, scale, found=found)
    kept = {"scheme": scheme_name, "max_periods": periods,
            "recording_id": str(attrs["recording_id"]), "times": times, "bias": bias}
    return {"interval": json.dumps(kept if scale == 1 else {**kept, "conductance_scale": scale})}


def interval_keys(rec):
    """The names of the heating times the interval of `rec` covers."""
    return {f"{n} {f:.0%}" for n in observables_of(rec) for f in TIMED_FRACTIONS}


def _stored_interval(attrs, scheme_name, periods, rec):
    """The interval kept in an extrapolation's root attributes, if it was
    measured for the Recording `rec` (its recording_id) with this scheme
    over these periods and holds what :func:`interval` gives (rec's names,
    times >= 0 or NaN, errors finite and >= 0 or None; its pairing bias's
    numbers finite, or None): (times or None, bias or None); else False
    (also for an attribute that is not the JSON `run` writes, or one kept
    before the bias was): a cache, measured afresh where it does not fit."""
    try:
        kept = json.loads(str(attrs.get("interval", "{}")))
        if (kept.get("scheme") != scheme_name or kept.get("max_periods") != periods
                or kept.get("recording_id") != rec.identity
                or kept.get("conductance_scale", 1.0) != attrs.get("conductance_scale", 1.0)):
            return False
        bias = kept["bias"]
        if bias is not None:
            bias = {k: float(bias[k]) for k in BIAS_KEYS}
            if not all(np.isfinite(v) for v in bias.values()) or bias["chain_error"] < 0:
                return False
        if kept["times"] is None:
            return None, bias
        times = {k: (float(w), None if e is None else float(e))
                 for k, (w, e) in kept["times"].items()}
    except (ValueError, TypeError, AttributeError, KeyError):
        return False
    if set(times) != interval_keys(rec) or not all(
            (np.isnan(w) or w >= 0) and (e is None or (np.isfinite(e) and e >= 0))
            for w, e in times.values()):
        return False
    return times, bias


def no_interval(rec, attrs, tables):
    """Why the extrapolation (its root attributes `attrs`, `tables`
    collision tables) of the Recording `rec` gets no interval, before one
    is measured; None where it may get one."""
    R = rec.recorded_periods
    if str(attrs.get("thermal_case", "{}")) not in ("{}", ""):
        return ("the interval is measured for the recording's own thermal case (its DEM's "
                "temperatures), not for another (--law, --young, --conductivity, ...)")
    if R < 2 * JACKKNIFE_BLOCK:
        return (f"an interval needs {2 * JACKKNIFE_BLOCK} recorded periods or more "
                f"(time.recorded_periods): {rec.path} has {R}")
    if rec.inner_T is None:
        return (f"an interval needs the DEM's temperatures at the recorded boundaries "
                f"(/record/boundaries/temperature): {rec.path} has none")
    if not interval_applies(attrs, R, tables):
        return "the interval is measured for the default chain (a cycle of every recorded period)"
    return None


@dataclasses.dataclass
class Answer:
    """The heating times of an extrapolation with their interval
    (:func:`answer`): `times`, {"gap 50%": [s after t1, +- s or None],
    "std 50%": ..., ...} (NaN: not reached in the extrapolated periods);
    `sampling`, {"NAME F%": relative, one standard deviation} (empty: no
    interval, see `why`); `why`, text or None; `bias`, the pairing's bias
    the interval holds (cross_validation.pairing_bias; None: not
    measured)."""
    sampling: dict
    times: dict
    why: str | None
    bias: dict | None

    def as_json(self):
        return dataclasses.asdict(self)


def answer(rec, extrapolated, scheme_name="exact"):
    """The heating times of an extrapolation (an
    :class:`~extrapolate.files.inputs.Extrapolated` of the Recording `rec`)
    with their interval: an :class:`Answer`.  The interval is the
    jackknife's (:func:`interval`) and what the scale left of the
    pairing's bias with its error (:func:`bias_sigma`), in quadrature, for
    the default chain only.  The interval is the one the extrapolation
    keeps, or measured now (the recording's rows read) where it keeps none
    that fits."""
    if not rec.thermal:
        return Answer({}, {}, "a recording of the motion only (no heat engine) has no "
                      "temperatures: no heating times, no interval", None)
    attrs = extrapolated.attrs
    iv, bias, why = None, None, no_interval(rec, attrs, extrapolated.tables)
    if why is None:
        periods = answer_periods(attrs, rec.recorded_periods)
        scale = float(attrs.get("conductance_scale", 1.0))
        kept = _stored_interval(attrs, scheme_name, periods, rec)
        # not kept by `run`: measured now, from one set of tables
        iv, bias = interval_and_bias(rec, scheme_name, periods, scale) \
            if kept is False else kept
        if iv is None:
            why = f"{rec.path}: the bed is at one temperature at t1: nothing to time"
        elif all(v[1] is None for v in iv.values()):
            why = (f"no heating time is reached within the {periods} periods the interval "
                   "is measured over (1.5 times the extrapolated periods, after the recorded "
                   "ones): extrapolate more periods")
    extra = bias_sigma(bias)
    sigma = {} if why else {k: None if v[1] is None else float(np.hypot(v[1], extra))
                            for k, v in iv.items()}
    b = extrapolated.boundaries
    t = b.time - b.time[0]
    hot = hot_labels(rec.own_T0)
    # a bed at one temperature at t1 has nothing to spread (the weighted std of
    # equal temperatures is round-off, not zero)
    observed = {"std": observable(b.temperature, rec, "std")} if has_spread(b.temperature[0]) \
        else {}
    if hot.any() and not hot.all():           # a T(t0) of one temperature labels none hot
        observed["gap"] = observable(b.temperature, rec, "gap")
    times = {}
    for name in ("gap", "std"):
        series = observed.get(name)
        if series is None or not series[0] > 0:    # nothing that falls
            continue
        for f, v in fall_times(t, series, TIMED_FRACTIONS).items():
            key = f"{name} {f:.0%}"
            times[key] = [v, None if sigma.get(key) is None else sigma[key] * v]
    return Answer(sigma, times, why, None if why else bias)


@dataclasses.dataclass
class Check:
    """What :func:`check` found: `recorded`, the Recorded check (None below
    MIN_RECORDED recorded periods); `reference`, the Bias from the reference
    periods (None with fewer than MIN_FIELDS); `sampling`, the sampling
    error from the reference periods (relative, one standard deviation;
    None with fewer than 2 x BATCH); `cost`, :func:`cost` for the horizon
    (None: not asked); the recording's `recorded_periods` and the
    `tolerance` asked; `pairing`, the cross-validation's bias split into
    the tables' and the pairing's (:func:`debiased`; None below
    MIN_RECORDED).  Its text: :func:`check_text` (also `verdict`)."""
    recorded: Recorded | None
    reference: Bias | None
    sampling: float | None
    cost: Cost | None
    recorded_periods: int
    tolerance: float
    pairing: Debiased | None = None
    tau: float | None = None          # s, the recorded period

    @property
    def verdict(self):
        return check_text(self)

    def as_json(self):
        """The check as --json prints it (its text under "verdict"); the
        recorded check's heating times in periods after t1 (`times`, as
        they are kept) and in s after t1 (`times_s`), units said."""
        out = {k: dataclasses.asdict(v) if dataclasses.is_dataclass(v) else v
               for k, v in (("recorded", self.recorded), ("reference", self.reference),
                            ("sampling", self.sampling), ("cost", self.cost),
                            ("pairing", self.pairing), ("verdict", self.verdict))}
        if self.recorded is not None:
            out["recorded"]["times_unit"] = ("times: [periods after t1, relative standard "
                                             "error]; times_s: [s after t1, s]")
            out["recorded"]["times_s"] = {
                k: [t * self.tau, None if e is None else e * t * self.tau]
                for k, (t, e) in self.recorded.times.items()}
        return out


def check(recording, scheme_name="exact", max_reference=None, horizon=None, tolerance=TOLERANCE,
          workers=1):
    """The :class:`Check` of `recording` (a path, or paths of replicates to
    pool: files.pooled) for `horizon` periods at
    `tolerance`.  Needs the DEM's temperatures, and MIN_RECORDED recorded
    periods or MIN_FIELDS + 1 reference boundaries (max_reference: use at
    most that many); workers: the cost also on that many replicates side
    by side (analysis.cost)."""
    inputs = open_inputs(recording, reference="optional", rows=True)
    rec, ref = inputs.recording, inputs.reference
    _checkable(rec, rec.path)
    n_ref = 0 if ref is None else min(len(ref.time), max_reference or len(ref.time))
    recorded_ok = rec.recorded_periods >= MIN_RECORDED and rec.inner_T is not None
    if n_ref < MIN_FIELDS + 1 and not recorded_ok:
        raise ValueError(f"{rec.path}: {rec.recorded_periods} recorded and "
                         f"{max(n_ref - 1, 0)} reference periods: the check needs at least "
                         f"{MIN_RECORDED} recorded periods (time.recorded_periods; 8 or more "
                         f"resolve a few per cent) or {MIN_FIELDS} reference periods")
    out = Check(None, None, None, None, rec.recorded_periods, tolerance, tau=rec.tau)
    with scratch() as file:
        tables = PeriodTables(rec, file, scheme_name)
        if recorded_ok:
            out.pairing = debiased(rec, tables)
            out.recorded = recorded_check(rec, tables, out.pairing.before)
        if n_ref >= MIN_FIELDS + 1:
            ref_x, ref_T, C = ref.position[:n_ref], ref.temperature[:n_ref], rec.heat_capacity
            if not has_spread(ref_T[0]):
                raise ValueError(f"{rec.path}: the bed is at one temperature at t1 in "
                                 f"/reference ({ref_T[0].max():g} K): its spread has nothing "
                                 "to decay, nothing to check")
            own = [log_decay(ref_T[k], ref_T[k + 1], C) for k in range(n_ref - 1)]
            out.reference = bias([[tables.through(ref_x[k], ref_T[k], q)
                                   for q in range(rec.recorded_periods)]
                                  for k in range(n_ref - 1)], own)
            out.sampling = sampling_error(own, rec.recorded_periods)
    widest = out.recorded and out.recorded.widest
    if horizon is not None and widest and widest[1]:
        out.cost = cost(inputs.attrs, rec.recorded_periods, widest[1], horizon, tolerance,
                        workers, out.pairing)
    return out
