"""Ten thermal cases from one recording, against the ten DEMs they replace.

    /usr/bin/python3 benchmarks/bench_sweep.py out/demo/recording.h5 [--periods 100] [--workers 2]
        [--on pool dask] [--repeat 1]

Runs ``extrapolate sweep`` on the recording for ten conductivities (0.5 to
20 W/(m K)) over `--periods` periods, in a temporary folder, and prints its
wall-clock seconds against what ten DEMs of the same length would take, as
measured in the recording's own DEM run (until t0, the recorded period, and
`--periods` plain periods at the median reference period).  A DEM made for
each case would pay all of that again; the sweep pays it once (the
recording) and the replays.  `--on pool dask` runs the sweep on the process
pool and on a Dask LocalCluster of as many worker processes, in turn
(`--repeat` times, interleaved: A B A B), to show what Dask's scheduling
costs on one machine.
"""
import argparse
import tempfile
import time

import numpy as np


from extrapolate.analysis import sweep, timing
from extrapolate.method.extrapolation import Settings
from extrapolate.files.recording import root_attributes

CONDUCTIVITIES = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0, 12.0, 20.0)


def _sweep(recording, periods, workers, on):
    """Seconds and rows of one sweep of the ten conductivities."""
    with tempfile.TemporaryDirectory() as tmp:
        cluster = None
        if on == "dask":
            from distributed import LocalCluster
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                   dashboard_address=None)
        try:
            t = time.perf_counter()
            rows = sweep.sweep(recording, tmp, Settings(periods=periods),
                               sweep.cases(conductivity=CONDUCTIVITIES), workers,
                               progress=None, scheduler=cluster and cluster.scheduler_address)
            return time.perf_counter() - t, rows
        finally:
            if cluster:
                cluster.close()


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--periods", type=int, default=100)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--on", nargs="+", choices=("pool", "dask"), default=["pool"])
    p.add_argument("--repeat", type=int, default=1)
    a = p.parse_args()
    attrs = root_attributes(a.recording)
    until, record = timing.until_t0(attrs), float(np.sum(attrs["seconds_record"]))
    plain = float(np.median(attrs["seconds_reference_periods"]))
    dem = len(CONDUCTIVITIES) * (until + record + a.periods * plain)
    for _ in range(a.repeat):
        for on in a.on:
            seconds, rows = _sweep(a.recording, a.periods, a.workers, on)
            print(f"{on}: {len(rows)} cases x {a.periods} periods, {a.workers} workers: "
                  f"{seconds:.1f} s wall clock ({seconds / len(rows):.2f} s per case), "
                  f"{100 * seconds / dem:.3f} % of the DEM time it replaces", flush=True)
    print(f"ten DEMs of the same length (from this recording's DEM timings: until t0 "
          f"{until:.1f} s, recorded period {record:.1f} s, {plain:.1f} s per plain period): "
          f"{dem:.0f} s")
    for r in rows:
        print(f"  {r['file']}: gap to 50 % at {r['gap_t50_s']:.4g} s, to 25 % at "
              f"{r['gap_t25_s']:.4g} s")


if __name__ == "__main__":
    main()
