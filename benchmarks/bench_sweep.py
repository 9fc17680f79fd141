"""Ten thermal cases from one recording, against the ten DEMs they replace.

    /usr/bin/python3 benchmarks/bench_sweep.py out/demo/recording.h5 [--periods 100] [--workers 2]

Runs ``extrapolate sweep`` on the recording for ten conductivities (0.5 to
20 W/(m K)) over `--periods` periods, in a temporary folder, and prints its
wall-clock seconds against what ten DEMs of the same length would take, as
measured in the recording's own DEM run (until t0, the recorded period, and
`--periods` plain periods at the median reference period).  A DEM made for
each case would pay all of that again; the sweep pays it once (the
recording) and the replays.
"""
import argparse
import os
import sys
import tempfile
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from extrapolate import sweep  # noqa: E402
from extrapolate.extrapolation import Settings  # noqa: E402

CONDUCTIVITIES = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 20.0)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--periods", type=int, default=100)
    p.add_argument("--workers", type=int, default=2)
    a = p.parse_args()
    with h5py.File(a.recording, "r") as f:
        until, record = float(f.attrs["seconds_until_t0"]), float(np.sum(f.attrs["seconds_record"]))
        plain = float(np.median(f.attrs["seconds_reference_periods"]))
    dem = len(CONDUCTIVITIES) * (until + record + a.periods * plain)
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        rows = sweep.sweep(a.recording, tmp, Settings(periods=a.periods),
                           sweep.cases(conductivity=CONDUCTIVITIES), a.workers, progress=None)
        seconds = time.perf_counter() - t
    print(f"{len(rows)} cases x {a.periods} periods, {a.workers} workers: {seconds:.1f} s "
          f"wall clock ({seconds / len(rows):.2f} s per case)")
    print(f"ten DEMs of the same length (from this recording's DEM timings: until t0 "
          f"{until:.1f} s, recorded period {record:.1f} s, {plain:.1f} s per plain period): "
          f"{dem:.0f} s")
    print(f"the sweep takes {100 * seconds / dem:.3f} % of the DEM time it replaces")
    for r in rows:
        print(f"  {r['file']}: gap to 50 % at {r['gap_t50_s']:.4g} s, to 25 % at "
              f"{r['gap_t25_s']:.4g} s")


if __name__ == "__main__":
    main()
