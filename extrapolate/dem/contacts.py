"""Sphere-sphere contacts from positions, the way YADE's DEM sees them, and
the buffered samples of contacts stacked as rows.

With the drum's contact law (Hertz-Mindlin, ``Law2_ScGeom_MindlinPhys_Mindlin``
and its default ``neverErase = False``) and an interaction detection factor of
1, the real sphere-sphere interactions after YADE's InteractionLoop are
exactly the pairs that overlap, overlap = r_i + r_j - |x_j - x_i| >= 0:
checked over 3,000 steps of the demo drum (identical sets, overlaps within
2e-18 m), and checked again by the recorder on every flush.  Finding them
from positions is array work (compiled loops: the candidates on a grid
of cells, their distances each sample) and costs a fraction of reading
YADE's interactions one Python object at a time.
"""
from __future__ import annotations

import numpy as np

from ..method.jit import njit


class ContactFinder:
    """Overlapping pairs of spheres, step after step, with a Verlet list.

    Candidate pairs (centres closer than r_i + r_j + skin) are found on a
    grid of cells at least 2 max r + skin wide and kept until some sphere
    has moved more than skin / 2 since, so that no pair can have come into
    contact unseen; each call measures
    the candidates' distances again.

    Parameters
    ----------
    radius : (N,) float, m.
    skin : float, m, margin of the candidate list (default: a fifth of the
        largest radius).
    """

    def __init__(self, radius, skin=None):
        self.r = np.asarray(radius, float)
        if self.r.ndim != 1 or not (self.r > 0).all():
            raise ValueError("radius must be a 1-d array of positive radii (m)")
        self.skin = float(0.2 * self.r.max() if skin is None else skin)
        if not self.skin > 0:
            raise ValueError(f"skin must be > 0 m, got {self.skin}")
        self.x_built = None
        self.rebuilds = 0

    def _build(self, x):
        if not np.isfinite(x).all():
            raise ValueError("positions are not finite: no contacts can be found")
        self.i, self.j = _near_pairs(x, self.r, self.skin, 2 * self.r.max() + self.skin)
        self.rsum = self.r[self.i] + self.r[self.j]
        self.x_built = x.copy()
        self.rebuilds += 1

    def __call__(self, x):
        """Pairs in contact at positions x (N, 3), m: (i, j, overlap) with
        i < j, sorted by (i, j), overlap in m (>= 0)."""
        x = np.ascontiguousarray(x, float)
        if x.shape != (len(self.r), 3):
            raise ValueError(f"positions must be ({len(self.r)}, 3), got {x.shape}")
        if self.x_built is None or _moved_beyond(x, self.x_built, (self.skin / 2) ** 2):
            self._build(x)
        k, overlap = _touching(x, self.i, self.j, self.rsum)
        return self.i[k], self.j[k], overlap


@njit()
def _near_pairs(x, r, skin, reach):
    """The pairs i < j of centres x (N, 3) m (finite) no further apart than
    r_i + r_j + skin (m, the distance computed as numpy's norm does), sorted
    by (i, j): each sphere against those of its own and the 26 neighbouring
    cells of a grid at least `reach` m wide (reach >= 2 max r + skin), of at
    most 8 N + 64 cells (wider cells where the spheres are sparse)."""
    n = x.shape[0]
    lo, extent = np.empty(3), np.empty(3)
    for a in range(3):
        lo[a] = x[:, a].min()
        extent[a] = x[:, a].max() - lo[a]
    width = reach
    while (int(extent[0] / width) + 1) * (int(extent[1] / width) + 1) \
            * (int(extent[2] / width) + 1) > 8 * n + 64:
        width *= 1.5
    cells = np.empty(3, np.int64)
    for a in range(3):
        cells[a] = int(extent[a] / width) + 1
    at = np.empty((n, 3), np.int64)
    count = np.zeros(cells[0] * cells[1] * cells[2] + 1, np.int64)
    for p in range(n):
        for a in range(3):
            at[p, a] = min(int((x[p, a] - lo[a]) / width), cells[a] - 1)
        count[(at[p, 0] * cells[1] + at[p, 1]) * cells[2] + at[p, 2] + 1] += 1
    first = np.cumsum(count)                  # cell g holds members[first[g]:first[g + 1]]
    members, filled = np.empty(n, np.int64), first[:-1].copy()
    for p in range(n):
        g = (at[p, 0] * cells[1] + at[p, 1]) * cells[2] + at[p, 2]
        members[filled[g]] = p
        filled[g] += 1
    i, j = np.empty(16 * n + 16, np.int64), np.empty(16 * n + 16, np.int64)
    m = 0
    for p in range(n):
        start = m
        for gx in range(max(at[p, 0] - 1, 0), min(at[p, 0] + 2, cells[0])):
            for gy in range(max(at[p, 1] - 1, 0), min(at[p, 1] + 2, cells[1])):
                for gz in range(max(at[p, 2] - 1, 0), min(at[p, 2] + 2, cells[2])):
                    g = (gx * cells[1] + gy) * cells[2] + gz
                    for k in range(first[g], first[g + 1]):
                        q = members[k]
                        if q <= p:
                            continue
                        dx, dy, dz = x[q, 0] - x[p, 0], x[q, 1] - x[p, 1], x[q, 2] - x[p, 2]
                        if np.sqrt(dx * dx + dy * dy + dz * dz) <= r[p] + r[q] + skin:
                            if m == len(i):
                                i, j = np.concatenate((i, i)), np.concatenate((j, j))
                            i[m], j[m] = p, q
                            m += 1
        for a in range(start + 1, m):         # the few of sphere p in order: insertion sort
            q, b = j[a], a
            while b > start and j[b - 1] > q:
                j[b] = j[b - 1]
                b -= 1
            j[b] = q
    return i[:m], j[:m]


@njit()
def _moved_beyond(x, x_built, limit2):
    """Whether a centre of x (N, 3) m is further than sqrt(limit2) m from x_built's."""
    for p in range(x.shape[0]):
        dx, dy, dz = x[p, 0] - x_built[p, 0], x[p, 1] - x_built[p, 1], x[p, 2] - x_built[p, 2]
        if dx * dx + dy * dy + dz * dz > limit2:
            return True
    return False


@njit()
def _touching(x, i, j, rsum):
    """Of the candidate pairs (i, j), those whose spheres overlap at x (N, 3)
    m: their indices into i and j, and their overlaps rsum - |x_j - x_i| in
    m (>= 0), computed as numpy's norm computes it (to the bit)."""
    keep = np.empty(len(i), np.int64)
    overlap = np.empty(len(i))
    m = 0
    for k in range(len(i)):
        a, b = i[k], j[k]
        dx, dy, dz = x[b, 0] - x[a, 0], x[b, 1] - x[a, 1], x[b, 2] - x[a, 2]
        o = rsum[k] - np.sqrt(dx * dx + dy * dy + dz * dz)
        if o >= 0:
            keep[m], overlap[m] = k, o
            m += 1
    return keep[:m], overlap[:m]


def stacked(samples, first):
    """One tuple of equal-length arrays per sample, numbered from `first`,
    as rows: (sample index, *the arrays concatenated)."""
    counts = [len(s[0]) for s in samples]
    return (np.repeat(np.arange(first, first + len(samples)), counts),
            *(np.concatenate(c) for c in zip(*samples)))
