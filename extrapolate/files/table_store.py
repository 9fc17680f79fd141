"""A collision table on disk, read back in chunks.

The table lives in an HDF5 group (``/table`` of an extrapolation file) with
one dataset per column of :data:`extrapolate.method.collisions.COLUMNS`.  Replay
reads it chunk by chunk every period, so memory is bounded by the chunk size,
not by the length of the table; a table smaller than ``cache_bytes`` (by
default half the memory available, :func:`memory_budget`) is read and
prepared once and kept.
"""
from __future__ import annotations

import contextlib
import tempfile

import h5py
import numpy as np

from ..method.collisions import COLUMNS

UNITS = {"i": "1", "j": "1", "start": "slot", "slots": "slot", "conductance": "W/K"}


@contextlib.contextmanager
def scratch(folder=None):
    """An HDF5 file for tables that are not kept, in a temporary folder
    (inside `folder`, if given) removed with it when the block ends."""
    with tempfile.TemporaryDirectory(dir=folder) as tmp, h5py.File(f"{tmp}/tables.h5", "w") as f:
        yield f


#: HDF5's filters for the tables an extrapolation keeps (any HDF5 library
#: reads them): a table 0.225 of its size, for about 1.4 s more to write
#: and 0.3 s more to read 9 M rows (docs/results.md)
TABLE_FILTERS = {"shuffle": True, "compression": "gzip", "compression_opts": 1}


class TableWriter:
    """Appends table parts (dicts of COLUMNS arrays, in order) to an HDF5
    group; slot in s; expected_rows (an upper bound will do) sizes the HDF5
    chunks; the sampling factor and the longest piece in slots (None:
    whole collisions, stored as -1) are stored on the group; compress:
    through TABLE_FILTERS."""

    def __init__(self, group: h5py.Group, slot: float, expected_rows=1 << 18, sample_factor=1,
                 max_slots=None, compress=False):
        self.group, self.rows = group, 0
        chunk = int(min(1 << 16, max(1024, expected_rows)))   # small tables stay small
        for name, dtype in COLUMNS.items():
            d = group.create_dataset(name, shape=(0,), dtype=dtype, chunks=(chunk,),
                                     maxshape=(None,), **(TABLE_FILTERS if compress else {}))
            d.attrs["units"] = UNITS[name]
        group.attrs["slot_seconds"] = slot
        group.attrs["sample_factor"] = sample_factor
        group.attrs["max_slots"] = -1 if max_slots is None else max_slots

    def append(self, table: dict):
        n = len(table["i"])
        for name, dtype in COLUMNS.items():
            d = self.group[name]
            d.resize(self.rows + n, axis=0)
            d[self.rows:] = np.asarray(table[name], dtype)
        self.rows += n


def memory_budget(fraction=0.5) -> int:
    """Bytes the replay may keep prepared tables in: `fraction` of the memory
    available now (MemAvailable of /proc/meminfo; 1 GiB where unknown)."""
    try:
        with open("/proc/meminfo") as f:
            kib = next(int(line.split()[1]) for line in f if line.startswith("MemAvailable:"))
    except (OSError, StopIteration, ValueError, IndexError):
        return 1 << 30
    return int(fraction * kib * 1024)


def storage_bytes(group: h5py.Group) -> int:
    """Bytes a table group's columns take on disk."""
    return sum(group[name].id.get_storage_size() for name in COLUMNS)


class TableStore:
    """Chunked reader of a table group, for one replay scheme.

    Parameters
    ----------
    group : h5py.Group holding the columns.
    scheme : the :class:`extrapolate.replay.Scheme` that replays it: only its
        ``columns`` are read, chunks are cut between slots where it needs
        ``whole_slots``, and each chunk read is ``scheme.prepare``-d; cached
        chunks are kept prepared, so that work is done once, not once per
        period.
    chunk_rows : rows per chunk.
    cache_bytes : keep every chunk in memory if the table is no larger
        (the scheme's ``row_bytes`` a row; None: :func:`memory_budget`).
    """

    def __init__(self, group, scheme, chunk_rows=1 << 22, cache_bytes=None):
        self.group, self.scheme = group, scheme
        self.rows = len(group["i"])
        self.bounds = self._bounds(int(chunk_rows), scheme.whole_slots)
        if cache_bytes is None:
            cache_bytes = memory_budget()
        self.cached = self.rows * scheme.row_bytes <= cache_bytes
        self._cache = [] if self.cached else None

    def _bounds(self, chunk, whole_slots):
        out, a = [], 0
        start = self.group["start"]
        while a < self.rows:
            b = min(a + chunk, self.rows)
            if whole_slots and b < self.rows:
                s = start[b]
                col = start[a:b]
                cut = a + int(np.searchsorted(col, s, side="left"))
                if cut == a:      # one slot longer than a chunk: take all of it
                    cut = b + int(np.searchsorted(start[b:], s, side="right"))
                b = cut
            out.append((a, b))
            a = b
        return out

    def _read(self, a, b):
        return self.scheme.prepare({name: self.group[name][a:b] for name in self.scheme.columns})

    def __iter__(self):
        if self._cache is not None and self._cache:
            yield from self._cache
            return
        for a, b in self.bounds:
            chunk = self._read(a, b)
            if self._cache is not None:
                self._cache.append(chunk)
            yield chunk
