"""The collision tables of a read recording, built into HDF5 groups once
(:class:`Tables`): what `run`, `study`, `trust` and the benchmarks
replay."""
from __future__ import annotations

import time
import tracemalloc

import numpy as np

from ..files.table_store import TableStore, TableWriter
from ..method import chain as chains
from ..method.collisions import stream_table
from ..method.extrapolation import Settings, slot_seconds
from ..method.replay import scheme


def write_table(rec, group, sample_factor, max_slots, chunk_rows=1 << 22, span=None,
                compress=False):
    """Build the collision table of `rec` into the HDF5 group `group`,
    window by window (memory: one window's rows and the pieces not yet
    handed out); returns the rows written.  span: the recorded periods
    [s, e) whose contacts make the table (None: all of [t0, t1]; a span
    that is the whole recording is written as None); compress: through
    the table store's TABLE_FILTERS (the tables an extrapolation keeps)."""
    if span is not None and tuple(span) == (0, rec.recorded_periods):
        span = None
    off = rec.row_offsets                    # sphere contacts, then wall contacts
    a, b = ((0, len(off) - 1) if span is None else
            (rec.period_samples(span[0])[0], rec.period_samples(span[1] - 1)[1]))
    offsets = off[a:b + 1]

    def contacts(start, stop):               # the period's rows, its samples from 0
        sample, i, j, h = rec.sample_rows(*np.searchsorted(off, [start, stop]))
        return sample - a, i, j, h

    writer = TableWriter(group, slot_seconds(rec, sample_factor),
                         expected_rows=(offsets[-1] - offsets[0]) // sample_factor + 1,
                         sample_factor=sample_factor, max_slots=max_slots, compress=compress)
    if span is not None:
        group.attrs["recorded_periods"] = np.asarray(span)
    for part in stream_table(contacts, offsets, sample_factor, max_slots,
                             chunk_rows, n_particles=rec.n):
        writer.append(part)
    return writer.rows


def traced(fn, *args, **kwargs):
    """fn(*args, **kwargs), its wall-clock seconds and its peak Python-heap
    bytes (tracemalloc)."""
    tracemalloc.start()
    try:
        t = time.perf_counter()
        out = fn(*args, **kwargs)
        return out, time.perf_counter() - t, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


class Tables:
    """The collision tables of a read recording's recorded periods, built
    once into HDF5 groups, replayed by any scheme.

    rec : a Recording (:func:`~extrapolate.files.recording.read_recording`).
    parent : where the groups are made (anything with ``create_group``: an
        h5py File or Group, such as a scratch file, or the extrapolation
        file's writer).
    spans : (L, 2) int, the recorded periods [s, e) of each table (None:
        one table per recorded period).
    key : (sample factor, longest piece in slots or None), as
        ``Settings.table_key`` gives it (None: the default Settings').
    names : the groups' names (None: t0, t1, ...); chunk_rows : rows per
        window of the build.  traced_build : measure each build's peak
        Python heap (tracemalloc, slower).  compress : the tables through
        HDF5's filters (those an extrapolation keeps; not scratch ones).

    After it: ``groups``, ``rows``, ``seconds`` (wall clock of each build)
    and, when traced, ``peak_bytes``, one entry per table.
    """

    def __init__(self, rec, parent, spans=None, key=None, names=None, chunk_rows=1 << 22,
                 traced_build=False, compress=False):
        self.rec = rec
        self.spans = (chains.spans(rec.recorded_periods, 1, "cycle") if spans is None
                      else np.asarray(spans, np.int64))
        if self.spans.ndim != 2 or self.spans.shape[1] != 2:
            raise ValueError(f"table spans of shape {self.spans.shape}: expected (L, 2), "
                             "the recorded periods [s, e) of each table")
        self.sample_factor, self.max_slots = (Settings().table_key(rec.sample_every)
                                              if key is None else key)
        R, L = rec.recorded_periods, len(self.spans)
        bad = [tuple(sp) for sp in self.spans.tolist() if not 0 <= sp[0] < sp[1] <= R]
        if bad:
            raise ValueError(f"{rec.path}: table span {bad[0]} of recorded periods: expected "
                             f"[s, e) with 0 <= s < e <= {R} (its recorded periods)")
        names = [f"t{q}" for q in range(L)] if names is None else list(names)
        if len(names) != L:
            raise ValueError(f"{len(names)} group names for {L} tables")
        self.groups, self.rows, self.seconds, self.peak_bytes = [], [], [], []
        for name, span in zip(names, self.spans.tolist()):
            g = parent.create_group(name)
            args = (rec, g, self.sample_factor, self.max_slots, chunk_rows)
            if traced_build:
                rows, seconds, peak = traced(write_table, *args, span=span, compress=compress)
                self.peak_bytes.append(peak)
            else:
                t = time.perf_counter()
                rows = write_table(*args, span=span, compress=compress)
                seconds = time.perf_counter() - t
            self.groups.append(g)
            self.rows.append(rows)
            self.seconds.append(seconds)

    def scheme(self, name="exact", scale=1.0):
        """The scheme called `name` for these tables (their slot, the
        recording's heat capacities and wall); scale: every conductance
        times it (the slot times it: a row exchanges H x slot)."""
        rec = self.rec
        return scheme(name, rec.heat_capacity, slot_seconds(rec, self.sample_factor) * scale,
                      rec.wall_temperature)

    def stores(self, sch, which=None, chunk_rows=1 << 22, cache_bytes=None):
        """TableStores of the tables `which` (None: all), for the scheme sch;
        cache_bytes: each one's memory cache (None: its default)."""
        which = range(len(self.groups)) if which is None else which
        return [TableStore(self.groups[q], sch, chunk_rows, cache_bytes) for q in which]
