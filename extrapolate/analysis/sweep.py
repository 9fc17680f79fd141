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

import dataclasses
import itertools
import os
import shutil
import tempfile
import time

import numpy as np

from ..errors import DiskFull, OutputError, SettingError
from ..files.extrapolation_file import read_extrapolation
from ..files.outputs import quiet_disk_full, refuse_overwrite, write_csv
from ..files.recording import read_recording
from ..files.table_store import memory_budget
from ..method.thermal_case import ThermalCase, apply
from .. import observables
from ..observables import JUDGED_FRACTIONS, fall_times, hot_labels
from ..parallel import dask_mapper, mapper
from ..pipeline.run import check_room, run

#: sweep.csv's columns: the case, the gap at t1 (K), the times (s after t1) for
#: the gap and the spread (observables.spread) to fall to 50 and 25 %, the seconds
FIELDS = ("file", "conductivity", "specific_heat", "law", "initial", "young", "gap_t1_K",
          "gap_t50_s", "gap_t25_s", "spread_t50_s", "spread_t25_s", "seconds")


def cases(conductivity=(), specific_heat=(), law=(), initial=(), young=()):
    """Every combination of the values given (an empty list: the recording's;
    young: the real modulus, Pa, the DEM's Poisson's ratio)."""
    return [ThermalCase(*c) for c in itertools.product(*(v or (None,) for v in (
        conductivity, specific_heat, law, initial, young)))]


def file_name(case, whole_paths=False):
    """A file name for a case: its given values, e.g. conductivity=2_law=kern.h5
    (an initial field's file by its name, or with whole_paths by its whole
    path, its separators as '-')."""
    def text(k, v):
        if k == "initial" and whole_paths:
            return os.path.abspath(str(v)).strip(os.sep).replace(os.sep, "-")
        return os.path.basename(str(v))
    parts = [f"{k}={text(k, v).replace(':', '-')}"
             for k, v in dataclasses.asdict(case).items() if v is not None]
    return ("_".join(parts) or "recorded") + ".h5"


def file_names(case_list):
    """One file name per case (:func:`file_name`); cases whose names clash
    (initial fields of one name in different folders) are named by their
    files' whole paths.  Raises ValueError for a case given twice."""
    names = [file_name(c) for c in case_list]
    clash = {n for n in names if names.count(n) > 1}
    names = [file_name(c, whole_paths=True) if n in clash else n
             for n, c in zip(names, case_list)]
    for a, n in enumerate(names):
        if n in names[:a]:
            raise ValueError(f"the thermal case {case_list[a].describe()} is given twice (it "
                             f"would write {n} twice): give each value once")
    return names


def summary(recording, path, case):
    """One CSV row of a case's extrapolation file."""
    rec = read_recording(recording, rows=False)
    if case.given:
        rec = apply(rec, case)
    hot = hot_labels(rec.own_T0)
    e = read_extrapolation(path, own_case=False, temperatures=True)
    t, T = e.time, e.temperature
    seconds = sum(float(v) for k, v in e.attrs.items()
                  if k.startswith("seconds_") and k != "seconds_per_period")
    gap = (observables.gap(T, hot) if 0 < hot.sum() < len(hot)
           else np.full(len(t), np.nan))           # a uniform T(t0) has no hot/cold gap
    t = t - t[0]                                   # s after t1, as every answer
    g = fall_times(t, gap, JUDGED_FRACTIONS)
    s = fall_times(t, observables.spread(T, rec.heat_capacity), JUDGED_FRACTIONS)
    given = {k: getattr(case, k) for k in FIELDS if hasattr(case, k)}
    return {"file": os.path.basename(path), **given, "gap_t1_K": gap[0],
            "gap_t50_s": g[0.5], "gap_t25_s": g[0.25], "spread_t50_s": s[0.5],
            "spread_t25_s": s[0.25], "seconds": seconds}


def _unstaged(text, staging, outdir):
    return text.replace(os.path.abspath(staging), os.path.abspath(outdir))


def _one(job):
    recording, out, settings = job
    with quiet_disk_full():        # in a pool's process too: a full disk is reported once
        run(recording, out, settings, progress=False)
    return summary(recording, out, settings.case)


def sweep(recording, outdir, settings, case_list, workers=1, progress=print, scheduler=None):
    """Extrapolate `recording` once per case of `case_list` with `settings`
    (an extrapolation.Settings; its case replaced), into outdir/NAME.h5,
    `workers` at a time (or on the Dask cluster at `scheduler`, a
    tcp://host:port address); returns the rows of outdir/sweep.csv.

    Every case is checked against the recording before the first runs.
    The files are written in a hidden folder inside `outdir` and moved
    into place, with sweep.csv last, only once every case has succeeded:
    a sweep that fails or is interrupted leaves the files of an earlier
    one as they were, and no partial file."""
    for c in case_list:
        c.check()
    settings.check()
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise OutputError(f"output folder {outdir} is a file: give a folder")
    os.makedirs(outdir, exist_ok=True)
    names = file_names(case_list)
    outs = [os.path.join(outdir, n) for n in names]
    table = os.path.join(outdir, "sweep.csv")
    refuse_overwrite([recording, *(c.initial for c in case_list)], outs + [table])
    rec = read_recording(recording, rows=False)
    settings.check_for(rec)
    if rec.T0 is None:         # (T(t0) is there whenever contacts are)
        raise ValueError(f"{recording}: no contacts and no temperatures (a recording of the "
                         "motion only): no thermal case to sweep")
    for c in case_list:        # each case's values against the recording, before any run
        if c.given or (rec.thermal and rec.T1 is None):
            apply(rec, c)
    check_room(outdir, rec.n, True, settings, files=len(case_list))
    if scheduler is None and workers > 1 and settings.cache_bytes is None:
        # the processes share this machine's memory for their tables
        settings = dataclasses.replace(settings, cache_bytes=memory_budget() // workers)
    staging = tempfile.mkdtemp(prefix=".sweep.", suffix=".part", dir=outdir)
    try:
        jobs = [(os.path.abspath(recording), os.path.abspath(os.path.join(staging, n)),
                 dataclasses.replace(settings, case=c)) for n, c in zip(names, case_list)]
        rows, t = [], time.perf_counter()
        try:
            with mapper(workers, fresh=True) if scheduler is None else dask_mapper(scheduler) as map_:
                for row in map_(_one, jobs):
                    rows.append(row)
                    if progress:
                        progress(f"[sweep] {len(rows)}/{len(jobs)} {row['file']}: gap to 50 % "
                                 f"at {row['gap_t50_s']:.4g} s "
                                 f"({time.perf_counter() - t:.1f} s so far)")
        except DiskFull as e:      # named as the user's outdir/NAME.h5, not the hidden folder
            raise DiskFull(_unstaged(str(e), staging, outdir)
                           + f"; the sweep moved none of its files into {outdir}") from None
        except SettingError as e:  # the room left once other cases' files grew
            raise SettingError(e.setting, _unstaged(e.text, staging, outdir)) from None
        for (_, done, _), out in zip(jobs, outs):
            os.replace(done, out)
        write_csv(table, FIELDS, rows)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return rows
