"""The chains of one recording against its DEM ensemble, over many drums
(docs/trust.md, section 3), extrapolated in memory.

    /usr/bin/python3 evidence/trust_chains.py out/agitated out/damped ... [--seeds 6]

Each folder holds recording.h5 (the DEM, with reference periods) and
twin*.h5.  For each chain (the cycle of all recorded periods, the default;
random chains; random restarts played on in the recorded order to the end of
the recording, "blocks"; the last period alone) over the reference
periods' horizon: the times (s after t1) for the hot/cold gap and std(T) to
fall to 50, 25 and 10 % of their value at t1 (those the DEM reaches), their
bias in the DEM ensemble's standard deviations and in per cent (the mean
over the seeds of a random chain), and how many single seeds are within
two standard deviations on every time.  Then, over the folders: on how
many the chain (its seeds' mean) is within two standard deviations, how many
for one seed on average, and its mean absolute and signed error.

With --windows L [L ...]: also, for each L, the cycle of every disjoint
window of L consecutive recorded periods (cut from the recording's end),
each from the DEM's T(t1), with the error of their late decay (log std(T)
per period after the first 8) against the DEM ensemble's: the spread of
their errors across windows is the sampling error of L recorded periods,
measured.
"""
import argparse
import glob
import os

import numpy as np

from extrapolate.observables import fall_times, gap, hot_labels, spread
from extrapolate.cli import positive_int, seed_number
from extrapolate.files.recording import read_recording
from extrapolate.files.series import load_series
from extrapolate.files.table_store import scratch
from extrapolate.method import chain as chains
from extrapolate.method.pairing import pair
from trust_sampling import Replays, late_decay

FRACTIONS = (0.5, 0.25, 0.1)
MODES = ("cycle", "random", "blocks", "none")


def heating_times(t, T, hot, C):
    """The fall times (s) of the gap and of std(T) (observables.gap, spread;
    heat capacities C), 50/25/10 %."""
    g, d = fall_times(t, gap(T, hot), FRACTIONS), fall_times(t, spread(T, C), FRACTIONS)
    return np.array([g[f] for f in FRACTIONS] + [d[f] for f in FRACTIONS])


def sequences(mode, R, K, seeds):
    """The sequences of tables of `mode` (one, or one per seed)."""
    if mode == "none":                      # the last table, with the full recording's spans
        return [np.full(K, R - 1)]
    if mode == "cycle":
        return [chains.sequence("cycle", R, K)]
    return [chains.sequence(mode, R, K, s) for s in seeds]


def windows(R, L, K):
    """The sequences of the cycles of each disjoint window of L recorded
    periods [R - L (j + 1), R - L j), j = 0, 1, ..., over K periods."""
    return [R - L * (j + 1) + np.arange(K) % L for j in range(R // L)]


def extrapolate(rp, sequence):
    """(K + 1, N) K from the DEM's T(t1) along `sequence` of tables."""
    rec = rp.rec
    ch = chains.Chain(rp.spans, np.asarray(sequence, np.int64), {})
    for a, b in set(ch.transitions()) | {(len(rp.spans) - 1, 0)}:
        ch.pairing[a, b] = (np.arange(rec.n) if b == a + 1 else
                            pair(rec.boundary_position(a + 1), rec.boundary_position(b), rp.g))
    return rp.run(ch, rec.T1, rp.stores)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folders", nargs="+")
    p.add_argument("--seeds", type=positive_int, default=6, help="seeds of each random chain")
    p.add_argument("--first-seed", type=seed_number, default=1, help="the first of them (0: the default's)")
    p.add_argument("--windows", type=positive_int, nargs="*", default=(), metavar="L",
                   help="also the cycles of each disjoint window of L recorded periods")
    a = p.parse_args()
    seeds = range(a.first_seed, a.first_seed + a.seeds)
    summary = {m: [] for m in MODES}
    for folder in a.folders:
        path = os.path.join(folder, "recording.h5")
        files = [path] + sorted(f for f in glob.glob(os.path.join(folder, "twin*.h5"))
                                if not f.endswith(".partial.h5"))
        series = [load_series(f) for f in files]
        hot, t1 = hot_labels(series[0].temperature[0]), series[0].time[0]
        rec = read_recording(path)
        C = rec.heat_capacity
        dem = np.array([heating_times(s.time - t1, s.temperature, hot, C) for s in series])
        decay = np.array([late_decay(spread(s.temperature, C)) for s in series])
        mu, sd = dem.mean(0), dem.std(0, ddof=1)
        if any(L > rec.recorded_periods for L in a.windows):
            p.error(f"--windows: {path} holds {rec.recorded_periods} recorded periods")
        K = len(series[0].time) - 1
        t = rec.tau * np.arange(K + 1)
        print(f"{folder}: {rec.recorded_periods} recorded periods, the DEM and "
              f"{len(files) - 1} twins, {K} periods")
        print(f"{'':>16}" + "".join(f"{n:>8}" for n in ("gap50", "gap25", "gap10", "std50",
                                                          "std25", "std10")))
        print(f"{'DEM ensemble':>16}" + "".join(f"{v:8.2f}" for v in mu))
        print(f"{'its sd':>16}" + "".join(f"{v:8.2f}" for v in sd))
        with scratch() as file:
            rp = Replays(rec, file)
            for mode in MODES:
                runs = np.array([heating_times(t, extrapolate(rp, q), hot, C)
                                 for q in sequences(mode, rec.recorded_periods, K, seeds)])
                z_each = np.nanmax(np.abs((runs - mu) / sd), axis=1)
                x = runs.mean(0)
                z, pct = (x - mu) / sd, x / mu - 1
                ok = np.isfinite(z)
                summary[mode].append((np.abs(z[ok]).max() <= 2, np.mean(z_each <= 2),
                                      np.abs(pct[ok]).mean(), pct[ok].mean()))
                print(f"{'%s (%d)' % (mode, len(runs)):>16}" + "".join(f"{v:8.2f}" for v in x))
                print(f"{'in DEM sd':>16}" + "".join(f"{v:+8.1f}" for v in z)
                      + f"   single seeds within 2 sd: {int((z_each <= 2).sum())} of {len(runs)}")
                print(f"{'per cent':>16}" + "".join(f"{v:+8.0%}" for v in pct))
            if a.windows:
                print(f"late decay, log std(T) per period: DEM ensemble {decay.mean():+.4f} "
                      f"+- {decay.std(ddof=1):.4f} (sd); windows of L recorded periods, errors "
                      "in per cent: heating times as above, then the late decay")
            for L in a.windows:
                T = [extrapolate(rp, q) for q in windows(rec.recorded_periods, L, K)]
                runs = np.array([heating_times(t, x, hot, C) for x in T])
                pct = np.column_stack([runs / mu - 1, [late_decay(spread(x, C)) / decay.mean() - 1
                                                       for x in T]])
                inside = np.all((np.abs((runs - mu) / sd) <= 2) | ~np.isfinite(mu), axis=1)
                print(f"{'windows of %d' % L:>16}" + "".join(f"{v:+8.1%}" for v in pct.mean(0))
                      + f"   mean of {len(T)}; heating times within 2 sd: {int(inside.sum())}")
                if len(T) > 1:
                    print(f"{'their spread':>16}" + "".join(f"{v:8.1%}" for v in pct.std(0, ddof=1)))
    n = len(a.folders)
    print(f"over {n} folders:")
    for mode, rows in summary.items():
        r = np.array(rows, float)
        print(f"  {mode:>7}: within 2 sd on {int(r[:, 0].sum())} of {n} (one seed: "
              f"{r[:, 1].sum():.1f}), mean absolute error {r[:, 2].mean():.1%}, mean signed "
              f"error {r[:, 3].mean():+.1%}")


if __name__ == "__main__":
    main()
