"""The interval of the default extrapolation's heating times, from its own
recording (docs/trust.md).

The flow's decay fluctuates from period to period, and slowly (a period's
decay is correlated with the next few), so R recorded periods are a
sample of it whose mean decay is off the flow's by about s / sqrt(R).  The
extrapolation repeats that sample: its late heating times carry that
relative error, early or late.  It is measured here as the default
extrapolation runs: the recorded periods cycled from the DEM's field at
t1, each time an observable takes to fall to a fraction of its value at
t1, and a block jackknife over the recorded periods (each block left out
in turn, the others cycled), widened for its few degrees of freedom.
Times in periods after t1; errors relative.
"""
from __future__ import annotations

import warnings

import numpy as np

from ..files.pooled import recording_of
from ..files.table_store import scratch
from ..method.pairing import pair
from ..observables import (TIMED_FRACTIONS, bed_mean, fall_times, gap, has_spread, hot_labels,
                           spread)
from .cross_validation import PeriodTables, pairing_bias
from .estimators import JACKKNIFE_BLOCK, JACKKNIFE_SKIP, block_jackknife, late_decay, widening


#: periods the cycles of the jackknife run (at least two rounds)
JACKKNIFE_PERIODS = 30


def observable(T, rec, name):
    """(K + 1,) the observable `name` of temperatures T (K + 1, N) K of the
    recording's particles: "std", the bed's spread (observables.spread:
    heat-capacity weighted); "gap", the initially hot particles' mean minus
    the cold ones' (observables.gap: counted alike); "wall", the bed's
    mean's distance to the wall temperature (K)."""
    if name == "gap":
        return gap(T, hot_labels(rec.own_T0))
    if name == "wall":
        return np.abs(rec.wall_temperature - bed_mean(T, rec.heat_capacity))
    return spread(T, rec.heat_capacity)


def observables_of(rec):
    """The observables whose heating times the interval covers: the wall's
    with a heated wall, else std(T) and the hot-cold gap."""
    return ("wall",) if rec.wall_temperature is not None else ("std", "gap")


def cycle_of(rec, tables, kept, count=JACKKNIFE_PERIODS):
    """(count + 1, N) K: from the DEM's field at t1, the recorded periods
    `kept` (increasing) cycled `count` periods, as the default
    extrapolation cycles them all: paired from t1 onto the start of the
    first, from one to the next by the identity where they are consecutive
    and by an optimal pairing where they are not."""
    kept, R = list(kept), rec.recorded_periods
    L = len(kept)

    def moved(a, b):            # from the end at boundary a to the start at b: f[j] = i
        return (np.arange(rec.n) if a == b and a not in rec.seams else
                pair(rec.end_position(a), rec.boundary_position(b), tables.groups))
    steps = [moved(kept[q - 1] + 1, kept[q]) for q in range(L)]   # steps[0]: the wrap
    p = moved(R, kept[0])                  # p[j]: the particle playing role j
    T = np.array(rec.T1, float)
    out = [T.copy()]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for k in range(count):
            q = k % L
            if k:
                p = p[steps[q]]
            T[p] = tables.scheme.replay(T[p], tables.stores[kept[q]])
            out.append(T.copy())
    return np.array(out)


def jackknife(rec, tables, window=None, block=1, count=JACKKNIFE_PERIODS, names=None):
    """The relative standard error of the late decay of the cycle of the
    recorded periods `window` (default all) from its sample of periods: a
    jackknife over blocks of `block` consecutive periods left out in turn
    (each the cycle of the others from t1, :func:`cycle_of`).  Returns
    {observable: (late decay of the whole window's cycle, its relative
    standard error; None with fewer than two blocks)} for the observables
    `names` (default :func:`observables_of`)."""
    window = list(range(rec.recorded_periods) if window is None else window)
    names = observables_of(rec) if names is None else names
    count = max(count, JACKKNIFE_SKIP + 2 * len(window))     # two rounds at least

    def decays(kept):
        T = cycle_of(rec, tables, kept, count)
        return [late_decay(observable(T, rec, n), cycle=len(kept)) for n in names]
    whole, se = block_jackknife(window, block, decays)
    return {name: (float(w), None if se is None else float(e))
            for name, w, e in zip(names, whole, se if se is not None else [None] * len(names))}






#: the longest cycle the interval runs to reach them, periods
MAX_PERIODS = 5000


def time_jackknife(rec, tables, window=None, block=JACKKNIFE_BLOCK, names=None,
                   fractions=TIMED_FRACTIONS, max_periods=MAX_PERIODS):
    """{"NAME F%": (periods after t1, relative standard error or None)}:
    when the observables `names` (default :func:`observables_of`) of the
    cycle of the recorded periods `window` (default all) from t1 fall to
    each of `fractions` of their value at t1 (interpolated between
    boundaries; NaN: not within `max_periods`), and the jackknife's error of
    each from the sample of recorded periods (blocks of `block` left out in
    turn, each the cycle of the others from t1), times :func:`widening`.
    The heating times of the default extrapolation carry these relative
    errors: twice each is their 95 % interval."""
    window = list(range(rec.recorded_periods) if window is None else window)
    names = observables_of(rec) if names is None else names
    keys = [f"{n} {f:.0%}" for n in names for f in fractions]

    def times(kept, count):
        T = cycle_of(rec, tables, kept, count)
        out = []
        for n in names:
            ft = fall_times(np.arange(count + 1), observable(T, rec, n), fractions)
            out += [ft[f] for f in fractions]
        return np.array(out)
    count = min(max_periods, max(JACKKNIFE_PERIODS, 2 * len(window)))
    while True:                       # long enough for the whole cycle to reach them all
        whole = times(window, count)
        if np.isfinite(whole).all() or count >= max_periods:
            break
        count = min(max_periods, 2 * count)
    # the others cycled half as long again as the whole one took
    span = int(min(max_periods, 1.5 * np.nanmax(whole, initial=count / 1.5) + len(window)))
    whole, se = block_jackknife(window, block, lambda kept: times(kept, span))
    if se is not None:                # widened for the jackknife's few degrees of freedom
        se = se * widening(len(window) // block)
    return {k: (float(w), None if se is None or not np.isfinite(e) else float(e))
            for k, w, e in zip(keys, whole, se if se is not None else [None] * len(keys))}


def interval(recording, scheme_name="exact", max_periods=MAX_PERIODS, scale=1.0):
    """:func:`time_jackknife` of the recording's recorded periods (their
    conductances times `scale`): {"NAME F%": (periods after t1, relative
    standard error)}, the errors the default extrapolation's heating times
    carry from the sample of recorded periods.  None where the recording
    has no DEM temperatures at fewer than 2 x JACKKNIFE_BLOCK recorded
    boundaries, or a bed at one temperature."""
    return interval_and_bias(recording, scheme_name, max_periods, scale, bias=False)[0]


def interval_and_bias(recording, scheme_name="exact", max_periods=MAX_PERIODS, scale=1.0,
                      bias=True, found=None):
    """(:func:`interval`, :func:`pairing_bias` or None) of `recording` (a
    path, paths to pool, or a Recording read with its rows), from one set of
    tables (bias False: the interval alone);
    found: its :class:`Debiased` if known."""
    rec = recording_of(recording)
    if (not rec.complete or rec.T1 is None or rec.inner_T is None
            or rec.recorded_periods < 2 * JACKKNIFE_BLOCK
            or (rec.wall_temperature is None and not has_spread(rec.T1))):
        return None, None
    with scratch() as file:
        tables = PeriodTables(rec, file, scheme_name, scale)
        times = time_jackknife(rec, tables, max_periods=max_periods)
        if not bias:
            return times, None
        return times, pairing_bias(rec, tables if scale == 1 else tables.scaled(1.0), scale,
                                   found)
