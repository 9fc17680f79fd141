"""Sphere-sphere contacts from positions, the way YADE's DEM sees them, and
the buffered samples of contacts stacked as rows.

With the drum's contact law (Hertz-Mindlin, ``Law2_ScGeom_MindlinPhys_Mindlin``
and its default ``neverErase = False``) and an interaction detection factor of
1, the real sphere-sphere interactions after YADE's InteractionLoop are
exactly the pairs that overlap, overlap = r_i + r_j - |x_j - x_i| >= 0:
checked over 3,000 steps of the demo drum (identical sets, overlaps within
2e-18 m), and checked again by the recorder on every flush.  Finding them
from positions is array work (the k-d tree's candidates, then two
compiled loops a sample) and costs a fraction of reading YADE's
interactions one Python object at a time.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..method.jit import njit


class ContactFinder:
    """Overlapping pairs of spheres, step after step, with a Verlet list.

    Candidate pairs (centres closer than r_i + r_j + skin) are found by a
    k-d tree and kept until some sphere has moved more than skin / 2 since,
    so that no pair can have come into contact unseen; each call measures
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
        reach = 2 * self.r.max() + self.skin
        p = cKDTree(x).query_pairs(reach, output_type="ndarray")
        i, j = p[:, 0], p[:, 1]
        near = np.linalg.norm(x[j] - x[i], axis=1) <= self.r[i] + self.r[j] + self.skin
        order = np.lexsort((j[near], i[near]))
        self.i, self.j = i[near][order], j[near][order]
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
