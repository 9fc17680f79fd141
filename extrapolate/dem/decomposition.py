"""Which MPI rank holds a sphere, and which rank writes a contact (pure numpy).

Under YADE's MPI (:mod:`.subdomains`) rank 0 keeps the walls and ranks
1..K-1 a slab of the spheres each; a contact between spheres of two slabs
is seen by both workers and written by one: the lower-numbered.
"""
from __future__ import annotations

import numpy as np


def slabs(x, workers, axis=2):
    """Subdomain (1..workers) of each sphere at x (N, 3) m: `workers` slabs
    along `axis`, in order of the coordinate, holding as many spheres each
    (to one)."""
    x = np.asarray(x, float)
    if int(workers) != workers or workers < 1 or workers > len(x):
        raise ValueError(f"workers must be a whole number in [1, {len(x)}], got {workers!r}")
    order = np.argsort(x[:, axis], kind="stable")
    sub = np.empty(len(x), int)
    sub[order] = 1 + np.arange(len(x)) * int(workers) // len(x)
    return sub


def owned(sub, i, j, rank):
    """(C,) bool: which contacts (i, j) (particle indices) rank `rank` writes,
    given each sphere's subdomain `sub` (N,): those whose lower subdomain is
    `rank`, so that each contact is written by exactly one rank."""
    return np.minimum(sub[i], sub[j]) == rank
