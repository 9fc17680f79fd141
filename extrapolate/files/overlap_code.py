"""Contact overlaps stored small: quantised, as differences along each pair.

A contact that lasts is one pair (i, j) in consecutive samples, and its
overlap changes little from one sample to the next.  Each overlap (m) is
rounded to a whole number of quanta q (m); the code of a row is that number
less the same pair's in the previous sample, or the number itself where
the pair was not in contact in the previous sample, or where the sample is
a key sample (its index a multiple of `key_every`), so that samples can
be read from any key sample on.  The codes are small integers, which
HDF5's shuffle and deflate filters store in about two bytes.

The reader's work (``docs/data-contract.md``): from a key sample on, sum
the codes along each pair's run of consecutive samples, and multiply by q.
Both directions are exact integer arithmetic: the overlaps read are the
recorded ones rounded to q, whatever the rows read at once.
"""
from __future__ import annotations

import numpy as np

#: the quantum, as a fraction of the smallest radius: 5e-12 m for 5 mm
#: spheres, so that YADE's law 2 (k1 + k2) r1 r2 / d changes by less than
#: 3e-10 of itself (d ~ 2 r), Kern's by (k1 + k2) q / 2 W/K at most
QUANTUM_OF_RADIUS = 1e-9
#: key samples: every this many samples the codes are the overlaps themselves
KEY_EVERY = 256
_LIMIT = 2 ** 31 - 1


def quantum_for(radius) -> float:
    """The overlap quantum (m) of a bed of radii `radius` (m)."""
    return QUANTUM_OF_RADIUS * float(np.min(radius))


def _starts(sample, key, key_every):
    """In the order (key, sample): the order, and whether each row starts a
    run (not the same pair in the previous sample, or a key sample)."""
    order = np.lexsort((sample, key))
    k, s = key[order], sample[order]
    start = np.ones(len(order), bool)
    start[1:] = (k[1:] != k[:-1]) | (s[1:] != s[:-1] + 1)
    start |= s % key_every == 0
    return order, start


def encode(sample, i, j, overlap, n, quantum, key_every=KEY_EVERY, carry=None):
    """The codes (int32) of contact rows ordered by sample.

    sample, i, j : (C,) int; overlap : (C,) m; n : particle count;
    quantum : m.  carry: what the previous call returned for the rows
    before these (None: these are the first).  Returns (codes, carry).
    Raises ValueError for an overlap beyond 2**31 quanta (2 radii).
    """
    sample = np.asarray(sample, np.int64)
    v = np.rint(np.asarray(overlap, np.float64) / quantum)
    if len(v) and not np.abs(v).max() <= _LIMIT:
        k = int(np.flatnonzero(~(np.abs(v) <= _LIMIT))[0])
        raise ValueError(f"overlap {overlap[k]!r} m at row {k}: beyond {_LIMIT} quanta of "
                         f"{quantum:.3g} m")
    v = v.astype(np.int64)
    key = np.asarray(i, np.int64) * n + np.asarray(j, np.int64)
    c_s, c_key, c_v = carry if carry is not None else (np.zeros(0, np.int64),) * 3
    s_all, k_all, v_all = (np.concatenate([a, b]) for a, b in
                           ((c_s, sample), (c_key, key), (c_v, v)))
    order, start = _starts(s_all, k_all, key_every)
    ordered = v_all[order]
    code = ordered.copy()
    code[~start] -= ordered[np.flatnonzero(~start) - 1]
    codes = np.empty_like(code)
    codes[order] = code
    codes = codes[len(c_s):]
    last = sample == sample[-1] if len(sample) else slice(0)
    return codes.astype(np.int32), ((sample[last], key[last], v[last]) if len(sample)
                                    else carry)


def decode(sample, i, j, codes, n, quantum, key_every=KEY_EVERY):
    """The overlaps (m) of contact rows ordered by sample: every row of the
    samples from a key sample (or the file's first) on; the inverse of
    :func:`encode`."""
    sample = np.asarray(sample, np.int64)
    key = np.asarray(i, np.int64) * n + np.asarray(j, np.int64)
    order, start = _starts(sample, key, key_every)
    c = np.asarray(codes, np.int64)[order]
    total = np.cumsum(c)
    run = np.cumsum(start) - 1
    v = np.empty(len(c), np.int64)
    v[order] = total - (total - c)[start][run]
    return v * quantum
