"""What accuracy costs in time: a sweep of the extrapolation's settings.

For each recording (recorded at every DEM step or as finely as wanted:
keeping every n-th sample serves every coarser n) and each point of the grid
(pairing period as a group of M recorded periods, chain mode among the
recording's tables, sampling factor n, maximum collision duration, scheme),
one extrapolation over the recording's reference periods, measured in the
same process.

Accuracy: the errors against the full DEM (Eq. 9 cells, mean and worst over
the reference periods; Eq. 10), the recorded periods' own error (replayed
from the DEM's T at their start against the DEM at t1: what sampling and
splitting cost, free of the pairing and of chaos), and, given twin DEMs
(perturbed at t1 by 1e-7 m: the DEM's own spread), observables chaos does
not scramble: the times the hot/cold gap and std(T) take to fall to 50 and
25 % of their start, inside the DEM's and the twins' range or not, and
std(T) at every boundary in twin spreads against the twins' own.

Cost: the table's rows and bytes, the peak Python-heap memory (tracemalloc)
of the replay and of the table's build, the seconds of the pairing, the
build and the replay (per period and per drum rotation), and the cost as the
user pays it: the DEM seconds to make the recording the setting needs
(until t0, then plain DEM up to the first recorded period it uses, then
recorded periods) plus the extrapolation's, against the full DEM's to the
same horizon.  Each table is built once and replayed by every scheme and
chain that needs it.  Rows are plain dicts, written as CSV.
"""
from __future__ import annotations

import itertools
import time
import warnings
from typing import NamedTuple

import numpy as np

from ..errors import RecordingError
from ..files.inputs import open_inputs
from ..files.outputs import refuse_overwrite, write_csv
from ..files.series import Series
from ..files.table_store import scratch, storage_bytes
from ..method import chain as chains, motion
from ..method.extrapolation import Settings, periods, replay_recorded
from ..method.replay import SCHEMES
from ..observables import JUDGED_FRACTIONS, inside
from ..parallel import mapper
from ..pipeline.tables import Tables, traced
from . import timing
from .compare import compare_series, recorded_period_error

#: the default grid: sampling factors, maximum durations (DEM steps; None:
#: collisions kept whole), schemes, groups of recorded periods per pairing
#: period and chain modes (those a recording cannot give are left out)
GRID = {"sample_factor": (1, 2, 5, 10, 20), "max_duration": (1, 5, 10, 20, 50, 100, None),
        "scheme": tuple(SCHEMES), "group": (1, 2, 4), "chain": ("none", "cycle", "random"),
        "tables": (2, 4, 8)}
#: the small grid (`study --grid small`): the full one with fewer n and maxima
SMALL_GRID = dict(GRID, sample_factor=(1, 5), max_duration=(1, 10, None))
#: the paper's reference settings
PAPER = {"sample_factor": 10, "max_duration": 10}
#: times (s after t1; their errors relative to that) to these fractions of the
#: value at t1, of the gap and of std(T)
FALLS = tuple((name, f) for name in ("gap", "spread") for f in JUDGED_FRACTIONS)
FIELDS = ("recording", "pairing_period_s", "tau_rotations", "group", "chain", "tables",
          "sample_factor", "max_duration", "scheme", "max_slots",
          "eps_rel_mean", "eps_rel_worst", "exchange_error_mean", "recorded_eps_rel",
          "recorded_max_error_K", "rows", "table_bytes", "peak_memory_bytes",
          "peak_memory_table_bytes", "seconds_per_period", "seconds_per_rotation",
          "seconds_table", "seconds_pairing",
          "dem_seconds_recording", "seconds_user", "seconds_full_dem", "gain_user",
          *(f"{name}_t{int(100 * f)}_{what}" for name, f in FALLS
            for what in ("s", "dem_s", "error", "inside")),
          "spread_inside_fraction", "spread_mean_spreads", "spread_twins_mean_spreads",
          "twins_worst_time_error", "eps_rel_twins_median", "within_spread")


class Point(NamedTuple):
    """One setting a study measures: the pairing period in recorded periods
    (`group`), the chain and its tables, the sampling factor n, the
    maximum collision duration (DEM steps; None: whole) and the scheme."""
    group: int
    chain: str
    tables: int | None
    sample_factor: int
    max_duration: int | None
    scheme: str


def points(grid=GRID, recorded_periods=None):
    """The Points of a grid.  ``dem``
    ignores the maximum duration (one-slot rows), so it gets one point per
    n; a chain ``none`` has one table; given the recording's R, groups
    longer than R and chains of more tables than fit are left out (a chain
    of one table is ``none``); without R, chains take every table (None)."""
    out = []
    for g, c, L, n, d, s in itertools.product(
            grid.get("group", (1,)), grid.get("chain", ("none",)), grid.get("tables", (None,)),
            grid["sample_factor"], grid["max_duration"], grid["scheme"]):
        if recorded_periods is None:
            L = 1 if c == "none" else None
        else:
            if g > recorded_periods:
                continue
            L = 1 if c == "none" else recorded_periods // g if L is None else L
            if L > recorded_periods // g:
                continue
            c = "none" if L == 1 else c
        if not SCHEMES[s].uses_max_duration:
            d = None
        if (g, c, L, n, d, s) not in out:
            out.append(Point(g, c, L, n, d, s))
    return out


def by_table(points, recording_sample_every):
    """The points grouped by the collision tables they need (their group
    and :meth:`Settings.table_key`), in first-seen order:
    [((group, key), [Point, ...]), ...]."""
    groups = {}
    for p in points:
        key = Settings(sample_factor=p.sample_factor, max_duration=p.max_duration,
                       scheme=p.scheme).table_key(recording_sample_every)
        groups.setdefault((p.group, key), []).append(p)
    return list(groups.items())


def _extrapolate(rec, chain, stores, sch, tau):
    """The chain's recorded periods replayed in order from the DEM's T at
    their start, then temperatures and positions by particle at t1 + k
    tau, k = 0..K (a Series), and the seconds of those K periods."""
    recorded = replay_recorded(rec, chain, sch, stores)
    ends = [rec.end_position(e) for _, e in chain.spans]
    T, x = [], []
    t = time.perf_counter()
    for _, b, p, Tk in periods(rec.T1, chain, stores, sch):
        T.append(Tk.copy())
        x.append(motion.place(ends[b], p))
    seconds = time.perf_counter() - t
    times = rec.t1 + tau * np.arange(len(chain.sequence) + 1)
    return Series("extrapolated", times, np.array(T), np.array(x)), recorded, seconds


def spread_in_twin_spreads(boundaries, label, twins):
    """std(T) of `label` (and of each twin, against the others) at every
    boundary after t1 (`boundaries`: a Comparison's rows), as its deviation
    from the full DEM's in units of
    the twins' root-mean-square deviation from it.  Returns (mean |.| of
    `label`, the largest of the twins' own means (each twin against the
    other twins), the fraction of boundaries where `label` is inside the
    DEM-and-twins envelope)."""
    rows = [b for b in boundaries if b["k"] > 0 and label in b
            and all(t in b for t in twins)]
    dem = np.array([b["full_dem"]["spread"] for b in rows])
    x = np.array([b[label]["spread"] for b in rows])
    tw = np.array([[b[t]["spread"] for t in twins] for b in rows]).reshape(len(rows), -1)
    dev = tw - dem[:, None]
    rms = np.sqrt(np.mean(dev ** 2, axis=1))
    within = inside(x, np.column_stack([tw, dem]), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        own = float(np.mean(np.abs(x - dem) / rms))
        if tw.shape[1] < 2:
            return own, float("nan"), float(within.mean())
        others = [float(np.mean(np.abs(dev[:, k]) /
                                np.sqrt(np.mean(np.delete(dev, k, axis=1) ** 2, axis=1))))
                  for k in range(tw.shape[1])]
    return own, max(others), float(within.mean())


def _observables(report, twins):
    """The row's fields on fall times, std(T) and Eq. 9 against the twins."""
    out = {"twins_worst_time_error": float("nan")}
    for name, f in FALLS:
        col = f"{name}_t{int(100 * f)}"
        x, dem = report.fall_time("e", name, f), report.fall_time("full_dem", name, f)
        tw = [report.fall_time(t, name, f) for t in twins]
        out[f"{col}_s"], out[f"{col}_dem_s"] = _num(x), _num(dem)
        out[f"{col}_error"] = (x - dem) / dem if x is not None and dem else float("nan")
        known = twins and x is not None and dem is not None and None not in tw
        out[f"{col}_inside"] = (min(tw + [dem]) <= x <= max(tw + [dem])) if known else ""
        if known:        # the largest relative distance of a twin's time from the DEM's
            out["twins_worst_time_error"] = np.nanmax(
                [out["twins_worst_time_error"], *(abs(v - dem) / dem for v in tw)])
    if twins:
        own, theirs, inside = spread_in_twin_spreads(report.boundaries, "e", twins)
        later = [b for b in report.boundaries if b["k"] > 0 and "e" in b]
        out.update(spread_mean_spreads=own, spread_twins_mean_spreads=theirs,
                   spread_inside_fraction=inside,
                   eps_rel_twins_median=float(np.median([np.mean([b[t]["eps_rel"] for b in later])
                                                         for t in twins])))
        out["within_spread"] = bool(all(out[f"{n}_t{int(100 * f)}_inside"] is True
                                        for n, f in FALLS) and own <= theirs)
    else:
        out.update(spread_mean_spreads=float("nan"), spread_twins_mean_spreads=float("nan"),
                   spread_inside_fraction=float("nan"), eps_rel_twins_median=float("nan"),
                   within_spread="")
    return out


def _num(v):
    return float("nan") if v is None else float(v)


class Studied(NamedTuple):
    """A recording as a study uses it, read once: the Recording, its
    reference boundaries (the full DEM), its twins' ({label: Series}), its
    period in rotations and the DEM's seconds (:func:`timing.dem_seconds`)."""
    path: str
    rec: object
    ref: Series
    others: dict
    tau_rotations: float
    dem_seconds: tuple


def load_studied(path, twins=()):
    """The recording at `path` and its twins, read and checked once
    (:func:`~extrapolate.files.inputs.open_inputs`): the recording
    complete, thermal, with reference periods to compare with; each twin
    another run with the recording's reference boundaries."""
    inputs = open_inputs(path, twins=twins, reference="optional", rows=True)
    rec = inputs.recording
    stopped = ("after t1, during its reference periods" if np.all(np.isfinite(rec.x1))
               else "before t1")
    why = (f"it is incomplete (the run stopped {stopped})" if not rec.complete else
           "it has no temperatures (a scene without conduction)" if not rec.thermal else None)
    if why is None and (rec.reference_time is None or len(rec.reference_time) < 2):
        why = ("it has no reference period of full DEM after t1 (record it with "
               "time.reference_periods >= 1)")
    if why:
        raise RecordingError(f"{path}: cannot be studied: {why}")
    t = rec.reference_time
    for s in inputs.twins.values():
        if len(s.time) != len(t) or not np.allclose(s.time, t, rtol=0, atol=1e-9):
            raise RecordingError(f"{s.path}: its reference boundaries are not those of {path} "
                                 "(a twin for the study is the same scene perturbed at t1, "
                                 "time.perturb_at = \"t1\", with as many reference periods)")
    return Studied(str(path), rec, inputs.reference, inputs.twins,
                   float(inputs.attrs.get("tau_rotations", np.nan)),   # drum.py's
                   timing.dem_seconds(inputs.attrs))


def build_chains(rec, group, modes, seed=0):
    """{(mode, tables): (Chain, seconds to build it)} for the Recording's
    reference horizon at pairing periods of `group` recorded periods: the
    pairings a study's points share, made once."""
    count = (len(rec.reference_time) - 1) // group
    out = {}
    for mode, tables in modes:
        t = time.perf_counter()
        chain = chains.build(rec, mode, count, seed, group, tables)
        out[mode, tables] = chain, time.perf_counter() - t
    return out


def _traced_extrapolation(rec, chain, tables, use, name, tau):
    """The chain extrapolated by the scheme `name` from the tables `use`:
    (its series, the recorded period's T (K), replay seconds, peak bytes)."""
    sch = tables.scheme(name)
    stores = tables.stores(sch, use)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        (series, recorded, seconds), _, peak = traced(_extrapolate, rec, chain, stores, sch, tau)
    return series, recorded, seconds, peak


def _accuracy(r, rp):
    """The row's errors from compare_series' report `r` of the
    extrapolation "e" and the recorded period's error `rp`."""
    later = [b["e"] for b in r.boundaries if b["k"] > 0 and "e" in b]
    return {"eps_rel_mean": float(np.mean([e["eps_rel"] for e in later])),
            "eps_rel_worst": float(np.max([e["eps_rel"] for e in later])),
            "exchange_error_mean": float(np.mean([abs(e["exchange_error"]) for e in later])),
            "recorded_eps_rel": rp["eps_rel"], "recorded_max_error_K": rp["max_error"]}


def measure_table(studied, table, members, chain_of, cells=40, seed=0, workdir=None):
    """The points `members` that share the tables `table` = (group, key) of
    the recording `studied` (:func:`load_studied`):
    the tables of every span of `group` recorded periods are built once
    (their seconds and peak memory are every member's that uses them),
    then each chain and scheme extrapolates the recording over its
    reference periods from them, in this process, and is compared with the
    full DEM (and the twins, whose boundaries must be the recording's).
    Members that differ only by a maximum duration giving the same table
    are the same computation, measured once.  chain_of: {(chain mode,
    tables): (Chain, its seconds)} (:func:`build_chains`).  Returns one row (FIELDS)
    per member."""
    group, (n, max_slots) = table
    recording, rec, ref, others = studied.path, studied.rec, studied.ref, studied.others
    count = (len(ref.time) - 1) // group
    labels = list(others)
    rotations = group * studied.tau_rotations
    until_t0, record_s, plain_s, R = studied.dem_seconds
    recorded_s = record_s / R
    spans = chains.spans(R, group, "random")
    tau = group * rec.tau
    full = until_t0 + R * plain_s + count * group * plain_s     # s, the full DEM's
    with scratch(workdir) as f:
        tables = Tables(rec, f, spans, (n, max_slots), traced_build=True)
        stored = [storage_bytes(g) for g in tables.groups]
        measured = {}
        for p in members:
            c, L, name = p.chain, p.tables, p.scheme
            if (c, L, name) in measured:
                continue
            chain, seconds_pairing = chain_of[c, L]
            use = list(range(len(spans)))[-len(chain.spans):]
            series, recorded, seconds, peak = _traced_extrapolation(rec, chain, tables, use,
                                                                    name, tau)
            r = compare_series(rec, ref, {"e": series, **others}, cells=cells, seed=seed)
            seconds_table = sum(tables.seconds[q] for q in use)
            first = int(chain.spans[0, 0])          # the DEM runs plain until here
            dem_recording = until_t0 + first * plain_s + (R - first) * recorded_s
            user = dem_recording + seconds_pairing + seconds_table + seconds
            measured[c, L, name] = {
                "recording": str(recording), "pairing_period_s": tau,
                "tau_rotations": rotations, "group": group, "chain": c, "tables": len(use),
                "sample_factor": n, "scheme": name,
                "max_slots": "none" if max_slots is None else max_slots,
                **_accuracy(r, recorded_period_error(rec, recorded, cells=cells, seed=seed)),
                "rows": int(sum(tables.rows[q] for q in use)),
                "table_bytes": int(sum(stored[q] for q in use)),
                "peak_memory_bytes": int(peak),
                "peak_memory_table_bytes": int(max(tables.peak_bytes[q] for q in use)),
                "seconds_per_period": seconds / count,
                "seconds_per_rotation": seconds / count / rotations,
                "seconds_table": seconds_table, "seconds_pairing": seconds_pairing,
                "dem_seconds_recording": dem_recording, "seconds_user": user,
                "seconds_full_dem": full, "gain_user": full / user,
                **_observables(r, labels)}
    return [dict(measured[p.chain, p.tables, p.scheme],
                 max_duration="none" if p.max_duration is None else p.max_duration)
            for p in members]


def _unfit(grid, R, chosen):
    """What of `grid` does not fit a recording of R recorded periods, its
    option named (None where every pairing period and chain asked for has a
    point among `chosen`)."""
    groups = grid.get("group", (1,))
    fit = [g for g in groups if g <= R]
    if not fit:
        return (f"no pairing period of {', '.join(map(str, groups))} recorded periods fits it "
                f"(--groups: choose M <= {R})")
    dropped = [c for c in grid.get("chain", ()) if c != "none"
               and not any(p.chain == c for p in chosen)
               and (any(R // g >= 2 for g in fit) or not chosen)]
    if not dropped:
        return None
    held = ", ".join(f"{R // g} with M = {g}" for g in fit)
    return (f"no chain {dropped[0]} of {', '.join(map(str, grid.get('tables', ())))} tables "
            f"fits it: a pairing period of M recorded periods gives R // M tables ({held}; "
            "--tables: choose fewer, or --groups a shorter pairing period, or --chains none)")


def _measure(args):
    return measure_table(*args)


def study(recordings, grid=GRID, cells=40, seed=0, csv_path=None, workers=1, progress=print,
          twins=()):
    """Every point of `grid` for every recording; the rows, also written
    to csv_path when the study is done (whole or not at all).  Each
    collision table is built once per recording and shared by the points
    that need it.  twins: twin DEMs of the one recording (perturbed at
    t1), for the observables against the DEM's own spread.  workers > 1
    measures tables in parallel processes (timings then share the cores)."""
    twins = [str(t) for t in twins]
    if twins and len(recordings) != 1:
        raise ValueError("twins are those of one recording: give one recording with them")
    if csv_path is not None:
        refuse_overwrite([*recordings, *twins], [csv_path])
    jobs = []
    for path in recordings:
        studied = load_studied(path, twins)
        rec = studied.rec
        sample_every, R = rec.sample_every, rec.recorded_periods
        chosen = points(grid, R)
        unfit = _unfit(grid, R, chosen)
        if unfit:
            raise ValueError(f"{path}: holds {R} recorded period{'s' * (R > 1)}: {unfit}")
        tables = by_table(chosen, sample_every)
        for g in sorted({group for (group, _), _ in tables}):
            modes = sorted({(p.chain, p.tables) for (group, _), members in tables if group == g
                            for p in members}, key=str)
            chain_of = build_chains(rec, g, modes, seed)
            jobs += [(studied, table, members, chain_of, cells, seed)
                     for table, members in tables if table[0] == g]
    total = sum(len(j[2]) for j in jobs)
    rows = []
    with mapper(workers) as map_:
        for group in map_(_measure, jobs):
            for row in group:
                rows.append(row)
                if progress:
                    progress(f"[study] {len(rows)}/{total}: tau {row['pairing_period_s']:.3g} s, "
                             f"chain {row['chain']}, "
                             f"n {row['sample_factor']}, max {row['max_duration']}, "
                             f"{row['scheme']}: eps_rel {100 * row['eps_rel_mean']:.2f} %, "
                             f"{row['seconds_per_period']:.3g} s/period")
    if csv_path is not None:
        write_csv(csv_path, FIELDS, rows)
    return rows


def pareto(cost, error):
    """Mask of the points no other point beats on both cost and error
    (lower is better for both)."""
    cost, error = np.asarray(cost, float), np.asarray(error, float)
    keep = np.ones(len(cost), bool)
    for k in range(len(cost)):
        better = (cost <= cost[k]) & (error <= error[k]) & ((cost < cost[k]) | (error < error[k]))
        keep[k] = not better.any()
    return keep


def summary(rows, twins=False):
    """The study's rows in words: the Pareto points of cost (s a rotation,
    or a period where a rotation is unknown) against the mean eps_rel, the
    cheapest point for each error level and, with twins, the cheapest
    inside the DEM's own spread."""
    cost = "seconds_per_rotation" if all(np.isfinite(r["seconds_per_rotation"])
                                         for r in rows) else "seconds_per_period"
    front = pareto([r[cost] for r in rows], [r["eps_rel_mean"] for r in rows])
    lines = [f"Pareto points ({cost} against mean eps_rel):"]
    lines += [f"  {setting(r)}: {r[cost]:.3g} s, "
              f"eps_rel {r['eps_rel_mean']:.2%} (worst {r['eps_rel_worst']:.2%}), "
              f"recorded period {r['recorded_max_error_K']:.3g} K"
              for r in sorted((r for r, k in zip(rows, front) if k), key=lambda r: r[cost])]
    lines += recommend(rows, cost=cost)
    if twins:
        lines.append(recommend_within_spread(rows))
    return "\n".join(lines)


def recommend(rows, levels=(0.01, 0.03), error="eps_rel_mean", cost="seconds_per_rotation"):
    """Plain words: for each error level, the cheapest measured point that
    reaches it, or the best point if none does.  Errors named eps_* are
    fractions (shown in %), the others are in K."""
    show = (lambda v: f"{v:.2%}") if error.startswith("eps") else (lambda v: f"{v:.3g} K")

    def what(r):
        return (f"{setting(r)} ({r[cost]:.3g} {cost.replace('_', ' ')}, "
                f"{error} {show(r[error])})")
    lines = []
    for level in levels:
        ok = [r for r in rows if r[error] <= level]
        if ok:
            lines.append(f"{error} <= {show(level)}: cheapest: {what(min(ok, key=lambda r: r[cost]))}")
        else:
            lines.append(f"{error} <= {show(level)}: no measured point reaches it; the lowest: "
                         f"{what(min(rows, key=lambda r: r[error]))}")
    return lines


def setting(r):
    """A row's setting in words."""
    chained = f", chain {r['chain']} of {r['tables']} tables" if r.get("chain", "none") != "none" else ""
    return (f"n = {int(r['sample_factor'])}, maximum duration {r['max_duration']} steps, "
            f"scheme {r['scheme']}, pairing period {float(r['pairing_period_s']):.3g} s{chained}")


def recommend_within_spread(rows, cost="seconds_user"):
    """Plain words: the cheapest point (by `cost`) of the cheapest
    recording-and-chain (pairing period, chain, tables) whose every point
    (every n, maximum duration and scheme) is inside the DEM's own spread
    (``within_spread``: times to 50 and 25 % of the gap and of std(T) in
    the DEM's and twins' range, std(T) no further from the DEM, in twin
    spreads, than the twins' own); a cheaper point inside whose neighbours
    are not is named as borderline.  If none is inside, the point with the
    smallest largest time error."""
    def inside(r):
        return r.get("within_spread") in (True, "True")

    errors = [f"{n}_t{int(100 * f)}_error" for n, f in FALLS]

    def worst(r):
        return max(abs(float(r[e])) for e in errors)

    configs = {}
    for r in rows:
        configs.setdefault((float(r["pairing_period_s"]), r.get("chain", "none"),
                            int(r.get("tables", 1))), []).append(r)
    robust = [r for group in configs.values() if all(map(inside, group)) for r in group]
    if not robust and not any(map(inside, rows)):
        r = min(rows, key=worst)
        return (f"no point is inside the DEM's own spread; the closest: {setting(r)} (times to "
                f"50 and 25 % within {worst(r):.1%} of the DEM's, std(T) "
                f"{float(r['spread_mean_spreads']):.2f} twin spreads from it on average against "
                f"the twins' {float(r['spread_twins_mean_spreads']):.2f})")
    lines = []
    if robust:
        r = min(robust, key=lambda r: float(r[cost]))
        lines.append(f"cheapest inside the DEM's own spread (with every n, maximum duration "
                     f"and scheme): {setting(r)}: {float(r[cost]):.4g} s as the user pays it "
                     f"(DEM {float(r['dem_seconds_recording']):.4g} s + extrapolation), against "
                     f"{float(r['seconds_full_dem']):.4g} s of full DEM; times to 50 and 25 % "
                     f"within {worst(r):.1%} of the DEM's")
    edge = [r for r in rows if inside(r) and (not robust or float(r[cost]) <
                                              min(float(q[cost]) for q in robust))]
    if edge:
        r = min(edge, key=lambda r: float(r[cost]))
        lines.append(f"borderline (inside, but not with every n, maximum duration and scheme "
                     f"of its recording and chain): {setting(r)}: {float(r[cost]):.4g} s")
    return "; ".join(lines)
