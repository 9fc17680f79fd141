"""The evidence of docs/trust.md, from one folder of DEM runs and extrapolations.

    /usr/bin/python3 evidence/trust_evidence.py out/agitated \\
        --extrapolations 'random=seeds/random-*.h5' 'cycle=extrapolation-cycle.h5'

The folder holds recording.h5 (the DEM, with reference periods) and
twin*.h5 (its twins perturbed at t1).  Printed: the times (s after t1) the
hot/cold gap and std(T) take to fall to 50, 25 and 10 % of their value at
t1, for the DEM ensemble (the DEM and its twins: mean and standard
deviation) and each group of extrapolations (mean, and its bias in DEM
standard deviations and in per cent); the decay of log std(T) per period;
and `extrapolate check` on the DEM and on each twin.
"""
import argparse
import glob
import os

import numpy as np

from extrapolate.analysis import trust
from extrapolate.files.recording import read_recording
from extrapolate.files.series import load_series
from extrapolate.observables import fall_times, gap, hot_labels, spread

FRACTIONS = (0.5, 0.25, 0.1)
NAMES = [f"gap{int(100 * f)}" for f in FRACTIONS] + [f"std{int(100 * f)}" for f in FRACTIONS]


def observables(path, hot, t1, C):
    """(fall times of the gap and std(T) (observables.gap, spread; heat
    capacities C), s after t1; log std(T) per period)."""
    s = load_series(path)
    sd = spread(s.temperature, C)
    g = fall_times(s.time - t1, gap(s.temperature, hot), FRACTIONS)
    d = fall_times(s.time - t1, sd, FRACTIONS)
    rate = np.polyfit(np.arange(len(sd)), np.log(sd), 1)[0]
    return np.array([g[f] for f in FRACTIONS] + [d[f] for f in FRACTIONS]), rate


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folder")
    p.add_argument("--extrapolations", nargs="*", default=(), metavar="NAME=GLOB",
                   help="groups of extrapolation files (globs inside the folder)")
    a = p.parse_args()
    rec = os.path.join(a.folder, "recording.h5")
    dem_files = [rec] + sorted(f for f in glob.glob(os.path.join(a.folder, "twin*.h5"))
                               if not f.endswith(".partial.h5"))
    ref = load_series(rec)
    hot, t1 = hot_labels(ref.temperature[0]), ref.time[0]
    C = read_recording(rec, rows=False).heat_capacity
    dem = [observables(f, hot, t1, C) for f in dem_files]
    times = np.array([d[0] for d in dem])
    mu, sd = times.mean(0), times.std(0, ddof=1)
    rates = np.array([d[1] for d in dem])
    print(f"{'':>24}" + "".join(f"{n:>8}" for n in NAMES) + "   log std per period")
    print(f"{'DEM ensemble (%d)' % len(dem):>24}" + "".join(f"{v:8.2f}" for v in mu)
          + f"   {rates.mean():+.4f} +- {rates.std(ddof=1) / np.sqrt(len(rates)):.4f}")
    print(f"{'its sd':>24}" + "".join(f"{v:8.2f}" for v in sd))
    for spec in a.extrapolations:
        name, pattern = spec.split("=", 1)
        files = sorted(glob.glob(os.path.join(a.folder, pattern)))
        got = [observables(f, hot, t1, C) for f in files]
        x = np.array([g[0] for g in got]).mean(0)
        r = np.array([g[1] for g in got])
        print(f"{'%s (%d)' % (name, len(files)):>24}" + "".join(f"{v:8.2f}" for v in x)
              + f"   {r.mean():+.4f}" + (f" +- {r.std(ddof=1) / np.sqrt(len(r)):.4f}"
                                         if len(r) > 1 else ""))
        print(f"{'bias in DEM sd':>24}" + "".join(f"{v:+8.1f}" for v in (x - mu) / sd))
        print(f"{'bias, per cent':>24}" + "".join(f"{v:+8.0%}" for v in x / mu - 1))
    print("extrapolate check (the reference check), on each DEM run:")
    for f in dem_files:
        for m in (13, 21, None):
            b = trust.check(f, max_reference=m).reference
            print(f"  {os.path.basename(f):>14}, {b.count:>2} reference periods: bias "
                  f"{b.bias:+.1%} +- {b.error:.1%}: {b.verdict()}")


if __name__ == "__main__":
    main()
