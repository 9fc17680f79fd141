"""Pairing f_ext: the bijection that minimises the summed distance (Eq. 6).

``pair(x_t1, x_t0)`` returns ``f`` with ``f[j] = i``: particle i, where it is
at t1, takes the place particle j had at t0, and from then on plays j's
recorded role.  Over all bijections, sum_j |x_t1[f[j]] - x_t0[j]| is minimal.

The optimum is exact, not approximate, and found on a sparse graph:

1. candidate edges: each place's k nearest particles (k-d tree);
2. a min-cost perfect matching on them by successive shortest augmenting
   paths (numba: scipy's ``min_weight_full_bipartite_matching`` is 10-100
   times slower on these graphs and can loop forever on infeasible ones,
   scipy issue 17269); k is doubled until a perfect matching exists;
3. a certificate of global optimality from LP duality: potentials u (places)
   and v (particles) with u_j + v_i = c_ji on the matching and
   u_j + v_i <= c_ji on candidate edges come from one shortest-path solve on
   the matching's exchange graph; any edge outside the graph that violates
   u_j + v_i <= c_ji must be shorter than u_j + max(v), so a ball query finds
   every such edge.  Violators are added to the graph and the matching solved
   again; when there are none, the matching is optimal over all N! bijections.
"""
from __future__ import annotations

from .jit import njit
import numpy as np
from scipy.spatial import cKDTree


@njit()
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


@njit()
def _heap_push(hd, hc, size, d, c):
    k = size
    hd[k] = d
    hc[k] = c
    while k > 0:
        p = (k - 1) // 2
        if hd[p] <= hd[k]:
            break
        hd[p], hd[k] = hd[k], hd[p]
        hc[p], hc[k] = hc[k], hc[p]
        k = p
    return size + 1


@njit()
def _heap_pop(hd, hc, size):
    d, c = hd[0], hc[0]
    size -= 1
    hd[0], hc[0] = hd[size], hc[size]
    k = 0
    while True:
        a, b, m = 2 * k + 1, 2 * k + 2, k
        if a < size and hd[a] < hd[m]:
            m = a
        if b < size and hd[b] < hd[m]:
            m = b
        if m == k:
            break
        hd[m], hd[k] = hd[k], hd[m]
        hc[m], hc[k] = hc[k], hc[m]
        k = m
    return d, c, size


@njit()
def _shortest_augmenting_paths(n, indptr, cols, cost, v):
    """Min-cost perfect matching on a sparse bipartite graph (rows in CSR),
    by successive shortest augmenting paths (Dijkstra on reduced costs, as in
    Jonker & Volgenant), after column and row reductions and a greedy start.
    v : (n,) column potentials to start from (the column minima).
    Returns col_of_row, or an array starting with -1 if no perfect matching."""
    inf = np.inf
    u = np.zeros(n)
    col_of = -np.ones(n, np.int64)
    row_of = -np.ones(n, np.int64)
    for j in range(n):                   # v: column reduction; u: row reduction on top
        best, bi = inf, -1
        for e in range(indptr[j], indptr[j + 1]):
            if cost[e] - v[cols[e]] < best:
                best, bi = cost[e] - v[cols[e]], cols[e]
        u[j] = best
        if bi >= 0 and row_of[bi] < 0:
            row_of[bi] = j
            col_of[j] = bi
    dist = np.full(n, inf)
    pred = -np.ones(n, np.int64)
    done = np.zeros(n, np.bool_)
    touched = np.empty(n, np.int64)
    hd = np.empty(len(cost) + n)
    hc = np.empty(len(cost) + n, np.int64)
    for s in range(n):
        if col_of[s] >= 0:
            continue
        nt, size = 0, 0
        r, d = s, 0.0                    # grow the tree from row s
        sink, D = -1, 0.0
        while True:
            for e in range(indptr[r], indptr[r + 1]):     # relax row r's edges
                i2 = cols[e]
                if done[i2]:
                    continue
                nd = d + cost[e] - u[r] - v[i2]
                if nd < dist[i2]:
                    if dist[i2] == inf:
                        touched[nt] = i2
                        nt += 1
                    dist[i2] = nd
                    pred[i2] = r
                    size = _heap_push(hd, hc, size, nd, i2)
            i = -1
            while size > 0:                                # closest column not yet done
                d, c, size = _heap_pop(hd, hc, size)
                if not done[c] and d <= dist[c]:
                    i = c
                    break
            if i < 0:
                break
            done[i] = True
            if row_of[i] < 0:
                sink, D = i, d
                break
            r = row_of[i]
        if sink < 0:
            col_of[0] = -1
            return col_of
        # potentials: Johnson's reweighting by the distances, capped at D
        for k in range(nt):
            i = touched[k]
            if done[i] and i != sink and dist[i] < D:
                delta = D - dist[i]
                v[i] -= delta
                u[row_of[i]] += delta
        u[s] += D
        i = sink
        while True:                      # augment along the path
            r = pred[i]
            prev = col_of[r]
            col_of[r] = i
            row_of[i] = r
            if r == s:
                break
            i = prev
        for k in range(nt):
            i = touched[k]
            dist[i] = inf
            done[i] = False
            pred[i] = -1
    return col_of


def _solve(rows, cols, cost, n):
    """Min-weight full matching on the edge list; returns col_of_row or None."""
    order = np.lexsort((cols, rows))
    indptr = np.searchsorted(rows[order], np.arange(n + 1))
    v = np.full(n, np.inf)
    np.minimum.at(v, cols, cost)
    out = _shortest_augmenting_paths(n, indptr, cols[order].astype(np.int64),
                                     cost[order].astype(np.float64), v)
    return None if out[0] < 0 else out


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
