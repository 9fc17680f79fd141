"""Where a size mixture's class gap drains (docs/trust.md, section 9).

    /usr/bin/python3 evidence/mixture_gap.py out/mixture [--fields 12]

The folder holds recording.h5 of a two-size scene (with reference periods)
and extrapolations ext-*.h5.  The class gap is the small class's mean
temperature minus the large one's (K); it changes only through the contacts
between the classes.  Printed: (1) for each of the DEM's first FIELDS
reference fields, the mean temperature difference across small-large
contacts (K, contacts from the positions: centres closer than the sum of the
radii) and the gap drained over the DEM's own next period, against the same
field paired onto the start of every recorded period and replayed through
it; (2) the gap at 1, 4, 8 and 16 periods after t1 in the DEM and in each
extrapolation.
"""
import argparse
import glob
import os
import sys
import warnings

import numpy as np
from scipy.spatial import cKDTree

from extrapolate.observables import size_labels
from extrapolate.analysis.trust import PeriodTables
from extrapolate.files.recording import read_recording
from extrapolate.files.series import load_series
from extrapolate.files.table_store import scratch
from extrapolate.method.pairing import groups_of, pair


def cross_difference(x, T, r, small):
    """Mean of T_small - T_large over the touching small-large pairs (K)."""
    i, j = np.array(sorted(cKDTree(x).query_pairs(2 * r.max()))).T
    touch = np.linalg.norm(x[i] - x[j], axis=1) < r[i] + r[j]
    i, j = i[touch], j[touch]
    cross = small[i] != small[j]
    s = np.where(small[i[cross]], i[cross], j[cross])
    big = np.where(small[i[cross]], j[cross], i[cross])
    return float((T[s] - T[big]).mean())


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("folder")
    p.add_argument("--fields", type=int, default=12)
    a = p.parse_args()
    path = os.path.join(a.folder, "recording.h5")
    rec = read_recording(path)
    small = size_labels(rec.radius) == 0
    if small.all():
        sys.exit(f"{path}: one size only")

    def gap(T):
        return float(T[small].mean() - T[~small].mean())

    ref = load_series(path)
    g = groups_of(rec.radius, rec.material)
    own, paired = [], []
    with scratch() as file, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tables = PeriodTables(rec, file)
        for k in range(min(a.fields, len(ref.time) - 1)):
            x, T = ref.position[k], ref.temperature[k]
            own.append((cross_difference(x, T, rec.radius, small),
                        gap(T) - gap(ref.temperature[k + 1])))
            for q in range(rec.recorded_periods):
                start = T[pair(x, rec.boundary_position(q), g)]
                end = tables.scheme.replay(start, tables.stores[q])
                paired.append((cross_difference(rec.boundary_position(q), start, rec.radius,
                                                small), gap(start) - gap(end)))
    own, paired = np.array(own), np.array(paired)
    both = np.vstack([own, paired])
    print(f"{len(own)} DEM fields: across small-large contacts {own[:, 0].mean():.3f} K, the gap "
          f"drained in their own next period {own[:, 1].mean():.4f} K; paired onto the "
          f"{rec.recorded_periods} recorded periods: {paired[:, 0].mean():.3f} K, drained "
          f"{paired[:, 1].mean():.4f} K; correlation of the drain with the difference across "
          f"contacts {np.corrcoef(both.T)[0, 1]:.2f}")
    for f in [path] + sorted(glob.glob(os.path.join(a.folder, "ext-*.h5"))):
        s = load_series(f)
        ks = [k for k in (0, 1, 4, 8, 16) if k < len(s.time)]
        print(f"  {os.path.basename(f):>16}: the gap at " + ", ".join(
            f"{k}: {gap(s.temperature[k]):.3f}" for k in ks) + " K (periods after t1)")


if __name__ == "__main__":
    main()
