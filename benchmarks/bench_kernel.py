"""Benchmark (not a test): what one table row costs the replay kernel, against
the number of particles, with the table in memory.

    /usr/bin/python3 benchmarks/bench_kernel.py [--sizes 10000 80000 400000] [--rows 40000000]

For each bed size N: N particles in a box, pairs of neighbours (about 35
per particle), `--rows` rows drawn from those pairs in random order (as a
period's rows come: each slot has contacts all over the bed), replayed by
the `exact`/`paper` kernel (prepared weights, temperatures by place).  The
particles are numbered three ways: at random, along a Morton curve and
along x, to show whether a numbering that keeps neighbours close in memory
would help.  Prints the best of three passes in ns per row.
"""
import argparse
import time

import numpy as np
from scipy.spatial import cKDTree

from extrapolate.method.replay import pairwise_updates


def morton_order(x, bits=10):
    """Particles sorted along a Morton (Z-order) curve of their positions."""
    q = ((x - x.min(0)) / np.ptp(x, 0).max() * (2**bits - 1)).astype(np.uint64)
    key = np.zeros(len(x), np.uint64)
    for b in range(bits):
        for d in range(3):
            key |= ((q[:, d] >> np.uint64(b)) & np.uint64(1)) << np.uint64(3 * b + d)
    return np.argsort(key, kind="stable")


def ns_per_row(T, i, j, alpha, beta, passes=3):
    pairwise_updates(T, i[:10], j[:10], alpha[:10], beta[:10], -1)      # compiled before timing
    best = np.inf
    for _ in range(passes):
        t = time.perf_counter()
        pairwise_updates(T, i, j, alpha, beta, -1)
        best = min(best, time.perf_counter() - t)
    return 1e9 * best / len(i)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[10000, 80000, 400000])
    ap.add_argument("--rows", type=int, default=40_000_000)
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    alpha = np.full(a.rows, 1e-3)
    beta = alpha.copy()
    print(f"{'N':>8} {'T array':>8} {'random ns/row':>14} {'Morton ns/row':>14} {'along x ns/row':>15}")
    for n in a.sizes:
        x = rng.random((n, 3)) * [4, 1, 1]
        pairs = cKDTree(x).query_pairs(2.6 * (4 / n) ** (1 / 3), output_type="ndarray")
        rows = pairs[rng.integers(0, len(pairs), a.rows)]
        T = rng.random(n)
        out = []
        for order in (rng.permutation(n), morton_order(x), np.argsort(x[:, 0])):
            label = np.empty(n, np.int64)
            label[order] = np.arange(n)
            out.append(ns_per_row(T, label[rows[:, 0]].astype(np.int32),
                                  label[rows[:, 1]].astype(np.int32), alpha, beta))
        print(f"{n:>8} {8 * n / 2**20:>6.1f}MB {out[0]:>14.2f} {out[1]:>14.2f} {out[2]:>15.2f}",
              flush=True)


if __name__ == "__main__":
    main()
