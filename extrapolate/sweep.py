"""One recording, many thermal cases: a sweep of extrapolations.

Each case (a conductivity, specific heat, conductance law or initial field,
and their combinations) is one ``extrapolate run`` of the same recording
into its own file in the output folder, on a process pool (or a Dask
cluster, given its scheduler's address: its workers need this package
installed and the recording and output folder at the same paths); a CSV then
lists, per case, its file, the times the hot/cold gap and std(T) take to
fall to 50 and 25 % of their value at t1, and the seconds it took.  No DEM
is run: the flow is the recording's (see :mod:`extrapolate.thermal_case`).
"""
from __future__ import annotations

import contextlib
import dataclasses
import itertools
import os
import time

import h5py
import numpy as np

from .extrapolation import check_room, run
from .observables import fall_times, hot_labels
from .outputs import refuse_overwrite, write_csv
from .parallel import mapper
from .recording import read_recording
from .table_store import memory_budget
from .thermal_case import ThermalCase, apply

FIELDS = ("file", "conductivity", "specific_heat", "law", "initial", "gap_t1_K",
          "gap_t50_s", "gap_t25_s", "spread_t50_s", "spread_t25_s", "seconds")


def cases(conductivity=(), specific_heat=(), law=(), initial=()):
    """Every combination of the values given (an empty list: the recording's)."""
    return [ThermalCase(*c) for c in itertools.product(*(v or (None,) for v in (
        conductivity, specific_heat, law, initial)))]


def file_name(case):
    """A file name for a case: its given values, e.g. conductivity=2_law=kern.h5."""
    parts = [f"{k}={os.path.basename(str(v)).replace(':', '-')}"
             for k, v in dataclasses.asdict(case).items() if v is not None]
    return ("_".join(parts) or "recorded") + ".h5"


def summary(recording, path, case):
    """One CSV row of a case's extrapolation file."""
    rec = apply(read_recording(recording, rows=False), case)
    hot = hot_labels(rec.T0)
    with h5py.File(path, "r") as f:
        t, T = f["/periods/time"][()], f["/periods/temperature"][()]
        seconds = sum(float(v) for k, v in f.attrs.items()
                      if k.startswith("seconds_") and k != "seconds_per_period")
    gap = np.abs(T[:, hot].mean(axis=1) - T[:, ~hot].mean(axis=1))
    g, s = fall_times(t, gap, (0.5, 0.25)), fall_times(t, T.std(axis=1), (0.5, 0.25))
    return {"file": os.path.basename(path), **dataclasses.asdict(case), "gap_t1_K": gap[0],
            "gap_t50_s": g[0.5], "gap_t25_s": g[0.25], "spread_t50_s": s[0.5],
            "spread_t25_s": s[0.25], "seconds": seconds}


def _one(job):
    recording, out, settings = job
    run(recording, out, settings, progress=False)
    return summary(recording, out, settings.case)


@contextlib.contextmanager
def _dask(scheduler):
    """A map over the Dask cluster at `scheduler` (an address, or a
    distributed.Client / LocalCluster), results in order; leaving the
    block cancels what is left on the cluster."""
    try:
        from distributed import Client
    except ImportError:
        raise RuntimeError("--scheduler needs Dask's distributed package "
                           "(Debian: apt-get install python3-distributed)") from None
    try:
        client = Client(scheduler)
    except OSError as e:
        raise OSError(f"cannot reach the Dask scheduler at {scheduler}: {e}") from None
    futures = []

    def map_(fn, jobs):
        futures.extend(client.map(fn, jobs, pure=False))
        return (fut.result() for fut in futures)
    try:
        yield map_
    finally:
        client.cancel(futures)
        client.close()


def sweep(recording, outdir, settings, case_list, workers=1, progress=print, scheduler=None):
    """Extrapolate `recording` once per case of `case_list` with `settings`
    (an extrapolation.Settings; its case replaced), into outdir/NAME.h5,
    `workers` at a time (or on the Dask cluster at `scheduler`, a
    tcp://host:port address); writes outdir/sweep.csv last and returns its
    rows."""
    for c in case_list:
        c.check()
    settings.check()
    os.makedirs(outdir, exist_ok=True)
    outs = [os.path.join(outdir, file_name(c)) for c in case_list]
    table = os.path.join(outdir, "sweep.csv")
    refuse_overwrite([recording], outs + [table])
    rec = read_recording(recording, rows=False)
    check_room(outdir, rec.n, True, settings, files=len(case_list))
    if scheduler is None and workers > 1 and settings.cache_bytes is None:
        # the processes share this machine's memory for their tables
        settings = dataclasses.replace(settings, cache_bytes=memory_budget() // workers)
    jobs = [(os.path.abspath(recording), os.path.abspath(out),
             dataclasses.replace(settings, case=c)) for out, c in zip(outs, case_list)]
    rows, t = [], time.perf_counter()
    with mapper(workers) if scheduler is None else _dask(scheduler) as map_:
        for row in map_(_one, jobs):
            rows.append(row)
            if progress:
                progress(f"[sweep] {len(rows)}/{len(jobs)} {row['file']}: gap to 50 % at "
                         f"{row['gap_t50_s']:.4g} s ({time.perf_counter() - t:.1f} s so far)")
    write_csv(table, FIELDS, rows)
    return rows
