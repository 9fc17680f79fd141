"""The extrapolation: the period kernel on arrays, and the driver that
writes one extrapolation file from one recording.

Stages, each timed (wall-clock seconds in the root attributes
``seconds_*``): pairing, collision table, replay of the recorded period (a
check: it should give T(t1)), and K periods of replay.  The output's names
are in ``docs/data-contract.md``.  The file is written under a temporary
name and renamed into place when complete (:mod:`extrapolate.outputs`).
"""
from __future__ import annotations

import contextlib
import dataclasses
import time
import warnings

import h5py
import numpy as np

from . import motion
from .collisions import max_slots_for, stream_table
from .observables import cycles, decay_per_period, second_eigenvalue
from .outputs import refuse_overwrite, replacing
from .pairing import groups_of, pair
from .progress import Progress
from .recording import RecordingError, read_recording
from .replay import scheme, scheme_class
from .table_store import TableStore, TableWriter


#: beds up to this size get their period map's spectrum (one replay per particle)
SPECTRUM_PARTICLES = 500


@dataclasses.dataclass
class Settings:
    """What an extrapolation is asked to do."""
    periods: int = 100            # K, periods after t1
    sample_factor: int = 1        # n, keep every n-th recorded contact sample
    max_duration: int | None = 10     # DEM steps (the paper's setting); None: kept whole
    scheme: str = "exact"
    save_every: int = 1           # store every s-th period boundary (and the last)
    chunk_rows: int = 1 << 22     # table rows per chunk in the replay
    cache_bytes: int = 1 << 30    # keep the table in memory if no larger

    def check(self):
        for name in ("sample_factor", "save_every", "chunk_rows"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.periods < 0:
            raise ValueError(f"periods must be >= 0, got {self.periods}")
        max_slots_for(self.max_duration, 1)       # refuses a maximum <= 0
        scheme_class(self.scheme)                 # refuses an unknown scheme

    def check_for(self, rec):
        """Refuse a recording these settings cannot extrapolate."""
        if not rec.complete:
            raise RecordingError(f"{rec.path}: the recording is incomplete "
                                 "(the run stopped before t1); nothing to extrapolate")
        if rec.thermal and self.sample_factor > len(rec.sample_time):
            raise ValueError(f"--sample-factor {self.sample_factor} is larger than the "
                             f"{len(rec.sample_time)} contact samples of {rec.path}")

    def table_key(self, recording_sample_every):
        """What fixes the collision table: (sample factor, longest piece in
        slots or None).  Settings with the same key build the same table
        (a maximum duration under one kept sample spacing rounds up to one
        slot, the dem scheme's rows)."""
        asked = max_slots_for(self.max_duration, recording_sample_every * self.sample_factor)
        return self.sample_factor, scheme_class(self.scheme).table_slots(asked)


def slot_seconds(rec, sample_factor):
    """Seconds between two kept samples of `rec`: one slot of its table."""
    return rec.sample_every * sample_factor * rec.dt


def write_table(rec, group, sample_factor, max_slots, chunk_rows=1 << 22):
    """Build the collision table of `rec` into the HDF5 group `group`,
    window by window (memory: one window's rows and the pieces not yet
    handed out); returns the rows written."""
    writer = TableWriter(group, slot_seconds(rec, sample_factor),
                         expected_rows=rec.n_contact_rows // sample_factor + 1,
                         sample_factor=sample_factor, max_slots=max_slots)
    for part in stream_table(rec.contacts, rec.offsets, sample_factor, max_slots,
                             chunk_rows, n_particles=rec.n):
        writer.append(part)
    return writer.rows


def replay_table(T, store, scheme):
    """One pass of the table in `store` on a copy of T (K, by recorded place)."""
    T = np.array(T, np.float64)
    for chunk in store:
        scheme.apply(T, chunk)
    return T


def periods(T1, f_ext, store, scheme, count):
    """The period kernel: yields (k, p, T) for k = 0, 1, ..., count.

    T1 : (N,) K, temperatures at t1 by particle (None: motion only).
    f_ext : (N,) int, the pairing (f_ext[j] = i: particle i takes j's place).
    store : iterable of table chunks (a TableStore), scheme : its Scheme.
    p : (N,) int, P_k: p[j] plays recorded role j in period k.
    T : (N,) K, temperatures by particle at t1 + k tau (the same array,
    updated in place: copy it to keep it), or None.
    """
    T = None if T1 is None else np.array(T1, np.float64)
    p = np.arange(len(f_ext))
    yield 0, p, T
    for k in range(1, count + 1):
        p = p[f_ext]
        if T is not None:
            T[p] = replay_table(T[p], store, scheme)
        yield k, p, T


@contextlib.contextmanager
def _timed(seconds, name):
    t = time.perf_counter()
    yield
    seconds[name] = time.perf_counter() - t


def run(recording_path, out_path, settings: Settings = Settings(), progress=True):
    """Extrapolate a recording; writes out_path and returns its root attributes."""
    s = settings
    s.check()
    refuse_overwrite([recording_path], [out_path])
    rec = read_recording(recording_path)
    s.check_for(rec)
    saved = sorted(set(range(0, s.periods + 1, s.save_every)) | {s.periods})
    seconds = {}
    with replacing(out_path) as tmp, h5py.File(tmp, "w") as f:
        f.attrs.update({"recording": str(recording_path), "recording_id": rec.identity,
                        "periods": s.periods, "sample_factor": s.sample_factor,
                        "scheme": s.scheme, "pairing_period": rec.tau, "t1": rec.t1,
                        "max_duration_steps": -1 if s.max_duration is None else s.max_duration,
                        "complete": False})
        with _timed(seconds, "pairing"):
            f_ext = pair(rec.x1, rec.x0, groups_of(rec.radius, rec.material))
        _put(f, "/pairing/f_ext", f_ext, "1", meaning=(
            "f_ext[j] = i: particle i, at t1, takes the place particle j had at t0 and "
            "plays j's recorded role in the next period"))
        _put(f, "/pairing/distance", np.linalg.norm(rec.x1[f_ext] - rec.x0, axis=1), "m")
        loops = cycles(f_ext)        # the pairing, repeated, moves particles along these only
        f.attrs.update(pairing_cycles=len(loops), pairing_longest_cycle=loops[0])
        _put(f, "/particles/radius", rec.radius, "m")
        f["/periods/k"] = np.array(saved)
        _put(f, "/periods/time", rec.t1 + rec.tau * np.array(saved, float), "s")
        pos = _put(f, "/periods/position", None, "m", shape=(len(saved), rec.n, 3))
        store = sch = temp = None
        if rec.thermal:
            temp = _put(f, "/periods/temperature", None, "K", shape=(len(saved), rec.n))
            sch = scheme(s.scheme, rec.heat_capacity, slot_seconds(rec, s.sample_factor))
            with _timed(seconds, "table"):
                write_table(rec, f.create_group("table"), *s.table_key(rec.sample_every),
                            s.chunk_rows)
                store = TableStore(f["table"], s.chunk_rows, whole_slots=sch.whole_slots,
                                   cache_bytes=s.cache_bytes, prepare=sch.prepare)
            f.attrs["table_rows"] = store.rows
            with _timed(seconds, "recorded_period"):
                T = replay_table(rec.T0, store, sch)
            unhonoured, warning = sch.unhonoured, sch.warning()   # of one pass over the table
            f.attrs["recorded_period_max_error"] = float(np.abs(T - rec.T1).max())
            _put(f, "/recorded_period/temperature", T, "K", meaning=(
                "the recorded period [t0, t1] replayed from the DEM's T(t0): compared with the "
                "DEM's T(t1), what sampling and collision splitting cost"))
        bar = Progress(s.periods, "periods", enabled=progress)
        row, spreads = 0, []
        try:
            with _timed(seconds, "replay"):
                for k, p, T in periods(rec.T1, f_ext, store, sch, s.periods):
                    bar.update(k)
                    if T is not None:
                        spreads.append(np.std(T))
                    if k == saved[row]:
                        pos[row] = motion.place(rec.x1, p)
                        if temp is not None:
                            temp[row] = T
                        row += 1
        finally:
            bar.close()              # ends the progress line, also when interrupted
        if sch is not None and warning:
            warnings.warn(warning, stacklevel=2)
            f.attrs["unhonoured"] = unhonoured
        for k, v in seconds.items():
            f.attrs[f"seconds_{k}"] = v
        f.attrs["seconds_per_period"] = seconds["replay"] / max(1, s.periods)
        if rec.thermal:
            e0, e1 = float(rec.heat_capacity @ rec.T1), float(rec.heat_capacity @ T)
            f.attrs["energy_relative_drift"] = abs(e1 - e0) / abs(e0) if e0 else abs(e1 - e0)
            # the slowest decay of the repeated period: seen in the late periods and,
            # for small beds, the period map's second eigenvalue
            f.attrs["spread_decay_per_period"] = decay_per_period(spreads)
            if rec.n <= SPECTRUM_PARTICLES:
                f.attrs["period_map_second_eigenvalue"] = second_eigenvalue(
                    lambda T: list(periods(T, f_ext, store, sch, 1))[-1][2], rec.n)
        f.attrs["complete"] = True
        attrs = dict(f.attrs)
    return attrs


def _put(f, name, data, units, meaning=None, shape=None):
    """A dataset with its units: `data`, or an empty one of `shape`
    (float64, one chunk per period boundary) to fill."""
    d = (f.create_dataset(name, data=data) if shape is None else
         f.create_dataset(name, shape=shape, dtype=np.float64, chunks=(1,) + shape[1:]))
    d.attrs["units"] = units
    if meaning:
        d.attrs["meaning"] = meaning
    return d
