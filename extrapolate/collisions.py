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
    keep = np.flatnonzero(sample % keep_every == 0)
    q, i, j, h = sample[keep] // keep_every, i[keep], j[keep], h[keep]
    if len(q) == 0:
        return {k: np.zeros(0, dt) for k, dt in COLUMNS.items()}
    key = i * (max(i.max(), j.max()) + 1) + j
    order = np.lexsort((q, key))          # by pair, then time; stable
    ks, qs = key[order], q[order]
    new_run = np.ones(len(qs), bool)
    new_run[1:] = (ks[1:] != ks[:-1]) | (qs[1:] != qs[:-1] + 1)
    run_start = qs[np.flatnonzero(new_run)][np.cumsum(new_run) - 1]
    offset = qs - run_start
    new_piece = new_run if max_slots is None else new_run | (offset % max_slots == 0)
    piece = np.cumsum(new_piece) - 1
    first = np.flatnonzero(new_piece)     # sorted position of each piece's first sample
    slots = np.diff(np.append(first, len(qs)))
    hsum = np.bincount(piece, weights=h[order], minlength=len(first))
    # order of appearance: a piece's first row in the recording's own order
    appear = np.argsort(order[first], kind="stable")
    first = first[appear]
    return {"i": i[order][first].astype(np.int32),
            "j": j[order][first].astype(np.int32),
            "start": qs[first],
            "slots": slots[appear].astype(np.int32),
            "conductance": hsum[appear] / slots[appear]}


def duration_cdf(slots):
    """Cumulative distribution of collision durations (the paper's Fig. 9).

    slots : (R,) int, durations of whole (unsplit) collisions, in slots.
    Returns (d, F): the distinct durations, ascending, and the fraction of
    collisions lasting at most d.
    """
    d, counts = np.unique(np.asarray(slots), return_counts=True)
    return d, np.cumsum(counts) / max(1, counts.sum())
