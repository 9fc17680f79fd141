"""Pairing f_ext: the bijection that minimises the summed distance (Eq. 6).

``pair(x_t1, x_t0)`` returns ``f`` with ``f[j] = i``: particle i, where it is
at t1, takes the place particle j had at t0, and from then on plays j's
recorded role.  Over all bijections, sum_j |x_t1[f[j]] - x_t0[j]| is minimal.

The optimum is exact, not approximate, and found on a sparse graph:

1. candidate edges: each place's k nearest particles (k-d tree);
2. ``scipy.sparse.csgraph.min_weight_full_bipartite_matching`` on them; k is
   doubled until a full matching exists;
3. a certificate of global optimality from LP duality: potentials u (places)
   and v (particles) with u_j + v_i = c_ji on the matching and
   u_j + v_i <= c_ji on candidate edges come from one shortest-path solve on
   the matching's exchange graph; any edge outside the graph that violates
   u_j + v_i <= c_ji must be shorter than u_j + max(v), so a ball query finds
   every such edge.  Violators are added to the graph and the matching solved
   again; when there are none, the matching is optimal over all N! bijections.
"""
from __future__ import annotations

import numba
import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching, min_weight_full_bipartite_matching
from scipy.spatial import cKDTree


@numba.njit(cache=True)
def _shortest_from_all(n, indptr, target, weight):
    """Bellman-Ford with a FIFO queue (SPFA) from a virtual source joined to
    every node by a zero edge.  Returns d (n,) <= 0, or raises on a negative
    cycle (which would mean the matching is not optimal on its graph)."""
    d = np.zeros(n)
    queue = np.arange(n)
    inq = np.ones(n, np.bool_)
    count = np.zeros(n, np.int64)
    head, size = 0, n
    while size > 0:
        s = queue[head]
        head = (head + 1) % n
        size -= 1
        inq[s] = False
        for e in range(indptr[s], indptr[s + 1]):
            t = target[e]
            nd = d[s] + weight[e]
            if nd < d[t] - 1e-15 * (1.0 + abs(nd)):
                d[t] = nd
                if not inq[t]:
                    count[t] += 1
                    if count[t] > n:
                        raise ValueError("negative cycle")
                    queue[(head + size) % n] = t
                    size += 1
                    inq[t] = True
    return d


def _check(x, name):
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise ValueError(f"{name} must have shape (N, 3), got {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} holds NaN or inf")
    return x


def _solve(rows, cols, cost, n):
    """Min-weight full matching on the edge list; returns col_of_row or None."""
    # every full matching has n edges, so a constant shift keeps the optimum
    # and keeps zero-length edges from vanishing from the sparse matrix; a
    # small one: nearly uniform costs make the solver crawl (measured 100x)
    shift = 1e-3 * cost.mean() if cost.mean() > 0 else 1.0
    g = csr_matrix((cost + shift, (rows, cols)), shape=(n, n))
    # scipy < 1.11 can loop forever on an infeasible graph (scipy issue
    # 17269): test feasibility with Hopcroft-Karp first
    if np.any(maximum_bipartite_matching(g, perm_type="column") < 0):
        return None
    try:
        r, c = min_weight_full_bipartite_matching(g)
    except ValueError:
        return None
    out = np.empty(n, np.int64)
    out[r] = c
    return out


def _pair_group(a, b, k=8, tol=1e-12):
    """Exact optimal bijection for one group: f[j] = i minimising
    sum_j |a[f[j]] - b[j]|; a = particles at t1 (N,3), b = places at t0."""
    n = len(a)
    if n == 1:
        return np.zeros(1, np.int64)
    tree, tree_b = cKDTree(a), cKDTree(b)
    k = min(k, n)
    while True:
        # each place's k nearest particles, and each particle's k nearest
        # places, so that no particle is left without a candidate
        dist, idx = tree.query(b, k=k)
        dist, idx = dist.reshape(n, -1), idx.reshape(n, -1)
        back = tree_b.query(a, k=k)[1].reshape(n, -1)
        key = np.unique(np.concatenate([np.repeat(np.arange(n), k) * n + idx.ravel(),
                                        back.ravel() * n + np.repeat(np.arange(n), k)]))
        rows, cols = key // n, key % n
        cost = np.linalg.norm(a[cols] - b[rows], axis=1)
        col_of = _solve(rows, cols, cost, n)
        if col_of is not None or k == n:
            break
        k = min(2 * k, n)
    reach = dist[:, -1]          # every particle off place j's list is at least this far
    scale = tol * (1.0 + np.ptp(np.vstack([a, b]), axis=0).max())
    for _ in range(100):
        row_of = np.empty(n, np.int64)
        row_of[col_of] = np.arange(n)
        matched = np.linalg.norm(a[col_of] - b, axis=1)
        # exchange graph: place j -> place row_of[i] for a candidate edge (j, i)
        other = row_of[cols]
        w = cost - matched[other]
        keep = other != rows
        order = np.argsort(rows[keep], kind="stable")
        src, dst, w = rows[keep][order], other[keep][order], w[keep][order]
        indptr = np.searchsorted(src, np.arange(n + 1))
        d = _shortest_from_all(n, indptr, dst, w)
        u = -d
        v = matched[row_of] - u[row_of]        # potential of particle i
        vmax = v.max()
        doubt = np.flatnonzero(u + vmax > reach + scale)
        add_r, add_c = [], []
        for j, near in zip(doubt, tree.query_ball_point(b[doubt], u[doubt] + vmax + scale)):
            near = np.asarray(near, np.int64)
            c = np.linalg.norm(a[near] - b[j], axis=1)
            bad = near[c < u[j] + v[near] - scale]
            if len(bad):
                add_r.append(np.full(len(bad), j))
                add_c.append(bad)
        if not add_r:
            return col_of
        rows = np.concatenate([rows] + add_r)
        cols = np.concatenate([cols] + add_c)
        key = np.unique(rows * n + cols)
        rows, cols = key // n, key % n
        cost = np.linalg.norm(a[cols] - b[rows], axis=1)
        col_of = _solve(rows, cols, cost, n)
    raise RuntimeError("pairing: optimality certificate did not converge")


def pair(x_t1, x_t0, groups=None, k=8):
    """Optimal pairing f_ext between the particles at t1 and the places at t0.

    Parameters
    ----------
    x_t1 : (N, 3) float, m, positions at the end of the recorded period.
    x_t0 : (N, 3) float, m, positions at its start (row p = particle p).
    groups : (N,) int or None; particles are paired only within a group
        (same size and material, see :func:`groups_of`).
    k : initial number of candidate neighbours per place.

    Returns
    -------
    f : (N,) int64, a permutation: f[j] = i means particle i at t1 takes the
        place that particle j had at t0.
    """
    a, b = _check(x_t1, "x_t1"), _check(x_t0, "x_t0")
    if a.shape != b.shape:
        raise ValueError(f"x_t1 {a.shape} and x_t0 {b.shape} differ in shape")
    n = len(a)
    groups = np.zeros(n, np.int64) if groups is None else np.asarray(groups)
    if groups.shape != (n,):
        raise ValueError(f"groups must have shape ({n},), got {groups.shape}")
    f = np.empty(n, np.int64)
    for g in np.unique(groups):
        idx = np.flatnonzero(groups == g)
        f[idx] = idx[_pair_group(a[idx], b[idx], k=k)]
    return f


def groups_of(radius, material):
    """Group label per particle: equal radius (m) and material id."""
    keys = np.column_stack([np.asarray(radius, float), np.asarray(material, float)])
    return np.unique(keys, axis=0, return_inverse=True)[1].ravel()


def cost(f, x_t1, x_t0):
    """Summed distance (m) of a pairing f (f[j] = i)."""
    return float(np.linalg.norm(np.asarray(x_t1)[f] - np.asarray(x_t0), axis=1).sum())
