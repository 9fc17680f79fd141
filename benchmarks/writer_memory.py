"""Benchmark (not a test): the recorder's writing, its peak memory and its
time, at 1,000 to 20,000 spheres, and what they project to.

    /usr/bin/python3 benchmarks/writer_memory.py [--spheres 1000 10000 20000]
        [--flushes 6] [--us-per-sphere 5.8] [--rows-per-sphere 2.0]

No YADE: each size runs in a fresh process that does what the Recorder does
between the DEM's steps, on a synthetic bed (`files.synthetic.drum_bed`):
contact samples of `rows-per-sphere` x N rows (pairs that persist, their
overlaps drifting by a few quanta a sample, 1 % of them renewed each
sample, as in a drum), buffered as the Recorder buffers them, then flushed
(rows stacked, conductances computed for the check, the overlaps coded and
written compact through deflate) every FLUSH_SECONDS of the DEM's wall
clock: the samples of one flush are those the DEM makes in that time at
`us-per-sphere` microseconds a sphere and step (5.8 measured here on the
tiny drum with its heat engine), at n = 1.  Prints, per size: the peak
resident memory above the process's before the first sample (MiB), after
2 flushes and after all (flat if equal), and the write time per contact
row and per sample (the flush over its samples); then the time and disk a
recorded period takes at 80,000 and 400,000 spheres, projected per row,
for the demo drum's period (0.5 rotations of 5 s at dt = 5e-5 s: 50,000
steps) at n = 10 (disk: `--bytes-per-row`, a long recording's).
Units: MiB, microseconds, seconds, bytes.
"""
import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np


PERIOD_STEPS, N_DEMO = 50000, 10          # the demo drum's period and sample factor
FLUSH_SECONDS = 2.0      # extrapolate.dem.recorder's (which imports YADE)


def peak_mib():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def one_size(n, flushes, us_per_sphere, rows_per_sphere, out):
    """In this process: the Recorder's buffering and flushes for n spheres;
    prints one line of key=value."""
    from scipy.spatial import cKDTree

    from extrapolate.dem.contacts import stacked
    from extrapolate.files.recording_writer import RecordingWriter
    from extrapolate.files.synthetic import drum_bed
    from extrapolate.method.conductance import conductance

    rng = np.random.default_rng(1)
    x, _ = drum_bed(n, rng=rng)
    r, k = np.full(n, 0.005), np.full(n, 100.0)
    pairs = cKDTree(x).query_pairs(0.02, output_type="ndarray")
    rows = int(rows_per_sphere * n)
    pairs = pairs[rng.choice(len(pairs), rows, replace=False)]
    pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    i, j = pairs[:, 0].copy(), pairs[:, 1].copy()
    overlap = rng.uniform(1e-6, 5e-5, rows)
    particles = {"radius": r, "mass": np.full(n, 1.3e-3), "heat_capacity": np.full(n, 1.1),
                 "conductivity": k}
    w = RecordingWriter(out, particles, {"dt": 5e-5, "t0": 0.0, "t1": 1.0, "sample_every": 1},
                        x, np.full(n, 20.0), law="yade")
    per_flush = max(1, round(FLUSH_SECONDS / (n * us_per_sphere * 1e-6)))
    before, count, spent, after2 = peak_mib(), 0, 0.0, None
    for f in range(flushes):
        buf = []
        for s in range(per_flush):               # the DEM's samples until the flush
            overlap = np.abs(overlap + rng.normal(0, 1.5e-10, rows))
            renew = rng.random(rows) < 0.01
            overlap[renew] = rng.uniform(1e-6, 5e-5, renew.sum())
            buf.append((i, j, overlap.copy()))
        t = time.perf_counter()
        sample, si, sj, so = stacked(buf, count)
        H = conductance(r[si], r[sj], k[si], k[sj], so, "yade")
        assert np.isfinite(H).all()
        w.add_samples(np.arange(count, count + per_flush) * 5e-5, sample, si, sj, None, so)
        spent += time.perf_counter() - t
        count += per_flush
        del buf, sample, si, sj, so, H
        if f == 1:
            after2 = peak_mib() - before
    w.close(complete=True)
    print(f"n={n} rows={rows} per_flush={per_flush} samples={count} "
          f"after2={after2:.1f} after_all={peak_mib() - before:.1f} "
          f"us_per_row={spent / (count * rows) * 1e6:.4f} "
          f"us_per_sample={spent / count * 1e6:.1f} bytes_per_row="
          f"{os.path.getsize(out) / (count * rows):.3f}", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spheres", type=int, nargs="+", default=[1000, 10000, 20000])
    ap.add_argument("--flushes", type=int, default=6)
    ap.add_argument("--us-per-sphere", type=float, default=5.8)
    ap.add_argument("--rows-per-sphere", type=float, default=2.0)
    ap.add_argument("--bytes-per-row", type=float, default=2.7,
                    help="a row on disk in a long recording (2.7 measured on the demo drum, "
                         "benchmarks/recording_size.py; the synthetic rows' few samples here "
                         "weigh their first, uncoded sample more)")
    ap.add_argument("--one", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--out", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one:
        return one_size(a.one, a.flushes, a.us_per_sphere, a.rows_per_sphere, a.out)
    print(f"the Recorder's writing at n = 1, {a.rows_per_sphere} contact rows a sphere, "
          f"the DEM at {a.us_per_sphere} us a sphere and step, {a.flushes} flushes")
    print(f"{'spheres':>8} {'rows/sample':>11} {'samples/flush':>13} {'peak MiB (2 flushes)':>21} "
          f"{'peak MiB (all)':>14} {'us/row':>7} {'ms/sample':>9} {'B/row':>6}")
    found = []
    with tempfile.TemporaryDirectory() as d:
        for n in a.spheres:
            out = subprocess.run([sys.executable, __file__, "--one", str(n), "--out",
                                  os.path.join(d, f"w{n}.h5"), "--flushes", str(a.flushes),
                                  "--us-per-sphere", str(a.us_per_sphere),
                                  "--rows-per-sphere", str(a.rows_per_sphere)],
                                 check=True, capture_output=True, text=True).stdout
            v = dict(kv.split("=") for kv in out.split())
            found.append(v)
            print(f"{n:>8} {v['rows']:>11} {v['per_flush']:>13} {v['after2']:>21} "
                  f"{v['after_all']:>14} {float(v['us_per_row']):>7.3f} "
                  f"{float(v['us_per_sample']) / 1e3:>9.2f} {float(v['bytes_per_row']):>6.2f}")
    us_row, b_row = float(found[-1]["us_per_row"]), a.bytes_per_row
    samples = PERIOD_STEPS // N_DEMO
    print(f"projected from the largest size's write time ({a.spheres[-1]} spheres: "
          f"{us_row:.3f} us a row) and {b_row:.2f} B a row on disk, a recorded period of "
          f"the demo drum's length ({PERIOD_STEPS} steps, n = {N_DEMO}: {samples} samples):")
    for n in (80000, 400000):
        rows = a.rows_per_sphere * n * samples
        print(f"  {n:>7} spheres: writing {rows * us_row * 1e-6:.0f} s, "
              f"{rows * b_row / 2**30:.2f} GiB on disk")


if __name__ == "__main__":
    sys.exit(main())
