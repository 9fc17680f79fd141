"""Chaining recorded periods: which table each extrapolated period replays.

A recording of R consecutive periods of length tau (scene key
``time.recorded_periods``) is cut, from its end, into tables of `group`
recorded periods each (an extrapolated period of group x tau): table q
holds the contacts of its span [s_q, e_q) of recorded periods.  An
extrapolation replays them in an order (``sequence``), moving from the end
of the table a just replayed to the start of the next one b by an optimal
pairing of the positions there.  Where b starts where a ends, the pairing
is the identity: the chain goes on as the DEM went on (but at the seam of
a pooled recording, where one replicate ends and the next starts).

Modes:

- ``none``: the last table alone, repeated (its own pairing, from its end
  at t1 to its start): one map, applied every period, as with R = 1;
- ``cycle``: the tables in their recorded order, again and again: the one
  map of the whole recording, seen at every period;
- ``random``: each period a table drawn at random (seeded), so that the
  particles are not moved along the cycles of one permutation only;
- ``blocks``: from the end of the last table, a table drawn at random
  (seeded), then the tables after it in their recorded order to the last,
  again and again: the recorded sample entered at random places, with a
  pairing every (L + 1) / 2 periods on average instead of every period
  (docs/trust.md: each pairing conducts faster at first).
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .pairing import groups_of, pair

MODES = ("random", "cycle", "none", "blocks")


@dataclasses.dataclass
class Chain:
    """spans : (L, 2) int, the recorded periods [s, e) of each table.
    sequence : (K,) int, the table (0..L-1) replayed in period k = 1..K.
    pairing : {(a, b): (N,) int}, from the end of table a to the start of
        table b (f[j] = i: the particle at place i takes place j); present
        for every transition of the sequence, for (L - 1, 0) and, in a
        cycle, for every (a, a + 1).
    The extrapolation starts at t1, the end of table L - 1."""
    spans: np.ndarray
    sequence: np.ndarray
    pairing: dict

    @classmethod
    def single(cls, f_ext, count):
        """One table, repeated `count` times with the pairing f_ext."""
        return cls(np.array([[0, 1]]), np.zeros(count, np.int64), {(0, 0): np.asarray(f_ext)})

    @property
    def first_map(self):
        """The pairing from the end of the last table to the start of the
        first: with one table, the map applied every period."""
        return self.pairing[len(self.spans) - 1, 0]

    def transitions(self):
        """(a, b) of each period k = 1..K."""
        prev = np.concatenate([[len(self.spans) - 1], self.sequence[:-1]])
        return list(zip(prev.tolist(), self.sequence.tolist()))


def mode_for(asked, tables):
    """The chain mode: `asked`, or for "auto" cycle with 2 tables or more,
    none with one.  (Measured on the tiny and the demo drums: cycling four
    recorded periods kept every heating time inside the DEM's own spread on
    both; a random chain did on the tiny drum only, and heated the demo
    drum's bed 2-2.4 % early.)"""
    if asked == "auto":
        return "cycle" if tables >= 2 else "none"
    if asked not in MODES:
        raise ValueError(f"unknown chain {asked!r}; known: auto, {', '.join(MODES)}")
    return asked


def sequence(mode, tables, count, seed=0):
    """(count,) int: the table of each period k = 1..count among `tables`."""
    if mode == "random":
        return np.random.default_rng(seed).integers(tables, size=count)
    if mode == "blocks":
        rng, out, a = np.random.default_rng(seed), np.empty(count, np.int64), tables - 1
        for k in range(count):
            a = a + 1 if a < tables - 1 else int(rng.integers(tables))
            out[k] = a
        return out
    if mode == "cycle":
        return np.arange(count) % tables
    return np.zeros(count, np.int64)


def spans(recorded_periods, group, mode, tables=None):
    """(L, 2) int: the tables' spans [s, e) of `group` recorded periods,
    cut from the end of a recording of `recorded_periods`: the last
    `tables` of them (None: as many as fit, the first R mod group periods
    left out); mode none keeps the last alone."""
    if not 1 <= group <= recorded_periods:
        raise ValueError(f"a period of {group} recorded periods does not fit a recording "
                         f"of {recorded_periods}")
    fit = recorded_periods // group
    L = 1 if mode == "none" else fit if tables is None else tables
    if not 1 <= L <= fit:
        raise ValueError(f"{L} tables of {group} recorded periods do not fit a recording of "
                         f"{recorded_periods}")
    ends = recorded_periods - group * np.arange(L)[::-1]
    return np.column_stack([ends - group, ends])


def build(rec, mode, count, seed=0, group=1, tables=None):
    """The Chain of `count` periods of `group` recorded periods over the
    recording `rec` (a Recording) in `mode`, among its last `tables` tables
    (None: all), with every pairing it needs (optimal, within radius and
    material groups)."""
    sp = spans(rec.recorded_periods, group, mode, tables)
    chain = Chain(sp, sequence(mode, len(sp), count, seed), {})
    groups = groups_of(rec.radius, rec.material)
    moves = set(chain.transitions()) | {(len(sp) - 1, 0)}
    if mode == "cycle":             # the whole cycle, whatever K: the map of one round
        moves |= {(a, a + 1) for a in range(len(sp) - 1)}
    for a, b in sorted(moves):
        if sp[b, 0] == sp[a, 1] and sp[a, 1] not in rec.seams:
            chain.pairing[a, b] = np.arange(rec.n)
        else:                       # (at a seam, from one replicate's end to the next's start)
            chain.pairing[a, b] = pair(rec.end_position(sp[a, 1]),
                                       rec.boundary_position(sp[b, 0]), groups)
    return chain
