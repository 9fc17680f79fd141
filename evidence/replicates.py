"""How far apart replicates of a scene must be to be independent samples of
its periods: one field replayed through each replicate's recorded periods
(docs/trust.md section 18).

    /usr/bin/python3 evidence/replicates.py REC0.h5 REC1.h5 ... [--law paper]
        [--conductivity K] [--scheme dem] [--json OUT.json]

The recordings are replicates of one scene (the DEM and twins moved at t0,
say).  The first recording's field at t0, paired onto the start of period q
of each replicate and replayed through that period (as the cross-validation
replays, `cross_validation.PeriodTables.through`), decays by d[r, q] (the
log of the bed's variance ratio).  Printed: per period q, the spread of
d[:, q] over the replicates against a replicate's spread over its periods
(well below 1: the replicates repeat one another's period; about 1: they
differ as much as one's periods differ from each other), and the mean
correlation between replicates of their residuals d[r, q] - mean_r d[:, q]
over the periods from q0 on, against -1 / (K - 1), its value for
independent replicates (the mean they share taken out).
"""
import argparse
import json
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from extrapolate.analysis.cross_validation import PeriodTables  # noqa: E402
from extrapolate.files.outputs import write_text  # noqa: E402
from extrapolate.files.recording import read_recording  # noqa: E402
from extrapolate.files.table_store import scratch  # noqa: E402
from extrapolate.method.thermal_case import ThermalCase, apply  # noqa: E402


def decays(paths, case, scheme):
    """(K, R) the first recording's field at t0 replayed through each
    replicate's recorded periods: d[r, q]."""
    first = read_recording(paths[0], rows=False)
    out = []
    for p in paths:
        rec = read_recording(p)
        rec = apply(rec, case) if case.given else rec
        with scratch() as f:
            tables = PeriodTables(rec, f, scheme)
            out.append([tables.through(first.x0, first.T0, q)
                        for q in range(rec.recorded_periods)])
    return np.array(out)


def independence(d):
    """(per period, the replicates' spread over a replicate's spread over
    its periods; {q0: the mean correlation between replicates of the
    residuals from period q0 on})."""
    ratio = d.std(0, ddof=1) / d.std(1, ddof=1).mean()
    res = d - d.mean(0)
    K = len(d)
    corr = {}
    for q0 in range(0, d.shape[1] - 2, 2):
        c = np.corrcoef(res[:, q0:])
        corr[q0] = float(c[~np.eye(K, dtype=bool)].mean())
    return ratio, corr


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("recordings", nargs="+")
    ap.add_argument("--law", default=None)
    ap.add_argument("--conductivity", type=float, default=None)
    ap.add_argument("--scheme", default="dem")
    ap.add_argument("--json")
    a = ap.parse_args()
    if len(a.recordings) < 3:
        sys.exit("give three replicates or more")
    d = decays(a.recordings, ThermalCase(conductivity=a.conductivity, law=a.law), a.scheme)
    ratio, corr = independence(d)
    K = len(d)
    print(f"{K} replicates, {d.shape[1]} periods; the first's field at t0 through each")
    print("replicates' spread over a replicate's periods' spread, per period: "
          + " ".join(f"{v:.2f}" for v in ratio))
    for q0, c in corr.items():
        print(f"from period {q0}: mean correlation of the residuals {c:+.3f} "
              f"(independent replicates: {-1 / (K - 1):+.3f})")
    if a.json:
        write_text(a.json, json.dumps({"decays": d.tolist(), "ratio": ratio.tolist(),
                                       "correlation": corr}, indent=1))


if __name__ == "__main__":
    main()
