"""The collision table (the paper's Table 1 and Algorithm 2).

Time inside a recorded period is counted in *slots*: one slot is the time
between two kept contact samples, ``sample_factor * sample_every * dt`` seconds.
A contact present at a kept sample acts for one slot from that sample's time.

A table row is one collision piece: particles ``i < j`` (indices of the
recording), ``start`` (slot index of its first sample), ``slots`` (its
duration m, in slots) and ``conductance`` (W/K, the mean of the recorded
conductances over the piece).  Rows are in order of appearance: by start slot,
then in the order the DEM listed the contacts at that sample.
"""
from __future__ import annotations

from .jit import njit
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


def build_table(sample, i, j, conductance, sample_factor=1, max_slots=None):
    """Merge contact samples into collisions and split the long ones.

    Parameters
    ----------
    sample : (C,) int, index of the contact sample of each row, rows ordered
        by sample.
    i, j : (C,) int, particle indices, i < j.
    conductance : (C,) float, W/K.
    sample_factor : int, the sampling factor n: only samples whose index is a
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
    check_rows(i, j, h)
    if len(sample) and np.any(np.diff(sample) < 0):
        raise ValueError("rows must be ordered by sample")
    n_samples = int(sample[-1]) + 1 if len(sample) else 0
    parts = list(stream_table(lambda a, b: (sample[a:b], i[a:b], j[a:b], h[a:b]),
                              sample_offsets(sample, n_samples), sample_factor, max_slots,
                              window_rows=len(sample) + 1))
    if not parts:
        return {k: np.zeros(0, dt) for k, dt in COLUMNS.items()}
    return {k: np.concatenate([p[k] for p in parts]).astype(COLUMNS[k]) for k in COLUMNS}


def check_rows(i, j, h, n=None, first=0):
    """Contact rows: 0 <= i < j (< n if given), conductances h finite and
    >= 0 W/K; ValueError naming the column and the first bad row (counted
    from `first`) otherwise.  Reductions first (cheap), the culprit looked
    for only on failure."""
    if not len(i):
        return
    top = np.iinfo(np.int64).max if n is None else n
    if not (i.min() >= 0 and j.max() < top and np.all(j > i)):
        k = int(np.flatnonzero((i < 0) | (j <= i) | (j >= top))[0])
        raise ValueError(f"i, j: row {first + k}: i = {i[k]}, j = {j[k]}: need 0 <= i < j"
                         + ("" if n is None else f" < N = {n}"))
    if not (h.min() >= 0 and np.isfinite(h.max())):           # NaN fails the first
        k = int(np.flatnonzero(~np.isfinite(h) | (h < 0))[0])
        raise ValueError(f"conductance: row {first + k}: {h[k]!r} (must be finite and >= 0 W/K)")


def first_repeat(sample, i, j, n):
    """Index of the first row whose pair (i, j) already appeared in its
    sample (rows ordered by sample; i, j < n), or -1 if every pair is
    unique per sample.  A recorder writes each sample's pairs sorted, and
    then one pass over the rows decides; other orders are sorted first."""
    if len(i) < 2:
        return -1
    key = np.asarray(i, np.int64) * n + np.asarray(j, np.int64)
    same = np.diff(sample) == 0
    if not np.any(same & (np.diff(key) <= 0)):       # sorted within each sample
        return -1
    order = np.lexsort((key, sample))
    repeat = (np.diff(key[order]) == 0) & (np.diff(np.asarray(sample)[order]) == 0)
    if not repeat.any():
        return -1
    return int(np.sort(order[1:][repeat])[0])


def sample_offsets(sample_column, n_samples, chunk=1 << 24):
    """Row offsets of each sample: rows of sample s are [off[s], off[s + 1]).

    sample_column : an array-like (an HDF5 dataset will do) of the sample
    index of each row, ordered by sample; read `chunk` rows at a time."""
    counts = np.zeros(n_samples, np.int64)
    for a in range(0, len(sample_column), chunk):
        counts += np.bincount(np.asarray(sample_column[a:a + chunk], np.int64),
                              minlength=n_samples)[:n_samples]
    return np.concatenate([[0], np.cumsum(counts)])


#: open partners tracked per particle at first; doubled when a particle has more
WIDTH = 16
_NO_LIMIT = np.iinfo(np.int64).max


@njit(nogil=True)
def _pieces(q, i, j, h, m, partner, last, length, open_piece, first_piece, n_open,
            out_i, out_j, out_start, out_slots, out_h):
    """One pass over rows in recording order (q: slot of each row, ordered).

    Per particle a, up to W open runs with partners b > a: partner[a, k],
    the slot of its last row last[a, k], the length so far of its current
    piece length[a, k] and that piece's global number open_piece[a, k].  A
    row extends its pair's piece when the pair was in contact at the slot
    before and the piece is shorter than m slots; otherwise it opens a new
    piece.  Pieces are numbered in the order they open, which is the order
    of appearance; out_* hold pieces first_piece onwards, n_open were
    opened before these rows.  Returns (pieces opened in total, rows done):
    fewer rows than given if a particle had more than W open partners at
    once (nothing of that row is done; the caller widens and goes on)."""
    W = partner.shape[1]
    for r in range(len(q)):
        a, b, s = i[r], j[r], q[r]
        k_pair, k_free = -1, -1
        for k in range(W):
            p = partner[a, k]
            if p == b:
                k_pair = k
                break
            if k_free < 0 and (p < 0 or last[a, k] < s - 1):
                k_free = k
        if k_pair >= 0 and last[a, k_pair] == s - 1 and length[a, k_pair] < m:
            g = open_piece[a, k_pair] - first_piece
            out_slots[g] += 1
            out_h[g] += h[r]
            length[a, k_pair] += 1
            last[a, k_pair] = s
            continue
        k = k_pair if k_pair >= 0 else k_free
        if k < 0:
            return n_open, r
        g = n_open - first_piece
        out_i[g] = a
        out_j[g] = b
        out_start[g] = s
        out_slots[g] = 1
        out_h[g] = h[r]
        partner[a, k] = b
        last[a, k] = s
        length[a, k] = 1
        open_piece[a, k] = n_open
        n_open += 1
    return n_open, len(q)


def stream_table(contacts, offsets, sample_factor=1, max_slots=None, window_rows=1 << 22,
                 n_particles=None):
    """The collision table, built window by window: yields dicts of COLUMNS
    arrays whose concatenation is the table of :func:`build_table`, reading
    about `window_rows` contact rows at a time.

    contacts : callable (start, stop) -> (sample, i, j, conductance) of the
        recording's rows [start, stop) (:meth:`Recording.contacts`).
    offsets : (S + 1,) int, :func:`sample_offsets`.
    sample_factor, max_slots : as in build_table.
    n_particles : particle count (default: found from the rows).

    One pass in recording order (numba), with each particle's open runs
    carried from window to window.  A piece can be handed out once it can
    no longer grow: when it has max_slots slots or its pair missed a slot.
    Memory: the rows of one window and the pieces not yet handed out (with
    max_slots None, a contact lasting the whole period holds back every
    piece after it: the whole table).
    """
    m = _NO_LIMIT if max_slots is None else int(max_slots)
    if m < 1:
        raise ValueError(f"max_slots must be >= 1 or None, got {max_slots}")
    n = int(sample_factor)
    if n < 1:
        raise ValueError(f"sample_factor must be >= 1, got {sample_factor}")
    n_samples = len(offsets) - 1
    n_slots = -(-n_samples // n)
    # first row of each slot q (the rows of sample q n onwards), q = 0..n_slots
    slot_row = np.asarray(offsets, np.int64)[np.minimum(np.arange(n_slots + 1) * n, n_samples)]
    state = None
    buf = {k: np.zeros(0, dt) for k, dt in (("i", np.int64), ("j", np.int64), ("start", np.int64),
                                            ("slots", np.int64), ("conductance", np.float64))}
    first = 0                  # global number of the first piece in buf
    q0 = 0
    while q0 < n_slots:
        q1 = int(np.searchsorted(slot_row, slot_row[q0] + window_rows, side="right")) - 1
        q1 = min(max(q1, q0 + 1), n_slots)
        q, i, j, h = _slot_rows(*contacts(slot_row[q0], slot_row[q1]), n)
        if state is None:
            N = n_particles if n_particles is not None else int(j.max()) + 1 if len(j) else 1
            state = _state(N, WIDTH)
        state, out = _grow(state, buf, first, q, i, j, h, m)
        size = len(out["i"])
        # pieces that can still grow: shorter than m and in contact at the last slot
        partner, last, length, open_piece = state
        growing = (partner >= 0) & (last == q1 - 1) & (length < m)
        hold_from = int(open_piece[growing].min()) - first if growing.any() else size
        yield _as_table({k: v[:hold_from] for k, v in out.items()})
        buf = {k: v[hold_from:] for k, v in out.items()}
        first += hold_from
        q0 = q1
    if len(buf["i"]):
        yield _as_table(buf)


def _slot_rows(sample, i, j, h, n):
    """The rows of every n-th sample, as (slot, i, j, conductance) arrays of
    the kernels' types."""
    keep = np.flatnonzero(sample % n == 0)
    return (np.ascontiguousarray(sample[keep] // n, np.int64),
            np.ascontiguousarray(i[keep], np.int64), np.ascontiguousarray(j[keep], np.int64),
            np.ascontiguousarray(h[keep], np.float64))


def _grow(state, buf, first, q, i, j, h, m):
    """The pieces held in `buf` (numbered from `first`) grown and added to
    by the window's rows (q, i, j, h), the open runs' state widened as
    needed; returns (state, the pieces)."""
    held = len(buf["i"])
    out = {k: np.empty(held + len(q), v.dtype) for k, v in buf.items()}
    for k in out:
        out[k][:held] = buf[k]
    total, r = first + held, 0
    while r < len(q):
        total, done = _pieces(q[r:], i[r:], j[r:], h[r:], m, *state, first, total,
                              out["i"], out["j"], out["start"], out["slots"],
                              out["conductance"])
        r += done
        if r < len(q):
            state = _widen(state)
    return state, {k: v[:total - first] for k, v in out.items()}


def _as_table(pieces):
    """Finished pieces (conductance summed over their slots) as table rows."""
    return {"i": pieces["i"].astype(np.int32), "j": pieces["j"].astype(np.int32),
            "start": pieces["start"], "slots": pieces["slots"].astype(np.int32),
            "conductance": pieces["conductance"] / pieces["slots"]}


def _state(n, width):
    """partner, last, length, open_piece arrays of n particles x width runs."""
    return (np.full((n, width), -1, np.int64), np.full((n, width), -2, np.int64),
            np.zeros((n, width), np.int64), np.zeros((n, width), np.int64))


def _widen(state):
    """The same state with twice the runs per particle."""
    n, w = state[0].shape
    wide = _state(n, 2 * w)
    for a, b in zip(wide, state):
        a[:, :w] = b
    return wide


def duration_cdf(slots):
    """Cumulative distribution of collision durations (the paper's Fig. 9).

    slots : (R,) int, durations of whole (unsplit) collisions, in slots.
    Returns (d, F): the distinct durations, ascending, and the fraction of
    collisions lasting at most d.
    """
    d, counts = np.unique(np.asarray(slots), return_counts=True)
    return d, np.cumsum(counts) / max(1, counts.sum())
