"""Whether the extrapolation of a recording can be trusted: a check a
user can afford, from one DEM run.

The extrapolation assumes that the recorded periods, replayed on the bed
as it is after t1 (each particle in the role of the one the pairing gives
it), conduct heat as the flow after t1 does.  The check measures that on
the DEM's own fields: the DEM's field at each reference boundary
t1 + k tau (a few reference periods of plain DEM, no twins), paired onto
the start of every recorded period and replayed through it, against the
DEM's own next period from that field.  The observable is the bed's
temperature variance (heat-capacity weighted): the log of its ratio over
one period is the period's decay.  The bias is relative, (replayed / own
- 1), with its standard error from the spread over the fields.  A bias
says that the assumption does not hold; it does not say by how much, nor
in which direction, the extrapolation's heating times are off (measured:
docs/trust.md).

The same reference periods give the size of the error that remains where
the assumption holds on average: the flow's decay fluctuates from period
to period, and slowly (a period's decay is correlated with the next
few), so R recorded periods are a sample of it whose mean decay is off
the flow's by about s / sqrt(R), s the relative standard deviation of the
decay of one period, counted over batches of periods long enough to hold
the correlation (:func:`sampling_error`).  The extrapolation repeats that
sample: its late heating times carry that relative error, early or late.
"""
from __future__ import annotations

import copy
import dataclasses
import json
import math
import os
import warnings

import numpy as np

from ..files.inputs import open_inputs
from ..files.recording import read_recording
from ..files.table_store import scratch
from ..method.extrapolation import Settings
from ..method.pairing import groups_of, pair
from ..observables import bed_mean, fall_times, gap, has_spread, hot_labels, spread
from ..pipeline.tables import Tables
from . import timing

#: fewest reference periods the check runs on
MIN_FIELDS = 6
#: a bias below this (relative, of the decay rate) is taken as none
TOLERANCE = 0.03
#: and one is taken as measured when it is this many standard errors from 0
SIGNIFICANCE = 2.0
#: reference periods per batch in the sampling error
BATCH = 5


@dataclasses.dataclass
class Bias:
    """The decay of the field's variance per period replayed through the
    recorded periods (`replayed`, mean log ratio) against the DEM's own
    (`own`), from `count` fields; bias = replayed / own - 1 and its
    standard error."""
    replayed: float
    own: float
    bias: float
    error: float
    count: int

    def verdict(self):
        """'faster', 'slower', 'consistent' or 'undecided'."""
        if abs(self.bias) >= TOLERANCE and abs(self.bias) >= SIGNIFICANCE * self.error:
            return "faster" if self.bias > 0 else "slower"
        if SIGNIFICANCE * self.error < TOLERANCE:
            return "consistent"
        return "undecided"


def log_decay(T0, T1, C):
    """log of the bed's variance (observables.spread squared) at T1 over that
    at T0 (K), heat capacities C (N,) J/K."""
    return float(2 * np.log(spread(T1, C) / spread(T0, C)))


def bias(replayed, own):
    """A Bias from the decays of the replays of each field (replayed[i]: a
    list, the replays of field i through the recorded periods) and the
    field's own decay own[i]: the mean over the fields of (mean replay -
    own), relative to the mean own decay; its standard error from the
    spread of those differences (a field's replays and its own period
    share the field: their difference is what varies less)."""
    own = np.asarray(own, float)
    per_field = np.array([np.mean(r) for r in replayed])
    d = per_field - own
    o_mean = own.mean()
    err = (d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else np.inf) / abs(o_mean)
    return Bias(float(per_field.mean()), float(o_mean), float(d.mean() / o_mean), float(err),
                len(own))


def sampling_error(own, recorded_periods, batch=BATCH):
    """The relative standard error of the mean decay of `recorded_periods`
    consecutive periods of a flow whose periods decay by `own` (log ratios,
    one per period, consecutive): s / sqrt(R), with s the standard deviation
    of the means of batches of `batch` consecutive periods, times
    sqrt(batch), over the mean decay (batch means: the correlation between
    periods closer than a batch counted).  None with fewer than two batches."""
    own = np.asarray(own, float)
    n = len(own) // batch
    if n < 2:
        return None
    means = own[:n * batch].reshape(n, batch).mean(1)
    s = means.std(ddof=1) * np.sqrt(batch) / abs(own.mean())
    return float(s / np.sqrt(recorded_periods))


class PeriodTables:
    """The collision table of each recorded period of `rec` (the
    extrapolation's default settings with the scheme `scheme_name`), built
    in the HDF5 file `file`, the scheme that replays them and their stores,
    and the pairing's groups of the bed."""

    def __init__(self, rec, file, scheme_name="exact", scale=1.0):
        self.rec = rec
        self.tables = Tables(rec, file, key=Settings(scheme=scheme_name).table_key(rec.sample_every))
        self.scheme = self.tables.scheme(scheme_name, scale)
        self.stores = self.tables.stores(self.scheme)
        self.groups = groups_of(rec.radius, rec.material)

    def scaled(self, scale):
        """These tables replayed with every conductance times `scale` (the
        same tables; their scheme and stores anew)."""
        out = copy.copy(self)
        out.scheme = self.tables.scheme(self.scheme.name, scale)
        out.stores = self.tables.stores(out.scheme)
        return out

    def through(self, x, T, q):
        """The field T (K) of particles at x (m), paired onto the start of
        recorded period q and replayed through it: the log decay."""
        f = pair(x, self.rec.boundary_position(q), self.groups)
        start = T[f]                    # role j played by particle f[j]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            end = self.scheme.replay(start, self.stores[q])
        return log_decay(start, end, self.rec.heat_capacity)


#: fewest recorded periods the check from the recording alone runs on
MIN_RECORDED = 4
#: recorded periods per batch of its sampling error
RECORDED_BATCH = 2


@dataclasses.dataclass
class CrossCheck:
    """The check from the recorded periods alone (a cross-validation): the
    DEM's field at the start of each recorded period b, paired onto the
    start of every other recorded period q and replayed through it.

    decays : (R, R) log decays of field b through table q (nan for q = b);
    own : (R,) the DEM's own decay of period b, from its field at b.
    bias : the Bias of the replays against the DEM's own periods;
    effects : (R,) each table's decay relative to the mean of the tables,
        on common fields (table q's mean of decays[b, q] / mean_q' decays[b, q'] - 1);
    sampling : the relative standard error of the mean decay of the R
        tables, from their effects (batch means of RECORDED_BATCH tables:
        the correlation of neighbouring periods counted); None below
        2 x RECORDED_BATCH recorded periods."""
    decays: np.ndarray
    own: np.ndarray
    bias: Bias
    effects: np.ndarray
    sampling: float | None


def table_effects(decays):
    """(R,) each table's decay relative to the tables' mean on common
    fields: decays (R, R), field b (rows) through table q (columns), nan
    where a field is not replayed (its own table)."""
    field_mean = np.nanmean(decays, axis=1, keepdims=True)
    return np.nanmean(decays / field_mean - 1, axis=0)


def table_sampling_error(effects, batch=RECORDED_BATCH):
    """The relative standard error of the mean decay of the tables whose
    effects (relative, in recorded order) are `effects`: the standard
    deviation of batch means of `batch` consecutive tables times
    sqrt(batch), over sqrt(R); None with fewer than two batches."""
    effects = np.asarray(effects, float)
    n = len(effects) // batch
    if n < 2:
        return None
    means = effects[:n * batch].reshape(n, batch).mean(1)
    return float(means.std(ddof=1) * np.sqrt(batch) / np.sqrt(len(effects)))


def cross_check(rec, tables, window=None):
    """The CrossCheck of the Recording `rec` (with the DEM's temperatures at
    its boundaries) over the recorded periods `window` (a range; default
    all), `tables` a PeriodTables of rec."""
    window = range(rec.recorded_periods) if window is None else window
    C, R = rec.heat_capacity, len(window)
    decays = np.full((R, R), np.nan)
    own = np.empty(R)
    for a, b in enumerate(window):
        x, T = rec.boundary_position(b), rec.boundary_temperature(b)
        own[a] = log_decay(T, rec.boundary_temperature(b + 1), C)
        for c, q in enumerate(window):
            if q != b:
                decays[a, c] = tables.through(x, T, q)
    effects = table_effects(decays)
    return CrossCheck(decays, own, bias([row[~np.isnan(row)] for row in decays], own),
                      effects, table_sampling_error(effects))


#: a bias of the cross-validation this large (relative, and significant) is removed by
#: `run --conductance-scale auto`
DEBIAS = 0.10


@dataclasses.dataclass
class Debiased:
    """The conductance scale that removes the default chain's bias, as the
    recording measures it (docs/trust.md section 17): `before`, the Bias of
    the cross-validation (every replay after a pairing); `tables`, the
    replays through their own tables (no pairing) against the DEM's own
    periods, relative (the tables' own part); `pairing`, what a pairing
    adds (the cross replays against the own-table replays, relative to the
    DEM's own decay) and its standard error; `chain`, the default cycle's
    bias a period, tables + pairing / R (it pairs once a round of R
    periods); `scale`, 1 / (1 + chain) (a decay about proportional to the
    conductances) where `applied` (the cross-validation's bias at least
    DEBIAS and significant), else 1."""
    scale: float
    before: Bias
    tables: float
    pairing: float
    pairing_error: float
    chain: float
    applied: bool


def debiased(rec, tables):
    """The :class:`Debiased` of the Recording `rec` (its DEM temperatures at
    the recorded boundaries), `tables` its PeriodTables."""
    cc = cross_check(rec, tables)
    R = rec.recorded_periods
    fields = [(rec.boundary_position(b), rec.boundary_temperature(b)) for b in range(R)]
    through_own = np.array([tables.through(x, T, b) for b, (x, T) in enumerate(fields)])
    extra = np.nanmean(cc.decays, axis=1) - through_own        # a pairing's, per field
    own = cc.own.mean()
    pairing = float(extra.mean() / own)
    error = float(extra.std(ddof=1) / np.sqrt(R) / abs(own))
    table_part = float(through_own.mean() / own - 1)
    chain = table_part + pairing / R
    b = cc.bias
    applied = abs(b.bias) >= DEBIAS and abs(b.bias) >= SIGNIFICANCE * b.error
    return Debiased(1 / (1 + chain) if applied else 1.0, b, table_part, pairing, error, chain,
                    applied)


def debias(recording, scheme_name="exact"):
    """:func:`debiased` of `recording` (a path, or a Recording read with its
    rows); None where it cannot be measured (:func:`bias_measurable`)."""
    rec = read_recording(recording) if isinstance(recording, (str, os.PathLike)) else recording
    if not bias_measurable(rec):
        return None
    with scratch() as file:
        return debiased(rec, PeriodTables(rec, file, scheme_name))


#: periods the cycles of the jackknife run (at least two rounds), and the first ones left
#: out of their late decay
JACKKNIFE_PERIODS, JACKKNIFE_SKIP = 30, 8


def observable(T, rec, name):
    """(K + 1,) the observable `name` of temperatures T (K + 1, N) K of the
    recording's particles: "std", the bed's spread (observables.spread:
    heat-capacity weighted); "gap", the initially hot particles' mean minus
    the cold ones' (observables.gap: counted alike); "wall", the bed's
    mean's distance to the wall temperature (K)."""
    if name == "gap":
        return gap(T, hot_labels(rec.T0))
    if name == "wall":
        return np.abs(rec.wall_temperature - bed_mean(T, rec.heat_capacity))
    return spread(T, rec.heat_capacity)


def late_decay(y, skip=JACKKNIFE_SKIP, cycle=None):
    """The decay rate of log y per boundary (y: an observable, one value a
    period boundary) after the first `skip`: over whole rounds of a cycle
    of `cycle` periods (as many as fit), or fitted by a line (cycle None,
    or not one round)."""
    y = np.log(np.asarray(y, float))
    rounds = 0 if cycle is None else (len(y) - 1 - skip) // cycle
    if rounds:
        end = skip + rounds * cycle
        return float((y[end] - y[skip]) / (end - skip))
    return float(np.polyfit(np.arange(skip, len(y)), y[skip:], 1)[0])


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

    def moved(a, b):            # from boundary a to boundary b: f[j] = i
        return np.arange(rec.n) if a == b else pair(rec.boundary_position(a),
                                                     rec.boundary_position(b), tables.groups)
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


#: recorded periods per block left out by the jackknife of the interval
JACKKNIFE_BLOCK = 2
#: the fractions of an observable's value at t1 whose times the interval covers
FRACTIONS = (0.5, 0.25, 0.1)
#: the fractions whose times size the recording (check's cost): the 10 % time of the
#: gap is noise once the labels have mixed
SIZED = (0.5, 0.25)
#: the longest cycle the interval runs to reach them, periods
MAX_PERIODS = 5000


def block_jackknife(window, block, statistic):
    """The jackknife of statistic(kept) ((M,) values of the recorded
    periods `kept`) over blocks of `block` consecutive periods of `window`
    left out in turn: (whole (M,), relative standard errors (M,), NaN where
    a left-out value is NaN; None with fewer than two blocks)."""
    window = list(window)
    whole = np.asarray(statistic(window), float)
    n = len(window) // block
    if n < 2:
        return whole, None
    left = np.array([statistic(window[:k * block] + window[(k + 1) * block:]) for k in range(n)])
    se = np.sqrt((n - 1) / n * np.sum((left - left.mean(0)) ** 2, axis=0))
    return whole, se / np.abs(whole)


def time_jackknife(rec, tables, window=None, block=JACKKNIFE_BLOCK, names=None,
                   fractions=FRACTIONS, max_periods=MAX_PERIODS):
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


def periods_for(sigma, recorded_periods, target):
    """The recorded periods (at least `recorded_periods`) whose interval
    would be `target` (relative), from the interval `sigma` of
    `recorded_periods` (widened, :func:`widening`): the standard error
    falls as 1 / sqrt(R), the widening with the blocks' number."""
    raw = sigma / widening(recorded_periods // JACKKNIFE_BLOCK)
    R = max(recorded_periods, math.ceil(recorded_periods * (raw / target) ** 2))
    while raw * math.sqrt(recorded_periods / R) * widening(R // JACKKNIFE_BLOCK) > target:
        R = math.ceil(R * 1.05) + 1
    return R


def widening(blocks):
    """The factor on a jackknife's standard error from `blocks` blocks that
    makes twice it the 95 % interval of Student's t with blocks - 1 degrees
    of freedom (1.18 with 8 blocks, 1.59 with 4, 6.4 with 2): an error
    estimated from few blocks is itself uncertain."""
    from scipy.stats import t
    return float(t.ppf(0.975, blocks - 1) / 2)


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
        """(key, relative error): of the times to SIZED fractions, the one the
        jackknife knows least well (None if it gives none)."""
        sized = {f"{f:.0%}" for f in SIZED}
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
    """(:func:`interval`, :func:`pairing_bias` or None) of the recording at
    `recording`, from one set of tables (bias False: the interval alone);
    found: its :class:`Debiased` if known."""
    rec = read_recording(recording)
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


def measured_bias(recording, scheme_name="exact", scale=1.0):
    """:func:`pairing_bias` of the recording at `recording` (None where it
    cannot be measured)."""
    rec = read_recording(recording)
    if not bias_measurable(rec):
        return None
    with scratch() as file:
        return pairing_bias(rec, PeriodTables(rec, file, scheme_name), scale)


def bias_measurable(rec):
    """Whether the Recording `rec` gives the pairing's bias: complete,
    MIN_RECORDED recorded periods or more with the DEM's temperatures at
    their boundaries, no wall, a spread at every recorded boundary."""
    if (not rec.complete or rec.T1 is None or rec.inner_T is None or not rec.thermal
            or rec.wall_temperature is not None or rec.recorded_periods < MIN_RECORDED):
        return False
    return all(has_spread(rec.boundary_temperature(r)) for r in range(rec.recorded_periods + 1))


def pairing_bias(rec, tables, scale=1.0, d=None):
    """The default cycle's bias a period as the recording measures it
    (:func:`debiased`; d: it, if known), and what of it an extrapolation at
    conductance `scale` keeps: {"per_pairing", "per_pairing_error",
    "tables", "chain", "chain_error" (relative decays a period; the chain's
    error is a pairing's over the R periods of a round), "scale",
    "remaining": (1 + chain) x scale - 1 (a decay about proportional to the
    conductances)}; None where it cannot be measured.  `tables`: rec's
    PeriodTables at scale 1."""
    if not bias_measurable(rec):
        return None
    d = debiased(rec, tables) if d is None else d
    R = rec.recorded_periods
    return {"per_pairing": d.pairing, "per_pairing_error": d.pairing_error, "tables": d.tables,
            "chain": d.chain, "chain_error": d.pairing_error / R, "scale": float(scale),
            "remaining": (1 + d.chain) * float(scale) - 1}


def bias_sigma(b):
    """The relative error a pairing bias (:func:`pairing_bias`) adds to the
    late heating times, one standard deviation: what the scale left of the
    chain's bias and the error of its measure, in quadrature (0 for None)."""
    return 0.0 if b is None else float(np.hypot(b["remaining"], b["chain_error"]))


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
    return {f"{n} {f:.0%}" for n in observables_of(rec) for f in FRACTIONS}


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


#: the numbers of a kept pairing bias (:func:`pairing_bias`)
BIAS_KEYS = ("per_pairing", "per_pairing_error", "tables", "chain", "chain_error", "scale",
             "remaining")


def no_interval(rec, attrs, tables):
    """Why the extrapolation (its root attributes `attrs`, `tables`
    collision tables) of the Recording `rec` gets no interval, before one
    is measured; None where it may get one."""
    R = rec.recorded_periods
    if R < 2 * JACKKNIFE_BLOCK:
        return (f"an interval needs {2 * JACKKNIFE_BLOCK} recorded periods or more "
                f"(time.recorded_periods): {rec.path} has {R}")
    if rec.inner_T is None:
        return (f"an interval needs the DEM's temperatures at the recorded boundaries "
                f"(/record/boundaries/temperature): {rec.path} has none")
    if not interval_applies(attrs, R, tables):
        return "the interval is measured for the default chain (a cycle of every recorded period)"
    return None


def answer(rec, extrapolated, scheme_name="exact"):
    """The heating times of an extrapolation (an
    :class:`~extrapolate.files.inputs.Extrapolated` of the Recording `rec`)
    with their interval: {"sampling": {"NAME F%": relative, one standard
    deviation} (empty: no interval, see "why"), "times": {"gap 50%":
    [s after t1, +- s], "std 50%": ..., ...} (NaN: not reached in the
    extrapolated periods), "why": text or None, "bias": the pairing's
    bias (:func:`pairing_bias`; None: not measured)}.  The interval is the
    jackknife's (:func:`interval`) and what the scale left of the
    pairing's bias with its error (:func:`bias_sigma`), in quadrature, for
    the default chain only.  The interval is the one the extrapolation
    keeps, or measured now (the recording's rows read) where it keeps none
    that fits."""
    if not rec.thermal:
        return {"sampling": {}, "times": {}, "bias": None, "why": "a recording of the motion "
                "only (no heat engine) has no temperatures: no heating times, no interval"}
    attrs = extrapolated.attrs
    iv, bias, why = None, None, no_interval(rec, attrs, extrapolated.tables)
    if why is None:
        periods = answer_periods(attrs, rec.recorded_periods)
        scale = float(attrs.get("conductance_scale", 1.0))
        kept = _stored_interval(attrs, scheme_name, periods, rec)
        # not kept by `run`: measured now, from one set of tables
        iv, bias = interval_and_bias(rec.path, scheme_name, periods, scale) \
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
    hot = hot_labels(rec.T0)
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
        for f, v in fall_times(t, series, FRACTIONS).items():
            key = f"{name} {f:.0%}"
            times[key] = [v, None if sigma.get(key) is None else sigma[key] * v]
    return {"sampling": sigma, "times": times, "why": why, "bias": None if why else bias}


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
    MIN_RECORDED).  Its text: :func:`check_text` (also `verdict`);
    ``result["recorded"]`` reads a field, as the dict it was."""
    recorded: Recorded | None
    reference: Bias | None
    sampling: float | None
    cost: dict | None
    recorded_periods: int
    tolerance: float
    pairing: Debiased | None = None
    tau: float | None = None          # s, the recorded period

    def __getitem__(self, name):
        return getattr(self, name)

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


def check(recording, scheme_name="exact", max_reference=None, horizon=None, tolerance=TOLERANCE):
    """The :class:`Check` of `recording` (a path) for `horizon` periods at
    `tolerance`.  Needs the DEM's temperatures, and MIN_RECORDED recorded
    periods or MIN_FIELDS + 1 reference boundaries (max_reference: use at
    most that many)."""
    inputs = open_inputs(recording, reference="optional", rows=True)
    rec, ref = inputs.recording, inputs.reference
    _checkable(rec, recording)
    n_ref = 0 if ref is None else min(len(ref.time), max_reference or len(ref.time))
    recorded_ok = rec.recorded_periods >= MIN_RECORDED and rec.inner_T is not None
    if n_ref < MIN_FIELDS + 1 and not recorded_ok:
        raise ValueError(f"{recording}: {rec.recorded_periods} recorded and "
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
                raise ValueError(f"{recording}: the bed is at one temperature at t1 in "
                                 f"/reference ({ref_T[0].max():g} K): its spread has nothing "
                                 "to decay, nothing to check")
            own = [log_decay(ref_T[k], ref_T[k + 1], C) for k in range(n_ref - 1)]
            out.reference = bias([[tables.through(ref_x[k], ref_T[k], q)
                                   for q in range(rec.recorded_periods)]
                                  for k in range(n_ref - 1)], own)
            out.sampling = sampling_error(own, rec.recorded_periods)
    widest = out.recorded and out.recorded.widest
    if horizon is not None and widest and widest[1]:
        out.cost = cost(inputs.attrs, rec.recorded_periods, widest[1], horizon, tolerance)
    return out


def check_text(c):
    """The :class:`Check` `c` as lines: the verdicts from the recorded
    periods, from the reference periods, and the cost, each found."""
    lines = []
    if c.recorded is not None:
        lines += [verdict(c.recorded.bias, "recorded"),
                  interval_verdict(c.recorded, c.recorded_periods, c.tolerance)]
    if c.pairing is not None:
        lines.append(pairing_verdict(c.pairing))
    if c.reference is not None:
        lines += [verdict(c.reference), sampling_verdict(c.sampling, c.recorded_periods)]
    if c.cost is not None:
        lines.append(cost_verdict(c.cost))
    return "\n".join(lines)


def cost(attrs, recorded_periods, sampling, horizon, tolerance=TOLERANCE):
    """What an answer within `tolerance` (relative: the interval, one
    widened standard error, of the least known heating time) costs over
    `horizon` periods on the drum whose recording has the root attributes
    `attrs`: {"needed": recorded periods
    (:func:`periods_for`, at least R),
    "seconds_recorded": s of DEM (until t0, and the recorded periods at this
    recording's pace a period), "seconds_full": s of the full DEM over the
    horizon (until t0, R + horizon plain periods: the reference periods'
    median, or the recorded pace where there are none), "gain", "plain":
    whether the plain period was measured}; seconds NaN without timings."""
    until, record, plain, R = timing.dem_seconds(attrs)
    per_recorded = record / R
    measured = bool(np.isfinite(plain))
    plain = plain if measured else per_recorded
    needed = periods_for(sampling, recorded_periods, tolerance)
    spent = until + needed * per_recorded
    full = until + (needed + horizon) * plain
    return {"horizon": horizon, "tolerance": tolerance, "needed": needed,
            "seconds_recorded": spent, "seconds_full": full, "gain": full / spent,
            "plain": measured}


def cost_verdict(c):
    """One line of :func:`cost`."""
    if not (np.isfinite(c["seconds_recorded"]) and np.isfinite(c["seconds_full"])):
        return (f"for {c['horizon']} periods within {c['tolerance']:.0%}: record "
                f"{c['needed']} periods; what that costs in DEM seconds is not known: the "
                "recording has no timings (root attributes seconds_until_t0 and "
                "seconds_record, docs/data-contract.md)")
    plain = "" if c["plain"] else " (no plain periods measured: the recorded pace stands for them)"
    return (f"for {c['horizon']} periods within {c['tolerance']:.0%}: record {c['needed']} "
            f"periods, {c['seconds_recorded']:.4g} s of DEM with t0, against "
            f"{c['seconds_full']:.4g} s for the full DEM{plain}: {c['gain']:.3g}x")


def interval_verdict(r, recorded_periods, target=TOLERANCE):
    """One line: the interval the recorded periods give the heating times
    (the jackknife), the least known of them, and the recorded periods that
    would bring that one to `target`."""
    if r.widest is None:
        return (f"the interval of the heating times needs at least {2 * JACKKNIFE_BLOCK} recorded "
                "periods, and heating times the cycle reaches")
    key, worst = r.widest
    needed = periods_for(worst, recorded_periods, target)
    more = (f"about {needed} recorded periods would bring it to {target:.0%}" if needed >
            recorded_periods else f"within {target:.0%}")
    told = ", ".join(f"{k} +-{e:.1%}" for k, (_, e) in r.times.items() if e is not None)
    return (f"the {recorded_periods} recorded periods give the extrapolation's heating times "
            f"(after t1) these intervals, one standard error (a jackknife over the recorded "
            f"periods, widened for its {recorded_periods // JACKKNIFE_BLOCK - 1} degrees of "
            f"freedom: twice it is the 95 % interval): {told}; the widest to 50 or 25 %, {key}, "
            f"+-{worst:.1%}: {more}")


def pairing_verdict(d):
    """One line: the cross-validation's bias split into the tables' and the
    pairing's, what each chain carries of it, and what `run` does."""
    R = d.before.count
    removed = (f"run --conductance-scale auto would scale the conductances by {d.scale:.4g}"
               if d.applied else f"below {DEBIAS:.0%} (or not significant) at a pairing: "
               "--conductance-scale auto keeps the recorded conductances")
    return (f"of that bias, a pairing adds {d.pairing:+.1%} +- {d.pairing_error:.1%} of a "
            f"period's decay and the tables alone {d.tables:+.2%} (each field through its own "
            f"table): the default cycle, which pairs once a round of {R} periods, "
            f"{d.chain:+.2%} +- {d.pairing_error / R:.2%} a period, which the interval of "
            f"run's heating times holds ({removed}); chains that pair every period (none, "
            f"random, blocks) up to {d.tables + d.pairing:+.1%}; what else makes a cycle "
            "heat early or late (its mixing) this does not see (docs/trust.md section 17)")


def sampling_verdict(error, recorded_periods, target=TOLERANCE):
    """One line: how far the heating times can be off from the recorded
    periods' sampling of the flow alone, and how many recorded periods
    would bring that to `target` (relative)."""
    if error is None:
        return (f"the sampling error of the {recorded_periods} recorded periods needs at least "
                f"{2 * BATCH} reference periods")
    needed = math.ceil(recorded_periods * (error / target) ** 2)
    more = (f"about {needed} recorded periods would bring it to {target:.0%}" if needed >
            recorded_periods else f"within {target:.0%}")
    return (f"the {recorded_periods} recorded periods sample the flow's decay to +-{error:.1%} "
            "(one standard deviation, from the reference periods): the extrapolation's late "
            "heating times can be off by about that much, early or late, on top of any bias "
            f"(docs/trust.md, ten recordings: up to 2.2 times it); {more}")


def verdict(b, fields="reference"):
    """One line: whether the extrapolation's assumption holds on this drum,
    from the DEM's fields after t1 (`fields` "reference") or at the
    recorded boundaries ("recorded": each through the other recorded
    periods)."""
    v = b.verdict()
    said = {"consistent": f"the assumption holds to within {TOLERANCE:.0%}",
            "undecided": f"not resolved: more {fields} periods would tell"}.get(
        v, f"the recorded periods conduct {v} than the flow after them: the "
           "extrapolation's assumption does not hold here, and its heating times can be off "
           "by more than that, early or late: check them against twins")
    where = ("the DEM's fields after t1, replayed through the recorded periods" if fields ==
             "reference" else "the DEM's field at each recorded boundary, replayed through "
             "the other recorded periods")
    count = f"{b.count} {'reference' if fields == 'reference' else 'recorded'} periods"
    return (f"{where}, decay {b.bias:+.1%} +- {b.error:.1%} against the DEM's own next "
            f"period ({count}): {said}")
