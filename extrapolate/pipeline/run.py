"""The driver that writes one extrapolation file from one recording.

Stages, each timed (wall-clock seconds in the root attributes
``seconds_*``): pairing, collision table, replay of the recorded period (a
check: it should give T(t1)), and K periods of replay.  The output's names
are in ``docs/data-contract.md``.  The file is written through
:class:`~extrapolate.files.extrapolation_file.ExtrapolationWriter`, under a
temporary name renamed into place when complete.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import shutil
import time
import warnings

import numpy as np

from ..errors import SettingError
from ..files.extrapolation_file import writing
from ..files.outputs import refuse_overwrite, size_text
from ..files.pooled import paths_of, recording_of
from ..files.table_store import memory_budget
from ..method import chain as chains, motion, thermal_case
from ..method.collisions import COLUMNS
from ..method.extrapolation import Settings, periods, replay_recorded, slot_seconds
from ..method.replay import scheme
from ..observables import cycles, decay_per_period, second_eigenvalue, spread
from ..progress import Progress
from .tables import Tables

#: bytes of one collision-table row on disk
TABLE_ROW_BYTES = sum(np.dtype(d).itemsize for d in COLUMNS.values())
#: beds up to this size get their period map's spectrum (one replay per particle)
SPECTRUM_PARTICLES = 500


@contextlib.contextmanager
def _timed(seconds, name):
    t = time.perf_counter()
    yield
    seconds[name] = time.perf_counter() - t


def run(recording_path, out_path, settings: Settings = Settings(), progress=True, extra=None,
        rec=None):
    """Extrapolate a recording (a path; or paths of replicates to pool, the
    first's own periods last: files.pooled); writes out_path and returns its
    root attributes.
    extra: a function of (the root attributes, the number of collision
    tables) returning more root attributes, added before the file is
    complete (the CLI's: the interval of the heating times).  rec: the
    recording at recording_path already read by :func:`preflight`, or None."""
    s = settings
    rec = preflight(recording_path, out_path, s, rec)
    # another thermal case, or a DEM that conducted nothing (contacts
    # without temperatures after t0): T(t1) is replayed from T(t0)
    replayed_t1 = s.case.given or (rec.thermal and rec.T1 is None)
    if replayed_t1:
        rec = thermal_case.apply(rec, s.case)
    need = check_room(os.path.dirname(os.path.abspath(out_path)), rec.n, rec.thermal, s)
    tables = TABLE_ROW_BYTES * (rec.n_contact_rows + rec.n_wall_rows) // s.sample_factor
    mode = chains.mode_for(s.chain, s.tables or rec.recorded_periods // s.group)
    seconds = {}
    with writing(out_path, need=f"its stored period boundaries need {size_text(need)} and "
                                f"its collision tables up to {size_text(tables)}, HDF5's "
                                "own overhead on top") as f:
        f.attrs.update(_settings(recording_path, rec, s, mode))
        with _timed(seconds, "pairing"):
            chain = chains.build(rec, mode, s.periods, s.chain_seed, s.group, s.tables)
        _write_chain(f, rec, chain)
        stores, sch, warning = [None] * len(chain.spans), None, None
        if rec.thermal:
            sch = scheme(s.scheme, rec.heat_capacity,
                         slot_seconds(rec, s.sample_factor) * s.conductance_scale,
                         rec.wall_temperature)
            with _timed(seconds, "table"):
                stores = _write_tables(f, rec, chain, s, sch)
            with _timed(seconds, "recorded_period"):
                T = replay_recorded(rec, chain, sch, stores,
                                    lead_in=lambda: _lead_in(f, rec, chain, s, sch))
                f.recorded_period(T)
                if replayed_t1:               # where the case's extrapolation starts
                    rec = dataclasses.replace(rec, T1=T)
                else:
                    f.attrs["recorded_period_max_error"] = float(np.abs(T - rec.T1).max())
            warning = sch.warning()               # of one pass over the tables
            if warning:
                f.attrs["unhonoured"] = sch.unhonoured
        heat0 = 0.0 if sch is None else sch.wall_heat
        T, spreads = _write_periods(f, rec, chain, stores, sch, s, seconds, progress)
        if warning:
            warnings.warn(warning, stacklevel=2)
        for k, v in seconds.items():
            f.attrs[f"seconds_{k}"] = v
        f.attrs["seconds_per_period"] = seconds["replay"] / max(1, s.periods)
        if rec.thermal:
            _write_balance(f, rec, chain, stores, sch, T, spreads, sch.wall_heat - heat0, mode)
        if extra is not None:
            f.attrs.update(extra(dict(f.attrs), len(chain.spans)))
        f.attrs["complete"] = True
        attrs = dict(f.attrs)
    return attrs


def preflight(recording_path, out_path, s, rec=None):
    """What :func:`run` refuses before any work (settings out of range, an
    output over an input, a recording they cannot extrapolate); returns the
    recording, read and checked (rec: already read, or None)."""
    s.check()
    refuse_overwrite(paths_of(recording_path), [out_path])
    rec = recording_of(recording_path) if rec is None else rec
    s.check_for(rec)
    return rec


def _settings(recording_path, rec, s, mode):
    """The extrapolation's root attributes known before it runs: what it
    was made from and with (docs/data-contract.md)."""
    pooled = {"pooled_recordings": json.dumps([p.path for p in rec.parts[:-1]]),
              "pooled_ids": json.dumps(list(rec.pooled_ids))} if rec.parts else {}
    return {"recording": str(paths_of(recording_path)[0]), "recording_id": rec.identity,
            **pooled,
            "periods": s.periods, "sample_factor": s.sample_factor,
            "scheme": s.scheme, "pairing_period": s.group * rec.tau, "t1": rec.t1,
            "max_duration_steps": -1 if s.max_duration is None else s.max_duration,
            "recorded_periods": rec.recorded_periods, "group": s.group, "chain": mode,
            "seed": s.chain_seed, "thermal_case": s.case.describe(), "complete": False,
            **({} if s.conductance_scale == 1 else {"conductance_scale": s.conductance_scale})}


def check_room(folder, n, thermal, s, files=1):
    """Refuse, before any work, `files` extrapolations of n particles with
    settings s into `folder` whose stored period boundaries alone (float64
    positions, and temperatures if thermal) need more than the folder's
    free disk space; the collision tables come on top.  Returns those
    bytes."""
    count = s.periods // s.save_every + 1 + (s.periods % s.save_every > 0)   # len(s.saved())
    need = files * count * n * 8 * (4 if thermal else 3)
    free = shutil.disk_usage(folder).free
    if need > free:
        raise SettingError("save_every", f"{files} x {count} stored period boundaries of {n} "
                           f"particles need {need / 2**30:.3g} GiB, and the disk of {folder} "
                           f"has {free / 2**30:.3g} GiB free: store fewer ({{setting}})")
    return need


def _write_periods(f, rec, chain, stores, sch, s, seconds, progress):
    """The K periods (:func:`periods`), positions and temperatures stored
    every s.save_every-th boundary (and the last) in /periods; their
    seconds in seconds["replay"].  Returns (T at the last boundary, K, by
    particle; std(T) at every boundary)."""
    tau = s.group * rec.tau
    saved = s.saved()
    pos, temp = f.periods(rec.radius, saved, rec.t1 + tau * np.array(saved, float),
                          rec.thermal)
    ends = [rec.end_position(e) for _, e in chain.spans]
    bar = Progress(s.periods, "periods", enabled=progress)
    row, spreads, T = 0, [], None
    try:
        with _timed(seconds, "replay"):
            for k, b, p, T in periods(rec.T1, chain, stores, sch):
                bar.update(k)
                if T is not None:
                    spreads.append(spread(T, rec.heat_capacity))
                if k == saved[row]:
                    pos[row] = motion.place(ends[b], p)
                    if temp is not None:
                        temp[row] = T
                    row += 1
    finally:
        bar.close()              # ends the progress line, also when interrupted
    return T, spreads


def _write_balance(f, rec, chain, stores, sch, T, spreads, heat, mode):
    """Root attributes of the energy balance (sum C T changes by `heat`, J,
    the heat that came through the wall) and of the slowest decay: seen in
    the late periods and, for small beds repeating one map, the map's
    second eigenvalue."""
    e0, e1 = float(rec.heat_capacity @ rec.T1), float(rec.heat_capacity @ T)
    f.attrs["energy_relative_drift"] = (abs(e1 - e0 - heat) / max(abs(e0), abs(e1))
                                        if e0 or e1 else abs(e1 - e0 - heat))
    if rec.wall_temperature is not None:
        f.attrs.update(wall_temperature=rec.wall_temperature, wall_heat=heat)
    f.attrs["spread_decay_per_period"] = decay_per_period(spreads)
    L = len(chain.spans)
    if rec.n <= SPECTRUM_PARTICLES and mode in ("cycle", "none") and rec.wall_temperature is None:
        one_map = chains.Chain(chain.spans, np.arange(L), chain.pairing)
        lam = second_eigenvalue(lambda T: list(periods(T, one_map, stores, sch))[-1][3], rec.n)
        f.attrs["period_map_second_eigenvalue"] = lam ** (1 / L)


def _write_chain(f, rec, chain):
    """The pairings (and, for a chain of several tables, its plan)."""
    f_ext = chain.first_map
    start = rec.boundary_position(chain.spans[0, 0])
    f.pairing(f_ext, np.linalg.norm(rec.x1[f_ext] - start, axis=1))
    loops = cycles(f_ext)        # one map, repeated, moves particles along these only
    f.attrs.update(pairing_cycles=len(loops), pairing_longest_cycle=loops[0])
    f.chain(chain)


def _lead_in(f, rec, chain, s, sch):
    """T at the chain's first boundary (after t0), replayed from T(t0)
    through the recorded periods before it (their table kept in /lead_in)."""
    lead = Tables(rec, f, [(0, int(chain.spans[0, 0]))], s.table_key(rec.sample_every),
                  names=["lead_in"], chunk_rows=s.chunk_rows, compress=True)
    store, = lead.stores(sch, chunk_rows=s.chunk_rows, cache_bytes=0)        # read once
    return sch.replay(rec.T0, store)


def _write_tables(f, rec, chain, s, sch):
    """The chain's collision tables, in /table (one) or /tables/<q>;
    returns their TableStores (the memory cache shared among them); root
    attributes table_rows and tables_in_memory."""
    L = len(chain.spans)
    if s.cache_bytes is None:
        budget = memory_budget()
    else:                            # tables kept beyond the memory would get the run killed
        budget, available = s.cache_bytes, memory_budget(1.0)
        if budget > available:
            warnings.warn(f"a table cache of {budget / 2**30:.3g} GiB is more than the "
                          f"{available / 2**30:.3g} GiB of memory available: the tables are "
                          "kept in memory up to that", stacklevel=3)
            budget = available
    tables = Tables(rec, f, chain.spans, s.table_key(rec.sample_every),
                    names=["table"] if L == 1 else [f"tables/{q}" for q in range(L)],
                    chunk_rows=s.chunk_rows, compress=True)
    stores = tables.stores(sch, chunk_rows=s.chunk_rows, cache_bytes=budget // L)
    f.attrs["table_rows"] = sum(t.rows for t in stores)
    f.attrs["tables_in_memory"] = all(t.cached for t in stores)
    return stores
