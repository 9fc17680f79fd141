"""The collision table (the paper's Table 1 and Algorithm 2).

Time inside a recorded period is counted in *slots*: one slot is the time
between two kept contact samples, ``keep_every * sample_every * dt`` seconds.
A contact present at a kept sample acts for one slot from that sample's time.

A table row is one collision piece: particles ``i < j`` (indices of the
recording), ``start`` (slot index of its first sample), ``slots`` (its
duration m, in slots) and ``conductance`` (W/K, the mean of the recorded
conductances over the piece).  Rows are in order of appearance: by start slot,
then in the order the DEM listed the contacts at that sample.
"""
from __future__ import annotations

import numpy as np

#: column names and dtypes of a collision table
COLUMNS = {"i": np.int32, "j": np.int32, "start": np.int64,
           "slots": np.int32, "conductance": np.float64}


def max_slots_for(max_steps, slot_steps):
    """Longest piece in slots for a maximum duration of ``max_steps`` DEM
    steps (None: unlimited); rounded down to whole slots, at least one."""
    if max_steps is None:
        return None
    if max_steps <= 0:
        raise ValueError(f"maximum collision duration must be > 0 DEM steps, got {max_steps}")
    return max(1, int(max_steps) // int(slot_steps))


def build_table(sample, i, j, conductance, keep_every=1, max_slots=None):
    """Merge contact samples into collisions and split the long ones.

    Parameters
    ----------
    sample : (C,) int, index of the contact sample of each row, rows ordered
        by sample.
    i, j : (C,) int, particle indices, i < j.
    conductance : (C,) float, W/K.
    keep_every : int, the sampling factor n: only samples whose index is a
        multiple of n are kept; slot q is kept sample q * n.
    max_slots : int or None, split collisions into pieces of at most this many
        slots (the paper's Delta t_c^max); None keeps them whole.

    Returns
    -------
    dict of arrays named as :data:`COLUMNS`, rows in order of appearance.
    """
    sample = np.asarray(sample, np.int64)
    i = np.asarray(i, np.int64)
    j = np.asarray(j, np.int64)
    h = np.asarray(conductance, np.float64)
    if not (len(sample) == len(i) == len(j) == len(h)):
        raise ValueError("sample, i, j and conductance must have the same length")
    if keep_every < 1:
        raise ValueError(f"keep_every must be >= 1, got {keep_every}")
    if max_slots is not None and max_slots < 1:
        raise ValueError(f"max_slots must be >= 1 or None, got {max_slots}")
    if len(h) and (not np.all(np.isfinite(h)) or h.min() < 0):
        raise ValueError("conductances must be finite and >= 0 W/K")
    if len(sample) and np.any(np.diff(sample) < 0):
        raise ValueError("rows must be ordered by sample")
    n_samples = int(sample[-1]) + 1 if len(sample) else 0
    # one window holding every row; unlimited pieces are at most the period
    whole = max(1, -(-n_samples // keep_every)) if max_slots is None else max_slots
    parts = list(stream_table(lambda a, b: (sample[a:b], i[a:b], j[a:b], h[a:b]),
                              sample_offsets(sample, n_samples), keep_every, whole,
                              window_rows=len(sample) + 1))
    if not parts:
        return {k: np.zeros(0, dt) for k, dt in COLUMNS.items()}
    return {k: np.concatenate([p[k] for p in parts]).astype(COLUMNS[k]) for k in COLUMNS}


def sample_offsets(sample_column, n_samples, chunk=1 << 24):
    """Row offsets of each sample: rows of sample s are [off[s], off[s + 1]).

    sample_column : an array-like (an HDF5 dataset will do) of the sample
    index of each row, ordered by sample; read `chunk` rows at a time."""
    counts = np.zeros(n_samples, np.int64)
    for a in range(0, len(sample_column), chunk):
        counts += np.bincount(np.asarray(sample_column[a:a + chunk], np.int64),
                              minlength=n_samples)[:n_samples]
    return np.concatenate([[0], np.cumsum(counts)])


def stream_table(contacts, offsets, keep_every=1, max_slots=10, window_rows=1 << 22):
    """The table of :func:`build_table`, built window by window: yields
    dicts of COLUMNS arrays whose concatenation equals build_table's result,
    holding about `window_rows` rows (plus a look-ahead of max_slots slots)
    in memory at a time, however long the recording.

    contacts : callable (start, stop) -> (sample, i, j, conductance) of the
        recording's rows [start, stop) (:meth:`Recording.contacts`).
    offsets : (S + 1,) int, :func:`sample_offsets`.
    keep_every, max_slots : as in build_table; max_slots must be a number:
        a piece then ends within max_slots slots of its start, which is what
        lets a window be finished without the rest of the recording.

    A piece belongs to the window its first slot is in; a window reads
    max_slots - 1 slots past its end to finish its pieces, and hands the
    next one the start of every run still going on at its last slot.
    """
    if max_slots is None or max_slots < 1:
        raise ValueError("stream_table needs a maximum piece length (max_slots >= 1)")
    n = int(keep_every)
    n_samples = len(offsets) - 1
    n_slots = -(-n_samples // n)
    # first row of each slot q (the rows of sample q n onwards), q = 0..n_slots
    slot_row = np.asarray(offsets, np.int64)[np.minimum(np.arange(n_slots + 1) * n, n_samples)]
    carry_key, carry_start = np.zeros(0, np.int64), np.zeros(0, np.int64)
    q0 = 0
    while q0 < n_slots:
        # slots [q0, q1): about window_rows rows, at least one slot
        q1 = int(np.searchsorted(slot_row, slot_row[q0] + window_rows, side="right")) - 1
        q1 = min(max(q1, q0 + 1), n_slots)
        sample, i, j, h = contacts(slot_row[q0], slot_row[min(q1 + max_slots - 1, n_slots)])
        keep = np.flatnonzero(sample % n == 0)
        q, i, j, h = sample[keep] // n, i[keep], j[keep], h[keep]
        if len(h) and (not np.all(np.isfinite(h)) or h.min() < 0):
            raise ValueError("conductances must be finite and >= 0 W/K")
        key = i * (1 << 32) + j
        order = np.lexsort((q, key))
        ks, qs = key[order], q[order]
        new_run = np.ones(len(qs), bool)
        new_run[1:] = (ks[1:] != ks[:-1]) | (qs[1:] != qs[:-1] + 1)
        first = np.flatnonzero(new_run)
        start = qs[first]
        # runs that go on from the previous window start where it said
        if len(carry_key):
            at = np.searchsorted(carry_key, ks[first])
            at = np.minimum(at, len(carry_key) - 1)
            goes_on = (start == q0) & (carry_key[at] == ks[first])
            start = np.where(goes_on, carry_start[at], start)
        run_start = start[np.cumsum(new_run) - 1]
        offset = qs - run_start
        new_piece = new_run | (offset % max_slots == 0)
        piece = np.cumsum(new_piece) - 1
        pf = np.flatnonzero(new_piece)
        slots = np.diff(np.append(pf, len(qs)))
        hsum = np.bincount(piece, weights=h[order], minlength=len(pf))
        # where each piece really starts: the head of a run carried over
        # belongs to a piece of the previous window (it starts before q0)
        true_start = run_start[pf] + offset[pf] // max_slots * max_slots
        mine = np.flatnonzero((true_start >= q0) & (true_start < q1))
        mine = mine[np.argsort(order[pf[mine]], kind="stable")]
        f = pf[mine]
        yield {"i": i[order][f].astype(np.int32), "j": j[order][f].astype(np.int32),
               "start": qs[f], "slots": slots[mine].astype(np.int32),
               "conductance": hsum[mine] / slots[mine]}
        last = np.flatnonzero(qs == q1 - 1)           # runs going on at the window's last slot
        carry_key, carry_start = ks[last], run_start[last]   # ks sorted: carry_key sorted
        q0 = q1


def duration_cdf(slots):
    """Cumulative distribution of collision durations (the paper's Fig. 9).

    slots : (R,) int, durations of whole (unsplit) collisions, in slots.
    Returns (d, F): the distinct durations, ascending, and the fraction of
    collisions lasting at most d.
    """
    d, counts = np.unique(np.asarray(slots), return_counts=True)
    return d, np.cumsum(counts) / max(1, counts.sum())
