"""What the agitated drum's bias is not (docs/trust.md, section 2), from a
recording with R >= 2 recorded periods and its extrapolations.

    /usr/bin/python3 evidence/trust_mechanism.py out/agitated/recording.h5 \\
        out/agitated/ext-cycle.h5 out/agitated/twin1.h5

Printed: (1) the share of a large-scale passive scalar's variance lost per
period under the DEM's recorded trajectories and under the extrapolation's
motion (cycle, random, none); (2) a field of each recorded boundary moved
by the pairing onto the start of another recorded period and replayed
through it, against through its own next period; (3) the recorded
periods' contact capacity (sum of H dt); (4) the share of var(T) carried by
the z layers and by x, y and radius quartiles in the other files given.
"""
import os
import sys

import numpy as np

from extrapolate.method import chain as chains, motion
from extrapolate.analysis import cross_validation, estimators
from extrapolate.files.series import load_series
from extrapolate.files.recording import read_recording
from extrapolate.files.table_store import scratch


def large_scale_kept(s, x):
    """Share of var(s) a quadratic of the positions x (N, 3) in the x-y plane explains."""
    u = (x - x.mean(0)) / x.std(0)
    A = np.column_stack([np.ones(len(x)), u[:, 0], u[:, 1], u[:, 0] ** 2, u[:, 0] * u[:, 1],
                         u[:, 1] ** 2])
    r = s - A @ np.linalg.lstsq(A, s, rcond=None)[0]
    v = s - s.mean()
    return 1 - (r @ r) / (v @ v)


def scalar_loss(positions):
    """Mean log of the large-scale share kept over one period, over the
    scalars x, y, x^2, xy, y^2 of each start."""
    out = []
    for a, b in zip(positions[:-1], positions[1:]):
        u = (a - a.mean(0)) / a.std(0)
        for s in (u[:, 0], u[:, 1], u[:, 0] ** 2, u[:, 0] * u[:, 1], u[:, 1] ** 2):
            out.append(np.log(large_scale_kept(s, b)))
    return np.mean(out), np.std(out) / np.sqrt(len(out))


def chain_positions(rec, mode, K=60):
    ch = chains.build(rec, mode, K, 0)
    ends = [rec.boundary_position(e) for _, e in ch.spans]
    p, a, xs = np.arange(rec.n), len(ch.spans) - 1, [rec.x1]
    for b in ch.sequence.tolist():
        p = p[ch.pairing[a, b]]
        xs.append(motion.place(ends[b], p))
        a = b
    return xs


def main(path, others):
    rec = read_recording(path)
    R = rec.recorded_periods
    dem = scalar_loss([rec.boundary_position(r) for r in range(R + 1)])
    print(f"(1) log large-scale share kept per period: DEM {dem[0]:+.4f} +- {dem[1]:.4f}")
    for mode in ("cycle", "random", "none"):
        e = scalar_loss(chain_positions(rec, mode))
        print(f"    {mode:>6}: {e[0]:+.4f} +- {e[1]:.4f} (ratio {e[0] / dem[0]:.3f})")
    with scratch() as file:
        tables = cross_validation.PeriodTables(rec, file)
        C = rec.heat_capacity
        own, moved = [], []
        for r in range(R):
            T = rec.boundary_temperature(r)
            own.append(estimators.log_decay(T, rec.boundary_temperature(r + 1), C))
            moved.append([tables.through(rec.boundary_position(r), T, q) for q in range(R)
                          if q != r])
        b = estimators.bias(moved, own)
        print(f"(2) a window field moved onto another period: decay {b.bias:+.1%} +- "
              f"{b.error:.1%} against its own next period ({R * (R - 1)} pairs)")
    dt = rec.sample_every * rec.dt
    cap = []
    for r in range(R):
        a, b = rec.period_samples(r)
        cap.append(rec.contacts(int(rec.offsets[a]), int(rec.offsets[b]))[3].sum() * dt)
    print("(3) contact capacity per period (J/K): " + " ".join(f"{c:.2f}" for c in cap))
    length = float(np.max(rec.x0[:, 2]) + rec.radius.max())
    for p in others:
        s = load_series(p)
        row = []
        for k in (10, 20, 30):
            if k >= len(s.time):
                continue
            x, T = s.position[k], s.temperature[k] - s.temperature[k].mean()

            def share(label):
                v = np.unique(label)
                m = np.array([T[label == u].mean() for u in v])
                n = np.array([(label == u).sum() for u in v])
                return n @ m ** 2 / (T @ T)
            q = lambda c: np.digitize(c, np.quantile(c, [0.25, 0.5, 0.75]))  # noqa: E731
            row.append(f"k {k}: layer {share(np.digitize(x[:, 2], [length / 3, 2 * length / 3])):.2f}"
                       f" x {share(q(x[:, 0])):.2f} y {share(q(x[:, 1])):.2f}"
                       f" r {share(q(np.hypot(x[:, 0], x[:, 1]))):.2f}")
        print(f"(4) {os.path.basename(p)}: share of var(T): " + "; ".join(row))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
