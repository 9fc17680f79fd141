"""Extrapolation against the full DEM, through fields and statistics.

At every period boundary present in both files: the mean temperature of the
initially hot and initially cold particles (the paper's Fig. 7), the bed's
temperature spread std(T) and Lacey's mixing index of the initial labels
(over the same Voronoi cells), the
Voronoi-cell errors of its Eq. 9 and the error on the energy exchanged
between consecutive boundaries (its Eq. 10), and the drift of total energy.
The same measures applied to a twin DEM (a second full DEM whose particles
were moved by ~1e-7 m at t0) give the yardstick: how far two DEMs that
should agree drift apart in the same measures.  Units: K, J, s, m.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
from scipy.spatial import cKDTree

from ..errors import FileError as CompareError, SettingError
from ..observables import (JUDGED_FRACTIONS, bounds, class_means, decay_per_period, fall_times,
                           group_means, hot_labels, inside, lacey, segregation, size_labels,
                           spread)
from . import timing
from .trust import answer


def matched(a, b, tol):
    """Index pairs (ia, ib) of the times a and b (s) equal within tol (s)."""
    out = []
    for ia, t in enumerate(a):
        ib = int(np.argmin(np.abs(b - t))) if len(b) else -1
        if ib >= 0 and abs(b[ib] - t) <= tol:
            out.append((ia, ib))
    return out


def seeds(x, cells, rng):
    """Voronoi seeds drawn in the bed: `cells` distinct particle centres of
    x (N, 3), m, chosen by rng; a seeded rng makes them repeatable."""
    if not 1 <= cells <= len(x):
        raise SettingError("cells", f"{{setting}} must be between 1 and the number of particles "
                                    f"({len(x)}), got {cells}")
    return x[rng.choice(len(x), cells, replace=False)]


def cell_means(x, T, tree, cells):
    """Mean T (K) and particle count in each Voronoi cell (nearest seed)."""
    cell = tree.query(x)[1]
    count = np.bincount(cell, minlength=cells)
    total = np.bincount(cell, weights=T, minlength=cells)
    with np.errstate(invalid="ignore", divide="ignore"):
        return total / count, count


def cell_error(ref_means, x, T, tree):
    """The paper's Eq. 9, absolute part: the mean over cells of |cell mean
    of the reference - cell mean of the other| (K), the other's particles
    (positions x (N, 3) m, temperatures T (N,) K) in the cells of `tree`'s
    seeds; cells empty in either are left out.  Returns (eps_abs, cells used)."""
    m, n = cell_means(x, T, tree, len(ref_means))
    used = np.isfinite(ref_means) & (n > 0)
    return float(np.abs(ref_means[used] - m[used]).mean()), int(used.sum())


def exchanged(T_a, T_b, C):
    """Sum of C_i |T_b,i - T_a,i| (J): the energy exchanged between two
    boundaries, the terms of the paper's Eq. 10."""
    return float(C @ np.abs(T_b - T_a))


def hot_particles(rec):
    """(N,) bool: the initially hot particles of the recording `rec`, above
    the middle of T(t0)'s range (K); CompareError if T(t0) is uniform."""
    hot = hot_labels(rec.own_T0)
    if hot.all() or not hot.any():
        raise CompareError(f"{rec.path}: T(t0) is uniform: no hot and cold particles"
                           + ("; a bed heated through its wall is compared by `extrapolate "
                              "heating REC EXT --twin TWIN`" if rec.wall_temperature is not None
                              else ""))
    return hot


#: Voronoi cells by default, and the fewest particles a cell holds on average then
CELLS, PER_CELL = 200, 10


def default_cells(n):
    """The Voronoi cells of a bed of n particles by default: CELLS, or
    fewer on a bed of fewer than CELLS x PER_CELL particles (n // PER_CELL)."""
    return max(1, min(CELLS, n // PER_CELL))


#: what a comparison's fall times and boundaries' times are measured from
TIME_AXIS = "fall times in s after t1; boundaries' time in s of the DEM"


@dataclasses.dataclass
class Comparison:
    """What :func:`compare_series` (and :func:`compare`, :func:`report`)
    measured, each series under its label (``full_dem``, the reference;
    the others as given).  `boundaries`: one row per reference boundary
    (JSON-ready, as :func:`compare_series` says); `fall_times`: {label:
    {"gap" | "spread": {fraction as text: s after t1, None where not
    reached}}}; `decay_per_period`: {label: std(T) of a period over the one
    before, None where not measured}.  :func:`report` adds the envelope of
    the twins, the recorded period's error, the timing table and the
    interval.  ``as_json()``: what ``compare --report`` writes."""
    recording: str
    others: dict                 # {label: path}
    particles: int
    cells: int
    seed: int
    tau: float                   # s
    particles_per_cell: dict     # {"mean", "min", "max"}
    gap_t0: float                # K
    gap_last_over_t0: float
    t1: float                    # s
    fall_times: dict
    decay_per_period: dict
    boundaries: list
    eps_rel_by_cells: dict | None = None
    envelope: dict | None = None
    recorded_period: dict | None = None
    timing: timing.Timing | None = None
    interval: dict | None = None

    def fall_time(self, label, name, fraction):
        """When `name` ("gap" or "spread") of series `label` falls to
        `fraction` of its first value, s after t1 (None: not within the
        boundaries compared)."""
        return self.fall_times[label][name][str(fraction)]

    @property
    def twins(self):
        """The labels of the twin DEMs compared (those starting "twin")."""
        return [k for k in self.others if k.startswith("twin")]

    def as_json(self):
        """The report as ``compare --report`` writes it (docs/data-contract.md)."""
        out = {"recording": self.recording, "others": self.others, "particles": self.particles,
               "cells": self.cells, "seed": self.seed, "tau": self.tau,
               "particles_per_cell": self.particles_per_cell, "gap_t0": self.gap_t0,
               "gap_last_over_t0": self.gap_last_over_t0, "time_axis": TIME_AXIS,
               "t1": self.t1, "fall_times": self.fall_times,
               "decay_per_period": self.decay_per_period, "boundaries": self.boundaries}
        if self.eps_rel_by_cells is not None:
            out["eps_rel_by_cells"] = self.eps_rel_by_cells
        out.update(envelope=self.envelope, recorded_period=self.recorded_period,
                   timing=None if self.timing is None else self.timing.as_json(),
                   interval=self.interval)
        return out

    @classmethod
    def from_json(cls, d):
        """The Comparison of a report as :meth:`as_json` made it (the file
        ``compare --report`` wrote, loaded)."""
        kw = {f.name: d[f.name] for f in dataclasses.fields(cls) if f.name in d}
        if kw.get("timing") is not None:
            kw["timing"] = timing.Timing(**kw["timing"])
        return cls(**kw)


def compare(inputs, cells=None, seed=0, cell_counts=()):
    """:func:`compare_series` of loaded files (:func:`~extrapolate.files.inputs.open_inputs`:
    the recording with its reference periods, extrapolations made from it,
    twins of it), each of inputs.series against the reference.
    cell_counts: also the mean eps_rel of every series over the boundaries
    after t1 for each of these Voronoi cell counts (``eps_rel_by_cells``).
    cells: None for :func:`default_cells`."""
    rec, ref, series = _thermal(inputs.recording), inputs.reference, inputs.series
    cells = default_cells(rec.n) if cells is None else cells
    out = compare_series(rec, ref, series, cells, seed)
    if cell_counts:
        out.eps_rel_by_cells = {str(c): mean_eps_rel(compare_series(rec, ref, series, c, seed),
                                                     series)
                                for c in cell_counts}
    return out


def mean_eps_rel(report, labels):
    """{label: mean eps_rel over the report's boundaries after t1 (k > 0)}."""
    rows = [b for b in report.boundaries if b["k"] > 0]
    return {label: float(np.mean([b[label]["eps_rel"] for b in rows if label in b]))
            for label in labels}


def _matched_pairs(rec, ref, others):
    """{label: {reference boundary index: the series' index}} of the
    boundaries the full DEM and each of `others` share; CompareError for a
    series of another bed or with none of them."""
    for label, s in others.items():
        if s.temperature.shape[1] != rec.n:
            raise CompareError(f"{s.path}: {s.temperature.shape[1]} particles, the recording "
                               f"has {rec.n}")
    tol = 1e-6 * rec.tau
    pairs = {label: dict(matched(ref.time, s.time, tol)) for label, s in others.items()}
    for label, s in others.items():
        if not pairs[label]:
            raise CompareError(f"{s.path}: none of its {len(s.time)} boundaries "
                               f"({_span(s.time)}) is one of the reference boundaries of "
                               f"{rec.path} ({_span(ref.time)}): nothing to compare")
    return pairs


def _boundary_rows(rec, ref, others, pairs, hot, cells, seed):
    """(one row per reference boundary, as compare_series returns them;
    the particles per Voronoi cell of each boundary)."""
    C = rec.heat_capacity
    sizes = size_labels(rec.radius)
    by_size = sizes.max() > 0

    def classes(T, x):
        means = class_means(T, sizes)
        return {"class_means": means, "class_gap": max(means) - min(means),
                "segregation": segregation(x, sizes)}
    energy0 = float(C @ ref.temperature[0])
    rows, counts, last = [], [], {}
    for a, t in enumerate(ref.time):
        h, c = group_means(ref.temperature[a], hot)
        drift = abs(float(C @ ref.temperature[a]) - energy0) / abs(energy0)
        tree = cKDTree(seeds(ref.position[a], cells, np.random.default_rng([seed, a])))
        row = {"k": a, "time": float(t), "gap": abs(h - c),
               "full_dem": {"hot": h, "cold": c, "energy_drift": drift,
                            "spread": spread(ref.temperature[a], C),
                            "lacey": lacey(ref.position[a], hot, tree)}}
        if by_size:
            row["full_dem"].update(classes(ref.temperature[a], ref.position[a]))
        ref_means, n_ref = cell_means(ref.position[a], ref.temperature[a], tree, cells)
        counts.append(n_ref)
        for label, s in others.items():
            b = pairs[label].get(a)
            if b is None:
                continue
            T, x = s.temperature[b], s.position[b]
            e_abs, used = cell_error(ref_means, x, T, tree)
            hh, cc = group_means(T, hot)
            out = {"hot": hh, "cold": cc, "eps_abs": e_abs, "eps_rel": e_abs / row["gap"],
                   "group_error": max(abs(hh - h), abs(cc - c)) / row["gap"],
                   "cells_used": used,
                   "energy_drift": abs(float(C @ T) - energy0) / abs(energy0),
                   "spread": spread(T, C), "lacey": lacey(x, hot, tree)}
            if by_size:
                out.update(classes(T, x))
            if label in last:           # Eq. 10 since this series' previous boundary
                pa, pb = last[label]
                e_dem = exchanged(ref.temperature[pa], ref.temperature[a], C)
                e_other = exchanged(s.temperature[pb], T, C)
                out["exchange_error"] = (e_dem - e_other) / e_dem if e_dem else 0.0
            last[label] = a, b
            row[label] = out
        rows.append(row)
    return rows, counts


def compare_series(rec, ref, others, cells=200, seed=0):
    """Compare the full DEM with each of `others`, on loaded series.

    rec : the Recording (its T0, heat capacities, tau); ref : the Series of
    its reference periods (the full DEM); others : {label: Series}.
    cells : Voronoi cells; seed : seeds the draw of their seeds.
    Returns a :class:`Comparison` (JSON-ready): one row per reference
    boundary, with the full DEM's group means, gap and energy drift (key ``full_dem``) and,
    per label, its group means, eps_abs (K), eps_rel, group_error (the
    larger error of the two group means over the gap), the Eq. 10 error and
    the energy drift; drifts are |sum C T - sum C T(t1) of the DEM| / sum C
    T(t1) of the DEM.  A bed of several sizes also gets, per series and
    boundary, each size class's mean temperature (``class_means``, K,
    smallest first), the largest difference between them (``class_gap``,
    K) and each class's :func:`~extrapolate.observables.segregation`.
    """
    hot = hot_particles(rec)
    rows, counts = _boundary_rows(rec, ref, others, _matched_pairs(rec, ref, others), hot,
                                  cells, seed)
    counts = np.concatenate(counts)
    gap0 = abs(np.subtract(*group_means(rec.own_T0, hot)))
    # fall times and decay over the boundaries every series has: all are
    # interpolated alike (an extrapolation with a longer pairing period has
    # fewer); the decay is then given per period tau of the recording
    labels = ["full_dem", *others]
    common = [r for r in rows if all(label in r for label in labels)]
    step = float(np.median(np.diff([r["time"] for r in common]))) if len(common) > 1 else 0.0
    decay = {label: decay_per_period([r[label]["spread"] for r in common]) for label in labels}
    return Comparison(
        rec.path, {k: s.path for k, s in others.items()}, rec.n, cells, seed, rec.tau,
        {"mean": float(counts.mean()), "min": int(counts.min()), "max": int(counts.max())},
        float(gap0), rows[-1]["gap"] / gap0, float(rec.t1), _fall_times(common, labels, rec.t1),
        {label: _json(d ** (rec.tau / step) if step else d) for label, d in decay.items()}, rows)


def _span(t):
    """Times t (s) as text: 't = a to b s'."""
    return f"t = {t[0]:.6g} to {t[-1]:.6g} s" if len(t) else "none"


def _json(v):
    """NaN as None (JSON has no NaN)."""
    return None if np.isnan(v) else v


def _fall_times(rows, labels, t1):
    """{label: {"gap": {fraction: s}, "spread": {...}}}: when the hot/cold
    gap and std(T) of each series fall to 75, 50, 25 and 10 % of their value
    at the first boundary, over the boundaries `rows` (s after `t1`, s; NaN:
    not within them: None).  JSON keys are the fractions as text."""
    t = [r["time"] - t1 for r in rows]
    return {label: {name: {str(f): _json(v) for f, v in
                           fall_times(t, [_observable(r, label, name) for r in rows]).items()}
                    for name in ("gap", "spread")}
            for label in labels}


def _thermal(rec):
    """The Recording `rec`, refused without temperatures."""
    if not rec.thermal:
        raise CompareError(f"{rec.path}: no temperatures (a scene without conduction)")
    return rec


def recorded_period(rec, extrapolated, cells=200, seed=0):
    """:func:`recorded_period_error` of an Extrapolated of the Recording
    `rec`, or None if it lacks the replayed recorded period."""
    T = extrapolated.recorded_period
    return None if T is None else recorded_period_error(rec, T, cells, seed)


def recorded_period_error(rec, T, cells=200, seed=0):
    """What sampling and collision splitting alone cost: T (N,) K, the
    recorded period replayed from the DEM's T(t0), against the DEM's T(t1),
    in the Voronoi cells of :func:`compare_series` at t1.
    Returns {eps_abs K, eps_rel, max_error K}."""
    hot = hot_particles(rec)
    tree = cKDTree(seeds(rec.x1, cells, np.random.default_rng([seed, 0])))
    e_abs = cell_error(cell_means(rec.x1, rec.T1, tree, cells)[0], rec.x1, T, tree)[0]
    gap = abs(np.subtract(*group_means(rec.T1, hot)))
    return {"eps_abs": e_abs, "eps_rel": e_abs / gap, "max_error": float(np.abs(T - rec.T1).max())}


def _observable(b, label, name):
    """Boundary b's value of `name` (gap, spread, lacey, class_gap;
    segregation: the smallest class's) for the series `label`."""
    if name == "gap":
        return abs(b[label]["hot"] - b[label]["cold"])
    return b[label][name][0] if name == "segregation" else b[label][name]


def _observables(report):
    """The names :func:`envelope` judges: those of every bed, and a size
    mixture's class gap and segregation."""
    mixture = "class_gap" in report.boundaries[0]["full_dem"]
    return ("gap", "spread", "lacey") + (("class_gap", "segregation") if mixture else ())


def _time_envelope(ft, label, twins, fractions, tolerance):
    """{"NAME F": `label`'s fall time against the DEM's and twins' (fall
    times `ft` of the report): see :func:`envelope`}."""
    times = {}
    for name in ("gap", "spread"):
        for f in fractions:
            key = str(f)
            dem, x = ft["full_dem"][name][key], ft[label][name][key]
            tw = [ft[t][name][key] for t in twins]
            if dem is None or x is None or None in tw:
                times[f"{name} {key}"] = {"value": x, "full_dem": dem, "twins": tw, "inside": None}
                continue
            lo, hi = (float(v) for v in bounds(tw + [dem]))
            narrow = hi - lo < tolerance * dem
            mean, sd = float(np.mean(tw + [dem])), float(np.std(tw + [dem], ddof=1))
            times[f"{name} {key}"] = {
                "value": x, "full_dem": dem, "lo": lo, "hi": hi,
                "inside": bool(inside(x, tw + [dem])),
                "within_tolerance_of_dem": bool(abs(x - dem) <= tolerance * dem) if narrow else None,
                "ensemble_mean": mean, "ensemble_sd": sd,
                "bias_in_sd": (x - mean) / sd if sd > 0 else None}
    return times


def envelope(report, label="extrapolated", fractions=JUDGED_FRACTIONS, tolerance=0.02):
    """Where `label` stands against the DEM's own spread, measured by the
    report's twins (labels starting with "twin"); None without twins.

    Per boundary that every twin and `label` have, for the gap, std(T) and
    Lacey's index: `label`'s value, the envelope [lo, hi] of the full DEM
    and the twins, whether the value is inside it, and its deviation from
    the DEM in twin spreads (the standard deviation of the twins' own
    deviations from the DEM; the one twin's |deviation| if there is one);
    for eps_rel (Eq. 9), whether `label` is at or below the twins' median
    (and, per cell count of ``eps_rel_by_cells``, its mean over the
    boundaries against the twins' median mean).
    For the times the gap and std(T) take to fall to `fractions` of their
    start: `label`'s, the envelope of the DEM's and the twins', inside or
    not, and (where that envelope is narrower than `tolerance` of the
    DEM's time) whether it is within `tolerance` of the DEM's; and its
    bias from the mean of the DEM and the twins in their standard
    deviation (``bias_in_sd``: a fairer yardstick than the range, which
    one more twin would leave with probability 2 / (twins + 2))."""
    twins = report.twins
    if not twins:
        return None
    rows = []
    for b in report.boundaries:
        if label not in b or not all(t in b for t in twins):
            continue
        row = {"k": b["k"], "time": b["time"]}
        for name in _observables(report):
            dem = _observable(b, "full_dem", name)
            x = _observable(b, label, name)
            tw = np.array([_observable(b, t, name) for t in twins])
            dev = tw - dem
            unit = float(np.std(dev, ddof=1)) if len(tw) > 1 else float(abs(dev[0]))
            lo, hi = (float(v) for v in bounds([*tw, dem]))
            row[name] = {"value": x, "full_dem": dem, "lo": lo, "hi": hi,
                         "inside": bool(inside(x, [*tw, dem])),
                         "spreads": (x - dem) / unit if unit else (0.0 if x == dem else None)}
        if b["k"] > 0:
            median = float(np.median([b[t]["eps_rel"] for t in twins]))
            row["eps_rel"] = {"value": b[label]["eps_rel"], "twins_median": median,
                              "at_or_below": bool(b[label]["eps_rel"] <= median)}
        rows.append(row)
    times = _time_envelope(report.fall_times, label, twins, fractions, tolerance)
    by_cells = {c: {"value": v[label], "twins_median": float(np.median([v[t] for t in twins])),
                    "at_or_below": bool(v[label] <= np.median([v[t] for t in twins]))}
                for c, v in (report.eps_rel_by_cells or {}).items()}
    return {"label": label, "twins": twins, "boundaries": rows, "fall_times": times,
            "eps_rel_by_cells": by_cells}


def report(inputs, cells=None, seed=0, cell_counts=(), timing_periods=100):
    """The report of ``extrapolate compare``, from loaded files (its one
    extrapolation and its twins): :func:`compare`, the envelope of the
    twins, the recorded period's own error, the timing table for
    `timing_periods` periods (None, with a warning, where the files lack
    timings) and the interval of the heating times (:func:`trust.answer`)."""
    out = compare(inputs, cells=cells, seed=seed, cell_counts=cell_counts)
    e = inputs.extrapolation
    out.envelope = envelope(out)
    out.recorded_period = recorded_period(inputs.recording, e, cells=out.cells, seed=seed)
    try:
        out.timing = timing.table(inputs.attrs, e.attrs, timing_periods,
                                  (inputs.recording.path, e.path), inputs.replicates)
    except timing.NoTiming as err:
        warnings.warn(f"no timing table: {err}", stacklevel=2)
    out.interval = _interval(answer(inputs.recording, e), out.envelope)
    return out


def _interval(a, env):
    """The interval of the extrapolation's heating times (trust.answer's
    Answer `a`; sampling None where it is not measured, with why), and,
    against the DEM and twins, whether their mean is inside +-2 sigma
    widened by the standard error of their mean (added to the fall times
    of the envelope `env`, where there is one)."""
    if a.sampling and env:
        for key, v in env["fall_times"].items():
            sigma = a.sampling.get(interval_key(*key.split()))
            if v["inside"] is None or sigma is None:
                continue
            n = len(env["twins"]) + 1
            v["interval"] = sigma * v["value"]          # s: fall times are after t1
            v["mean_in_interval"] = bool(abs(v["value"] - v["ensemble_mean"]) <= 2 * np.hypot(
                v["interval"], v["ensemble_sd"] / np.sqrt(n)))
    return {"sampling": a.sampling or None, "why": a.why, "bias": a.bias}


def interval_key(name, fraction):
    """The interval's key ("std 50%") of compare's observable `name` ("gap",
    "spread") and fraction (0.5 or "0.5")."""
    return f"{'std' if name == 'spread' else name} {float(fraction):.0%}"


def summary(r):
    """The report in a few lines of text."""
    lines = [f"{r.particles} particles, {r.cells} Voronoi cells "
             f"({r.particles_per_cell['mean']:.1f} particles per cell, "
             f"min {r.particles_per_cell['min']})",
             f"hot-cold gap: {r.gap_t0:.3g} K at t0; last reference boundary "
             f"{r.gap_last_over_t0:.1%} of it"]
    rp = r.recorded_period
    if rp:
        lines.append(f"recorded period replayed from t0 (sampling + splitting): eps_rel "
                     f"{rp['eps_rel']:.2%} at t1, max |dT| {rp['max_error']:.3g} K")
    labels = [k for k in r.others if k == "extrapolated" or k.startswith("twin")][:3]
    lines += _boundary_lines(r, labels) + _fall_time_lines(r)
    if r.envelope:
        lines += _envelope_lines(r)
    else:
        lines.append("no twin: these errors have no yardstick; a twin DEM (--twin TWIN.h5: the "
                     "same scene from the state at t1, every particle moved by 1e-7 m) gives "
                     "the DEM's own spread to judge them by (README: twins)")
    if r.timing:
        lines += _timing_lines(r.timing)
    return "\n".join(lines)


def _boundary_lines(r, labels):
    """The table of the period boundaries (Eq. 9 and 10, the groups' error
    of each of `labels`), and the size classes at the last."""
    head = f"{'k':>4} {'time s':>8} {'gap K':>7}" + "".join(
        f" {lab + ' eps_rel':>20} {'eps_abs K':>10} {'Eq.10':>8} {'groups':>7}" for lab in labels)
    lines = [head, "  (eps: Voronoi cells, Eq. 9; Eq.10: exchanged energy; groups: hot and "
                   "cold means, larger error over the gap)"]
    for row in r.boundaries:
        if row["k"] == 0:
            continue
        line = f"{row['k']:>4} {row['time']:>8.2f} {row['gap']:>7.3f}"
        for lab in labels:
            e = row.get(lab)
            line += (f" {e['eps_rel']:>20.2%} {e['eps_abs']:>10.4f} "
                     f"{e.get('exchange_error', float('nan')):>8.2%} "
                     f"{e['group_error']:>7.2%}") if e else " " * 48
        lines.append(line)
    last = r.boundaries[-1]
    if "class_means" in last["full_dem"]:
        lines.append(f"size classes (smallest first) at t = {last['time']:.2f} s: mean K / "
                     "segregation (class's distance from the bed's centroid over the bed's): "
                     + "; ".join(f"{lab} " + ", ".join(
                         f"{m:.3f} / {s:.3f}" for m, s in zip(last[lab]["class_means"],
                                                              last[lab]["segregation"]))
                         for lab in ["full_dem", *labels] if lab in last))
    return lines


def _fall_time_lines(r):
    """The times to 50 and 25 % of each run, the extrapolation's with its
    interval, and the interval's line."""
    ft = r.fall_times
    iv = r.interval
    sigmas = (iv or {}).get("sampling")
    lines = []
    for name, what in (("gap", "hot-cold gap"), ("spread", "std(T)")):
        def show(v, lab, f):
            sigma = (sigmas or {}).get(interval_key(name, f))
            if v is None:
                return "-"
            return (f"{v:.3g} +- {sigma * v:.2g}"
                    if sigma is not None and lab == "extrapolated" else f"{v:.3g}")
        lines.append(f"time (s after t1) for the {what} to fall to 50 % / 25 % of its value "
                     "at t1: " + ", ".join(
            f"{lab} {show(ft[lab][name]['0.5'], lab, 0.5)} / "
            f"{show(ft[lab][name]['0.25'], lab, 0.25)}" for lab in ft))
    if iv:
        lines.append("interval of the extrapolated times after t1: " + ", ".join(
                     f"{k} +-{e:.1%}" for k, e in (iv["sampling"] or {}).items() if e is not None)
                     + " (one standard error: a jackknife over the recorded periods, "
                     "widened, and " + _bias_words(iv.get("bias")) + "; twice it is the 95 % "
                     "interval; extrapolate check says whether to trust it)" if iv["sampling"] else
                     f"no interval of the extrapolated times: {iv['why']}")
    return lines


def _bias_words(b):
    """What the interval holds of the pairing's bias (cross_validation.pairing_bias)."""
    if b is None:
        return "no pairing bias (the recording cannot measure it)"
    return (f"the pairing's bias: {b['chain']:+.2%} +- {b['chain_error']:.2%} a period as "
            f"recorded, {b['remaining']:+.2%} left at the conductance scale {b['scale']:.4g}")


def _envelope_lines(r):
    """The extrapolation against the DEM and twins' envelope."""
    env = r.envelope
    rows = env["boundaries"]
    lines = [f"against the DEM and its {len(env['twins'])} twin(s), over {len(rows)} "
             "boundaries: " + "; ".join(
                 f"{name} inside the envelope at {sum(b[name]['inside'] for b in rows)}"
                 for name in _observables(r))
             + f"; eps_rel at or below the twins' median at "
             f"{sum(b['eps_rel']['at_or_below'] for b in rows if 'eps_rel' in b)} of "
             f"{sum('eps_rel' in b for b in rows)}"]
    for c, v in env["eps_rel_by_cells"].items():
        lines.append(f"  Eq. 9 with {c} cells, mean over the boundaries: {v['value']:.2%}, the "
                     f"twins' median {v['twins_median']:.2%}"
                     + ("" if v["at_or_below"] else " (ABOVE)"))
    for key, v in env["fall_times"].items():
        if v["inside"] is not None:
            value = (f"{v['value']:.3g} +- {v['interval']:.2g} s" if "interval" in v else
                     f"{v['value']:.3g} s")
            within = ("" if "mean_in_interval" not in v else
                      "; their mean " + ("inside" if v["mean_in_interval"] else "OUTSIDE")
                      + " its 2-sigma interval")
            lines.append(f"  time after t1 for the {key} fraction: {value}, DEM and twins "
                         f"{v['lo']:.3g}-{v['hi']:.3g} s: "
                         + ("inside" if v["inside"] else "OUTSIDE") + within
                         + ("" if v["bias_in_sd"] is None else
                            f"; {v['bias_in_sd']:+.1f} of their standard deviations from "
                            f"their mean {v['ensemble_mean']:.3g} s"))
    return lines


def _timing_lines(t):
    """The timing table and the gain lines."""
    d, e = t.full_dem, t.extrapolated
    lines = [f"{'seconds':<24} {'full DEM':>10} {'extrapolated':>13}"]
    for key, name in (("until_t1", "until t1"), ("pairing", "pairing"),
                      ("table", "collision table"), ("one_period", "one period"),
                      ("total", f"total, {t.periods} periods")):
        lines.append(f"{name:<24} {d[key]:>10.4g} {e[key]:>13.4g}")
    lines.append(f"gain: {t.gain_per_period:.0f}x per period, "
                 f"{t.gain_total:.1f}x over {t.periods} periods, counting the DEM "
                 f"until t1 ({t.recorded_periods} recorded periods: the check and the "
                 "interval need no more)"
                 + (f"; {t.gain_with_reference_check:.1f}x counting also the "
                    f"{t.dem_periods_measured} reference periods of plain DEM the check "
                    "from reference periods uses" if t.dem_periods_measured else ""))
    if t.replicates > 1:
        lines.append(f"the extrapolation's until t1: the wall clock of its {t.replicates} "
                     f"replicates recorded side by side; they took {t.dem_until_t1:.4g} s of "
                     "DEM")
    return lines
