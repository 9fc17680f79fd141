"""What accuracy costs in time: a sweep of the extrapolation's settings.

For each recording (one per pairing period, recorded at every DEM step or
as finely as wanted: keeping every n-th sample serves every coarser n) and
each point of the grid (sampling factor n, maximum collision duration,
scheme), one extrapolation over the recording's reference periods, measured
in the same process: the errors against the full DEM (Eq. 9 cells, mean and
worst over the reference periods; Eq. 10), the recorded period's own error
(replayed from T(t0) against the DEM at t1: what sampling and splitting
cost, free of the pairing and of chaos), the table's rows and bytes on disk,
the peak Python-heap memory (tracemalloc) of the replay and of the table's
build, and the seconds of the build and of the replay per period and per drum
rotation (the fair cost across pairing periods; give each recording reference
periods covering the same drum time, so that the errors are over the same
horizon too).  Each table is built once and replayed by every scheme and
every point that needs it.  Rows are plain dicts, written as CSV.
"""
from __future__ import annotations

import csv
import itertools
import multiprocessing
import signal
import tempfile
import time
import tracemalloc
import warnings

import h5py
import numpy as np

from . import motion
from .chain import Chain
from .compare import Series, compare_series, load_series, recorded_period_error
from .extrapolation import Settings, periods, replay_table, slot_seconds, write_table
from .outputs import refuse_overwrite, replacing
from .pairing import groups_of, pair
from .recording import RecordingError, read_recording
from .replay import SCHEMES, scheme
from .table_store import TableStore, storage_bytes

#: the issue's grid: sampling factors, maximum durations (DEM steps; None:
#: collisions kept whole) and schemes
GRID = {"sample_factor": (1, 2, 5, 10, 20), "max_duration": (1, 5, 10, 20, 50, 100, None),
        "scheme": tuple(SCHEMES)}
#: the paper's reference settings
PAPER = {"sample_factor": 10, "max_duration": 10}
FIELDS = ("recording", "pairing_period_s", "tau_rotations", "sample_factor", "max_duration",
          "scheme", "max_slots",
          "eps_rel_mean", "eps_rel_worst", "exchange_error_mean", "recorded_eps_rel",
          "recorded_max_error_K", "rows", "table_bytes", "peak_memory_bytes",
          "peak_memory_table_bytes", "seconds_per_period", "seconds_per_rotation",
          "seconds_table")


def points(grid=GRID):
    """(n, max_duration, scheme) of a grid; ``dem`` ignores the maximum
    duration (one-slot rows), so it gets one point per n."""
    out = []
    for n, d, s in itertools.product(grid["sample_factor"], grid["max_duration"], grid["scheme"]):
        if not SCHEMES[s].uses_max_duration:
            d = None
        if (n, d, s) not in out:
            out.append((n, d, s))
    return out


def by_table(points, recording_sample_every):
    """The points grouped by the collision table they need
    (:meth:`Settings.table_key`), in first-seen order:
    [(key, [(n, max_duration, scheme), ...]), ...]."""
    groups = {}
    for n, d, s in points:
        key = Settings(sample_factor=n, max_duration=d, scheme=s).table_key(recording_sample_every)
        groups.setdefault(key, []).append((n, d, s))
    return list(groups.items())


def _traced(fn, *args, **kwargs):
    """fn(*args, **kwargs), its wall-clock seconds and its peak Python-heap
    bytes (tracemalloc)."""
    tracemalloc.start()
    try:
        t = time.perf_counter()
        out = fn(*args, **kwargs)
        return out, time.perf_counter() - t, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def _extrapolate(rec, f_ext, store, sch, count):
    """The recorded period replayed from T(t0), then temperatures and
    positions by particle at t1 + k tau, k = 0..count (a Series), and the
    seconds of those count periods."""
    recorded = replay_table(rec.T0, store, sch)
    T, x = [], []
    t = time.perf_counter()
    for _, _, p, Tk in periods(rec.T1, Chain.single(f_ext, count), [store], sch):
        T.append(Tk.copy())
        x.append(motion.place(rec.x1, p))
    seconds = time.perf_counter() - t
    times = rec.t1 + rec.tau * np.arange(count + 1)
    return Series("extrapolated", times, np.array(T), np.array(x)), recorded, seconds


def measure_table(recording, key, members, cells=40, seed=0, workdir=None):
    """The points `members` that share the table `key`: the table is built
    once (its seconds and peak memory are every member's), then each scheme
    extrapolates the recording over its reference periods from it, in this
    process, and is compared with the full DEM.  Members that differ only by
    a maximum duration giving the same table are the same computation,
    measured once.  Returns one row (FIELDS) per member."""
    rec = read_recording(recording)
    ref = load_series(recording)
    count = len(ref.time) - 1
    with h5py.File(recording, "r") as f:
        rotations = float(f.attrs.get("tau_rotations", np.nan))   # written by drum.py
    f_ext = pair(rec.x1, rec.x0, groups_of(rec.radius, rec.material))
    n, max_slots = key
    with tempfile.TemporaryDirectory(dir=workdir) as tmp, h5py.File(f"{tmp}/table.h5", "w") as f:
        rows, seconds_table, peak_table = _traced(write_table, rec, f.create_group("table"),
                                                  n, max_slots)
        table_bytes = storage_bytes(f["table"])
        measured = {}
        for _, d, name in members:
            if name in measured:
                continue
            sch = scheme(name, rec.heat_capacity, slot_seconds(rec, n))
            store = TableStore(f["table"], whole_slots=sch.whole_slots, prepare=sch.prepare)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                (series, recorded, seconds), _, peak = _traced(_extrapolate, rec, f_ext, store,
                                                               sch, count)
            r = compare_series(rec, ref, {"e": series}, cells=cells, seed=seed)
            rp = recorded_period_error(rec, recorded, cells=cells, seed=seed)
            later = [b["e"] for b in r["boundaries"] if b["k"] > 0 and "e" in b]
            measured[name] = {
                "recording": str(recording), "pairing_period_s": r["tau"],
                "tau_rotations": rotations, "sample_factor": n, "scheme": name,
                "max_slots": "none" if max_slots is None else max_slots,
                "eps_rel_mean": float(np.mean([e["eps_rel"] for e in later])),
                "eps_rel_worst": float(np.max([e["eps_rel"] for e in later])),
                "exchange_error_mean": float(np.mean([abs(e["exchange_error"]) for e in later])),
                "recorded_eps_rel": rp["eps_rel"], "recorded_max_error_K": rp["max_error"],
                "rows": int(rows), "table_bytes": int(table_bytes),
                "peak_memory_bytes": int(peak), "peak_memory_table_bytes": int(peak_table),
                "seconds_per_period": seconds / count,
                "seconds_per_rotation": seconds / count / rotations,
                "seconds_table": seconds_table}
    return [dict(measured[s], max_duration="none" if d is None else d) for _, d, s in members]


def _measure(args):
    return measure_table(*args)


def _sample_every(path):
    """DEM steps between the samples of a recording the study can use:
    complete, thermal, with reference periods to compare with."""
    rec = read_recording(path, rows=False)
    why = ("it is incomplete (the run stopped before t1)" if not rec.complete else
           "it has no temperatures (a scene without conduction)" if not rec.thermal else None)
    if why is None:
        with h5py.File(path, "r") as f:
            if "reference/time" not in f or len(f["reference/time"]) < 2:
                why = ("it has no reference period of full DEM after t1 (record it with "
                       "time.reference_periods >= 1)")
    if why:
        raise RecordingError(f"{path}: cannot be studied: {why}")
    return rec.sample_every


def _ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)     # Ctrl-C is the parent's to handle


def study(recordings, grid=GRID, cells=40, seed=0, csv_path=None, workers=1, progress=print):
    """Every point of `grid` for every recording; the rows, also written
    to csv_path when the study is done (whole or not at all).  Each
    collision table is built once per recording and shared by the points
    that need it.  workers > 1 measures tables in parallel processes
    (timings then share the cores)."""
    if csv_path is not None:
        refuse_overwrite(recordings, [csv_path])
    jobs = [(rec, key, members, cells, seed) for rec in recordings
            for key, members in by_table(points(grid), _sample_every(rec))]
    total = sum(len(j[2]) for j in jobs)
    rows = []
    pool = None
    try:
        if workers > 1:
            # a worker that dies (killed for memory, say) fails the study
            # with BrokenProcessPool instead of leaving it waiting
            from concurrent.futures import ProcessPoolExecutor
            pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                                       initializer=_ignore_sigint)
        for group in (pool.map if pool else map)(_measure, jobs):
            for row in group:
                rows.append(row)
                if progress:
                    progress(f"[study] {len(rows)}/{total}: tau {row['pairing_period_s']:.3g} s, "
                             f"n {row['sample_factor']}, max {row['max_duration']}, "
                             f"{row['scheme']}: eps_rel {100 * row['eps_rel_mean']:.2f} %, "
                             f"{row['seconds_per_period']:.3g} s/period")
    finally:
        if pool:                  # on an error or Ctrl-C: stop the workers now
            pool.shutdown(wait=False, cancel_futures=True)
            for child in multiprocessing.active_children():
                child.terminate()
    if csv_path is not None:
        with replacing(csv_path) as tmp, open(tmp, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=FIELDS)
            w.writeheader()
            w.writerows(rows)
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


def recommend(rows, levels=(0.01, 0.03), error="eps_rel_mean", cost="seconds_per_rotation"):
    """Plain words: for each error level, the cheapest measured point that
    reaches it, or the best point if none does.  Errors named eps_* are
    fractions (shown in %), the others are in K."""
    show = (lambda v: f"{v:.2%}") if error.startswith("eps") else (lambda v: f"{v:.3g} K")

    def what(r):
        return (f"n = {int(r['sample_factor'])}, maximum duration {r['max_duration']} steps, "
                f"scheme {r['scheme']}, pairing period {r['pairing_period_s']:.3g} s "
                f"({r[cost]:.3g} {cost.replace('_', ' ')}, {error} {show(r[error])})")
    lines = []
    for level in levels:
        ok = [r for r in rows if r[error] <= level]
        if ok:
            lines.append(f"{error} <= {show(level)}: cheapest: {what(min(ok, key=lambda r: r[cost]))}")
        else:
            lines.append(f"{error} <= {show(level)}: no measured point reaches it; the lowest: "
                         f"{what(min(rows, key=lambda r: r[error]))}")
    return lines
