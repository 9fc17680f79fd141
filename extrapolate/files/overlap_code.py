"""Contact overlaps stored small: quantised, as differences along each pair.

A contact that lasts is one pair (i, j) in consecutive samples, and its
overlap changes little from one sample to the next.  Each overlap (m) is
rounded to a whole number of quanta q (m); the code of a row is that number
less the same pair's in the previous sample, or the number itself where
the pair was not in contact in the previous sample, or where the sample is
a key sample (its index a multiple of `key_every`), so that samples can
be read from any key sample on.  The codes are small integers, stored
zigzagged (0, -1, 1, -2, ... as 0, 1, 2, 3, ...: unsigned, so that the high
bytes of small negative codes are zeros too), which HDF5's shuffle and
deflate filters store in about two bytes.

The reader's work (``docs/data-contract.md``): from a key sample on, unzigzag
the codes, sum them along each pair's run of consecutive samples, and
multiply by q.
Both directions are exact integer arithmetic: the overlaps read are the
recorded ones rounded to q, whatever the rows read at once.
"""
from __future__ import annotations

import numpy as np

#: the quantum, as a fraction of the smallest radius: 5e-11 m for 5 mm
#: spheres, so that YADE's law 2 (k1 + k2) r1 r2 / d changes by less than
#: 3e-9 of itself (d ~ 2 r), Kern's by (k1 + k2) q / 2 W/K at most; measured
#: on the tiny and demo drums: temperatures within 2e-10 K of the full
#: recording's over 100 extrapolated periods (Kern's law: 5e-9 K)
QUANTUM_OF_RADIUS = 1e-8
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
    """The codes (uint32, zigzagged) of contact rows ordered by sample.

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
    zigzag = np.where(codes >= 0, 2 * codes, -2 * codes - 1)
    if len(zigzag) and zigzag.max() > 2 * _LIMIT:
        k = int(np.argmax(zigzag))
        raise ValueError(f"overlap {overlap[k]!r} m at row {k}: it changed by more than "
                         f"{_LIMIT} quanta of {quantum:.3g} m in a sample")
    return zigzag.astype(np.uint32), ((sample[last], key[last], v[last]) if len(sample)
                                      else carry)


def decode(sample, i, j, codes, n, quantum, key_every=KEY_EVERY):
    """The overlaps (m) of contact rows ordered by sample: every row of the
    samples from a key sample (or the file's first) on; the inverse of
    :func:`encode`."""
    sample = np.asarray(sample, np.int64)
    key = np.asarray(i, np.int64) * n + np.asarray(j, np.int64)
    order, start = _starts(sample, key, key_every)
    z = np.asarray(codes, np.int64)
    c = ((z >> 1) ^ -(z & 1))[order]                # unzigzagged
    total = np.cumsum(c)
    run = np.cumsum(start) - 1
    v = np.empty(len(c), np.int64)
    v[order] = total - (total - c)[start][run]
    return v * quantum
