"""The driver: one recording in, one extrapolation file out.

Stages, each timed (wall-clock seconds in the root attribute ``seconds_*``):
pairing, collision table, replay of the recorded period (a check: it should
give T(t1)), and K periods of replay.  The output's names are in
``docs/data-contract.md``.  The file is written under a temporary name and
renamed into place when complete (:mod:`extrapolate.outputs`).
"""
from __future__ import annotations

import dataclasses
import os
import time
import warnings

import h5py
import numpy as np

from . import motion
from .collisions import max_slots_for, stream_table
from .outputs import refuse_overwrite, replacing
from .pairing import groups_of, pair
from .progress import Progress
from .recording import RecordingError, read_recording
from .replay import SCHEMES, Replayer
from .table_store import TableStore, TableWriter


@dataclasses.dataclass
class Settings:
    """What an extrapolation is asked to do."""
    periods: int = 100            # K, periods after t1
    sample_every: int = 1         # n, keep every n-th recorded contact sample
    max_duration: int | None = 10     # DEM steps (the paper's setting); None: kept whole
    scheme: str = "exact"
    save_every: int = 1           # store every s-th period boundary (and the last)
    chunk_rows: int = 1 << 22     # table rows per chunk in the replay
    cache_bytes: int = 1 << 30    # keep the table in memory if no larger

    def check(self):
        if self.periods < 0:
            raise ValueError(f"periods must be >= 0, got {self.periods}")
        if self.sample_every < 1:
            raise ValueError(f"sample-every must be >= 1, got {self.sample_every}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"unknown scheme {self.scheme!r}; choose one of {', '.join(SCHEMES)}")
        if self.save_every < 1:
            raise ValueError(f"save-every must be >= 1, got {self.save_every}")
        if self.max_duration is not None and self.max_duration <= 0:
            raise ValueError(f"max-duration must be > 0 DEM steps, got {self.max_duration}")


def _dataset(f, name, shape, units, dtype=np.float64):
    d = f.create_dataset(name, shape=shape, dtype=dtype,
                         chunks=(1,) + tuple(shape[1:]) if len(shape) > 1 else None)
    d.attrs["units"] = units
    return d


def table_key(settings: Settings, recording_sample_every: int):
    """What fixes the collision table: (sample factor, longest piece in slots
    or None).  Settings with the same key build the same table: the dem
    scheme's one-slot rows are those of any maximum duration up to one
    sample spacing, which rounds up to one slot."""
    if settings.scheme == "dem":
        return settings.sample_every, 1
    return (settings.sample_every,
            max_slots_for(settings.max_duration, recording_sample_every * settings.sample_every))


def run(recording_path, out_path, settings: Settings = Settings(), progress=True, table=None):
    """Extrapolate a recording; writes out_path and returns its root attributes.

    table: an earlier extrapolation file of the same recording whose table
    has the same :func:`table_key`; its table is used (an HDF5 external link
    in out_path, not a copy) instead of being built again, and
    ``seconds_table`` is 0."""
    settings.check()
    refuse_overwrite([recording_path, table], [out_path])
    # a linked table needs none of the contact rows: they are checked when built
    rec = read_recording(recording_path, rows=table is None)
    if not rec.complete:
        raise RecordingError(f"{recording_path}: the recording is incomplete "
                             "(the run stopped before t1); nothing to extrapolate")
    s, tau = settings, rec.tau
    if rec.thermal and s.sample_every > len(rec.sample_time):
        raise ValueError(f"--sample-every {s.sample_every} is larger than the "
                         f"{len(rec.sample_time)} contact samples of {recording_path}")
    saved = sorted(set(range(0, s.periods + 1, s.save_every)) | {s.periods})
    seconds = {}
    with replacing(out_path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs.update({"recording": str(recording_path), "recording_id": rec.identity,
                        "periods": s.periods,
                        "sample_factor": s.sample_every, "scheme": s.scheme,
                        "max_duration_steps": -1 if s.max_duration is None else s.max_duration,
                        "pairing_period": tau, "t1": rec.t1, "complete": False})
        t = time.perf_counter()
        f_ext = pair(rec.x1, rec.x0, groups_of(rec.radius, rec.material))
        seconds["pairing"] = time.perf_counter() - t
        d = f.create_dataset("/pairing/f_ext", data=f_ext)
        d.attrs["meaning"] = ("f_ext[j] = i: particle i, at t1, takes the place particle j "
                              "had at t0 and plays j's recorded role in the next period")
        d.attrs["units"] = "1"
        f["/pairing/distance"] = np.linalg.norm(rec.x1[f_ext] - rec.x0, axis=1)
        f["/pairing/distance"].attrs["units"] = "m"
        f["/particles/radius"] = rec.radius
        f["/particles/radius"].attrs["units"] = "m"
        f["/periods/k"] = np.array(saved)
        f["/periods/time"] = rec.t1 + tau * np.array(saved, float)
        f["/periods/time"].attrs["units"] = "s"
        pos = _dataset(f, "/periods/position", (len(saved), rec.n, 3), "m")
        temp = _dataset(f, "/periods/temperature", (len(saved), rec.n), "K") if rec.thermal else None
        store, replayer = None, None
        if rec.thermal:
            t = time.perf_counter()
            slot = rec.sample_every * s.sample_every * rec.dt
            _, max_slots = key = table_key(s, rec.sample_every)
            if table is None:
                writer = TableWriter(f.create_group("table"), slot,
                                     expected_rows=rec.n_contact_rows // s.sample_every + 1,
                                     sample_factor=s.sample_every,
                                     max_slots=-1 if max_slots is None else max_slots)
                # window by window: memory holds one window's rows and the
                # pieces not yet handed out
                for part in stream_table(rec.contacts, rec.sample_offsets(), s.sample_every,
                                         max_slots, s.chunk_rows, n_particles=rec.n):
                    writer.append(part)
            else:
                _link_table(f, table, key)
            replayer = Replayer(rec.heat_capacity, slot, s.scheme)
            store = TableStore(f["table"], s.chunk_rows, whole_slots=s.scheme == "dem",
                               cache_bytes=s.cache_bytes, prepare=replayer.prepare)
            seconds["table"] = time.perf_counter() - t if table is None else 0.0
            f.attrs["table_rows"] = store.rows
            # the recorded period replayed from T(t0): how far sampling and
            # splitting alone are from the DEM at t1
            t = time.perf_counter()
            T = rec.T0.copy()
            for chunk in store:
                replayer.apply(T, chunk)
            seconds["recorded_period"] = time.perf_counter() - t
            unhonoured = replayer.unhonoured      # in one pass over the table
            f.attrs["recorded_period_max_error"] = float(np.abs(T - rec.T1).max())
            d = f.create_dataset("/recorded_period/temperature", data=T)
            d.attrs["units"] = "K"
            d.attrs["meaning"] = ("the recorded period [t0, t1] replayed from the DEM's T(t0): "
                                  "compared with the DEM's T(t1), what sampling and collision "
                                  "splitting cost")
        T = rec.T1.copy() if rec.thermal else None
        p = np.arange(rec.n)
        bar = Progress(s.periods, "periods", enabled=progress)
        t = time.perf_counter()
        out_row = 0
        for k in range(s.periods + 1):
            if k > 0:
                p = p[f_ext]                  # P_k
                if rec.thermal:
                    u = T[p]                  # temperatures of the roles
                    for chunk in store:
                        replayer.apply(u, chunk)
                    T[p] = u
                bar.update(k)
            if k == saved[out_row]:
                pos[out_row] = motion.place(rec.x1, p)
                if temp is not None:
                    temp[out_row] = T
                out_row += 1
        seconds["replay"] = time.perf_counter() - t
        bar.close()
        if replayer is not None and unhonoured:
            what = "slots were sub-stepped" if s.scheme == "dem" else \
                "collisions broke the explicit limit m H (1/Ci + 1/Cj) <= 1 and were applied exactly"
            warnings.warn(f"scheme {s.scheme}: {unhonoured} {what} (of one pass over the table)",
                          stacklevel=2)
            f.attrs["unhonoured"] = unhonoured
        for k, v in seconds.items():
            f.attrs[f"seconds_{k}"] = v
        f.attrs["seconds_per_period"] = seconds["replay"] / max(1, s.periods)
        if rec.thermal:
            C = rec.heat_capacity
            e0, e1 = float(C @ rec.T1), float(C @ T)
            f.attrs["energy_relative_drift"] = abs(e1 - e0) / abs(e0) if e0 else abs(e1 - e0)
        f.attrs["complete"] = True
        attrs = dict(f.attrs)
    return attrs


def _link_table(f, path, key):
    """Point f's /table at the table of the extrapolation file `path`,
    after checking that it was built from the same recording with the same
    table key (read from the table's own attributes)."""
    with h5py.File(path, "r") as src:
        t = src["table"].attrs
        theirs = (int(t["sample_factor"]), None if t["max_slots"] < 0 else int(t["max_slots"]))
        if src.attrs.get("recording_id") != f.attrs["recording_id"] or theirs != key:
            raise ValueError(f"{path}: its table (recording {src.attrs['recording']}, key "
                             f"{theirs}) is not the one these settings need (key {key})")
    f["table"] = h5py.ExternalLink(os.path.abspath(path), "/table")
    f.attrs["table_from"] = os.path.abspath(path)
