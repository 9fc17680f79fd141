"""Observables of a bed's heating that the flow's chaos does not scramble.

Functions of arrays: temperatures T (N,) in K, positions x (N, 3) in m,
the initially hot particles (N,) bool, times in s.  Two DEM runs that
differ by 1e-7 m part ways particle by particle, but not in these: the hot
and cold group means and their gap, the bed's temperature spread, how well
the initial labels are mixed, and when the gap and the spread fall to given
fractions of their start.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def hot_labels(T0):
    """(N,) bool: the initially hot particles, above the middle of T(t0)'s
    range (K)."""
    T0 = np.asarray(T0)
    return T0 > 0.5 * (T0.max() + T0.min())


def has_spread(T):
    """Whether the temperatures T (K) are not all one (to 1e-12 of the
    largest): a spread to decay."""
    return bool(np.ptp(T) > 1e-12 * np.max(T))


def bed_mean(T, C):
    """The bed's mean temperature (K): T (..., N) K weighted by the heat
    capacities C (N,) J/K, the temperature its heat would have spread
    evenly; (...,)."""
    C = np.asarray(C, float)
    return np.asarray(T, float) @ C / C.sum()


def spread(T, C):
    """The bed's temperature spread (K), the one definition every answer
    times: std(T) weighted by the heat capacities C (N,) J/K (each particle
    counts as the heat it holds; a bed of one size and material: np.std(T),
    to round-off).  T (..., N) K; a float for one bed, else (...,)."""
    C = np.asarray(C, float)
    T = np.asarray(T, float)
    m = np.asarray(bed_mean(T, C))[..., None]
    out = np.sqrt(((T - m) ** 2) @ C / C.sum())
    return float(out) if out.ndim == 0 else out


def group_means(T, hot):
    """(hot, cold): the mean temperatures (K) of the initially hot and cold
    particles (`hot`, (N,) bool), particles counted alike (the paper's group
    means); T (..., N) K, floats for one bed."""
    T = np.asarray(T, float)
    h, c = T[..., hot].mean(-1), T[..., ~hot].mean(-1)
    return (float(h), float(c)) if T.ndim == 1 else (h, c)


def gap(T, hot):
    """The hot-cold gap (K): |hot mean - cold mean| of :func:`group_means`."""
    h, c = group_means(T, hot)
    return np.abs(np.subtract(h, c)) if np.ndim(h) else abs(h - c)


def lacey(x, hot, seeds):
    """Lacey's mixing index of the labels `hot` over the Voronoi cells of
    `seeds` ((M, 3) m, or their cKDTree): (s0^2 - s^2) / (s0^2 - sr^2), with s^2 the
    particle-weighted variance of the hot fraction over the cells, s0^2 =
    p (1 - p) that of a fully segregated bed and sr^2 = p (1 - p) / n that
    of a random one (n: mean particles per occupied cell).  0: segregated,
    about 1: randomly mixed."""
    tree = seeds if isinstance(seeds, cKDTree) else cKDTree(seeds)
    cell = tree.query(x)[1]
    count = np.bincount(cell, minlength=tree.n)
    used = count > 0
    frac = np.bincount(cell, weights=hot.astype(float), minlength=tree.n)[used] / count[used]
    p = hot.mean()
    w = count[used] / count.sum()
    s2 = float(w @ (frac - p) ** 2)
    s0 = p * (1 - p)
    sr = s0 / count[used].mean()
    return (s0 - s2) / (s0 - sr)


#: the fractions of its value at t1 whose fall times `compare` reports, of
#: the hot-cold gap and of std(T)
FALL_FRACTIONS = (0.75, 0.5, 0.25, 0.1)
#: the fractions whose times the answers carry with their interval (run,
#: plot, compare's interval, check)
TIMED_FRACTIONS = (0.5, 0.25, 0.1)
#: the fractions accuracy is judged on against the DEM and its twins, and
#: whose times size a recording (check's cost): the 10 % time of the gap is
#: noise once the labels have mixed
JUDGED_FRACTIONS = (0.5, 0.25)
#: the fractions of the way to the wall whose times a heated bed reports
REACH_FRACTIONS = (0.5, 0.9)


def fall_times(t, values, fractions=FALL_FRACTIONS):
    """{fraction: the first time (s) at which `values` (a decaying
    observable at times t) falls to fraction x values[0]}, interpolated
    linearly between the two boundaries around it; NaN if it never does."""
    t, v = np.asarray(t, float), np.asarray(values, float)
    out = {}
    for f in fractions:
        level = f * v[0]
        below = np.flatnonzero(v <= level)
        if not len(below):
            out[f] = float("nan")
            continue
        k = int(below[0])
        if k == 0:
            out[f] = float(t[0])
            continue
        a, b = v[k - 1], v[k]
        out[f] = float(t[k - 1] + (t[k] - t[k - 1]) * (a - level) / (a - b))
    return out


def reach_times(t, mean, wall, fractions):
    """{f: the first time (s) the bed's mean temperature `mean` (K, at times
    t) has covered the fraction f of the way from its first value to the
    wall's temperature `wall` (K)}: :func:`fall_times` of its distance to
    the wall, to 1 - f of the first (the heating times of a heated bed,
    one definition for the reports and the interval); NaN if not by the
    series' end."""
    distance = np.abs(wall - np.asarray(mean, float))
    down = fall_times(t, distance, [1 - f for f in fractions])
    return {f: down[1 - f] for f in fractions}


def decay_per_period(values, last=0.5):
    """The ratio by which a decaying observable (std(T), say, one value per
    period boundary) shrinks per period over the `last` fraction of the
    boundaries: the geometric mean of values[k + 1] / values[k] there, the
    slowest mode's eigenvalue once the others have died out.  NaN with
    fewer than three boundaries or a non-positive value."""
    v = np.asarray(values, float)
    if len(v) < 3 or np.any(v <= 0):
        return float("nan")
    tail = v[-max(2, int(round(last * len(v)))):]
    return float(np.exp(np.mean(np.diff(np.log(tail)))))


def second_eigenvalue(period, n):
    """|lambda_2| of a linear period map on n particles: `period(T)` (n,) ->
    (n,) is applied to the n unit vectors to form its matrix (n replays: for
    small beds).  The map keeps a uniform field uniform (lambda_1 = 1);
    lambda_2 is the per-period factor of its slowest decaying mode."""
    columns = []
    for j in range(n):
        e = np.zeros(n)
        e[j] = 1.0
        columns.append(period(e))
    modulus = np.sort(np.abs(np.linalg.eigvals(np.column_stack(columns))))[::-1]
    return float(modulus[1])


def cycles(f):
    """Cycle lengths (descending) of the permutation f (N,) int: the
    pairing applied period after period moves the particles along these
    cycles only."""
    f = np.asarray(f)
    seen = np.zeros(len(f), bool)
    out = []
    for start in range(len(f)):
        if seen[start]:
            continue
        n, j = 0, start
        while not seen[j]:
            seen[j] = True
            j = f[j]
            n += 1
        out.append(n)
    return sorted(out, reverse=True)


def bounds(runs, axis=None):
    """(lo, hi): the least and greatest of `runs` (the values of the DEM and
    its twins: the envelope an extrapolation should lie in), along axis."""
    runs = np.asarray(runs, float)
    return np.min(runs, axis=axis), np.max(runs, axis=axis)


def inside(x, runs, axis=None):
    """Whether x lies within :func:`bounds` (runs), bounds included."""
    lo, hi = bounds(runs, axis)
    return (lo <= x) & (x <= hi)


def size_labels(radius):
    """(N,) int: the index of each particle's radius among the distinct
    radii (m), smallest first: its size class."""
    return np.unique(radius, return_inverse=True)[1]


def class_means(T, labels):
    """[mean T (K) of each size class], classes as :func:`size_labels`."""
    return [float(T[labels == k].mean()) for k in range(labels.max() + 1)]


def segregation(x, labels):
    """[per size class: the mean distance of its particles from the bed's
    centroid in the drum's cross-section (x, y; m), over that of the whole
    bed]: 1 for every class of a mixed bed; below 1 for a class gathered in
    the core (radial segregation), above 1 for one at the periphery."""
    xy = x[:, :2] - x[:, :2].mean(axis=0)
    d = np.hypot(xy[:, 0], xy[:, 1])
    return [float(d[labels == k].mean() / d.mean()) for k in range(labels.max() + 1)]
