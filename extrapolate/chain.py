"""Chaining recorded periods: which table each extrapolated period replays.

A recording of R consecutive periods (scene key ``time.recorded_periods``)
gives R collision tables, one per recorded period r (its contacts in
[t0 + r tau, t0 + (r + 1) tau]).  An extrapolation replays L of them
(``recorded``, the recorded period of each table) in an order
(``sequence``), moving from the end of the table a just replayed to the start
of the next one b by an optimal pairing of the positions there.  Where b is
the period the DEM itself recorded after a, the pairing is the identity:
the chain goes on as the DEM went on.

Modes:

- ``none``: the last recorded period alone, repeated (its own pairing, from
  its end at t1 to its start): one map, applied every period, as with R = 1;
- ``cycle``: the R periods in their recorded order, again and again: the
  one map of the whole recording, seen at every tau;
- ``random``: each period a table drawn at random (seeded), so that the
  particles are not moved along the cycles of one permutation only.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from .pairing import groups_of, pair

MODES = ("random", "cycle", "none")


@dataclasses.dataclass
class Chain:
    """recorded : (L,) int, the recorded period of each table.
    sequence : (K,) int, the table (0..L-1) replayed in period k = 1..K.
    pairing : {(a, b): (N,) int}, from the end of table a to the start of
        table b (f[j] = i: the particle at place i takes place j); present
        for every transition of the sequence, and for (L - 1, 0).
    The extrapolation starts at t1, the end of table L - 1."""
    recorded: np.ndarray
    sequence: np.ndarray
    pairing: dict

    @classmethod
    def single(cls, f_ext, count):
        """One table, repeated `count` times with the pairing f_ext."""
        return cls(np.array([0]), np.zeros(count, np.int64), {(0, 0): np.asarray(f_ext)})

    @property
    def first_map(self):
        """The pairing from the end of the last table to the start of the
        first: with one table, the map applied every period."""
        return self.pairing[len(self.recorded) - 1, 0]

    def transitions(self):
        """(a, b) of each period k = 1..K."""
        prev = np.concatenate([[len(self.recorded) - 1], self.sequence[:-1]])
        return list(zip(prev.tolist(), self.sequence.tolist()))


def mode_for(asked, recorded_periods):
    """The chain mode: `asked`, or for "auto" random with R >= 2, none with R = 1."""
    if asked == "auto":
        return "random" if recorded_periods >= 2 else "none"
    if asked not in MODES:
        raise ValueError(f"unknown chain {asked!r}; known: auto, {', '.join(MODES)}")
    return asked


def sequence(mode, tables, count, seed=0):
    """(count,) int: the table of each period k = 1..count among `tables`."""
    if mode == "random":
        return np.random.default_rng(seed).integers(tables, size=count)
    if mode == "cycle":
        return np.arange(count) % tables
    return np.zeros(count, np.int64)


def build(rec, mode, count, seed=0):
    """The Chain of `count` periods over the recording `rec` (a
    Recording) in `mode`, with every pairing it needs (optimal, within
    radius and material groups)."""
    R = rec.recorded_periods
    recorded = np.arange(R) if mode != "none" else np.array([R - 1])
    chain = Chain(recorded, sequence(mode, len(recorded), count, seed), {})
    groups = groups_of(rec.radius, rec.material)
    for a, b in sorted(set(chain.transitions()) | {(len(recorded) - 1, 0)}):
        if recorded[b] == recorded[a] + 1:
            chain.pairing[a, b] = np.arange(rec.n)
        else:
            chain.pairing[a, b] = pair(rec.boundary_position(recorded[a] + 1),
                                       rec.boundary_position(recorded[b]), groups)
    return chain
