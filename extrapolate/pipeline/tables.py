"""The collision tables of a loaded recording, built into HDF5 groups:
what `run`, `study` and `trust` replay."""
from __future__ import annotations

import numpy as np

from ..files.table_store import TableWriter
from ..method.collisions import stream_table
from ..method.extrapolation import slot_seconds


def write_table(rec, group, sample_factor, max_slots, chunk_rows=1 << 22, span=None):
    """Build the collision table of `rec` into the HDF5 group `group`,
    window by window (memory: one window's rows and the pieces not yet
    handed out); returns the rows written.  span: the recorded periods
    [s, e) whose contacts make the table (None: all of [t0, t1]; a span
    that is the whole recording is written as None)."""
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
                         sample_factor=sample_factor, max_slots=max_slots)
    if span is not None:
        group.attrs["recorded_periods"] = np.asarray(span)
    for part in stream_table(contacts, offsets, sample_factor, max_slots,
                             chunk_rows, n_particles=rec.n):
        writer.append(part)
    return writer.rows
