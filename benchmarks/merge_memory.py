"""Benchmark (not a test): the merge of a recording's MPI parts holds a block
of samples at a time, not the file.

    /usr/bin/python3 benchmarks/merge_memory.py [--particles 20000] [--workers 2]
        [--rows 30000] [--samples 250 1000] [--dir /tmp]

For each number of samples S: a head and --workers parts as
`extrapolate.dem.subdomains` writes them, each worker with --rows contact
rows a sample (random pairs of its particles and the next worker's, i < j,
sorted) and the positions of its particles every 10 samples; then
`extrapolate merge` in its own process.  Printed: the parts'
size on disk, the merged recording's, the merge's wall clock and its peak
resident memory.  The same peak for few and many samples shows that memory
does not grow with the file.
"""
import argparse
import os
import shutil
import sys
import tempfile
import time

import numpy as np

from peak_memory import peak_mib

from extrapolate.files import parts


def write_parts(out, n, workers, rows, samples, rng):
    r = np.full(n, 0.005)
    particles = {"radius": r, "mass": np.full(n, 1.3e-3), "heat_capacity": np.full(n, 1.1),
                 "conductivity": np.full(n, 20.0), "body_id": np.arange(n),
                 "material": np.zeros(n, np.int32)}
    dt, every = 5e-5, 10
    attrs = {"dt": dt, "t0": 0.0, "t1": samples * every * dt, "recorded_periods": 1,
             "sample_every": every}
    x = rng.uniform(size=(n, 3))
    parts.write_head(out, workers + 1, particles, attrs, x, np.full(n, 300.0), "yade")
    slab = np.array_split(np.arange(n), workers)
    for k, local in enumerate(slab, start=1):
        w = parts.PartWriter(out, k, workers + 1, local)
        other = slab[k] if k < workers else local
        for s in range(samples):
            i = rng.choice(local, rows)
            j = rng.choice(other, rows)
            a, b = np.minimum(i, j), np.maximum(i, j)
            keep = a < b
            pairs = np.unique(np.stack([a[keep], b[keep]], axis=1), axis=0)
            w.add_samples([s * every * dt], np.full(len(pairs), s), pairs[:, 0], pairs[:, 1],
                          rng.uniform(0, 1e-5, len(pairs)))
            if s % 10 == 0:
                w.add_position("positions", s * every * dt, x[local])
        w.set_t1(x[local])
        w.close(True)


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rows", type=int, default=30000, help="contact rows a sample, a worker")
    ap.add_argument("--samples", type=int, nargs="*", default=[250, 1000])
    ap.add_argument("--dir", default=tempfile.gettempdir())
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    for S in a.samples:
        folder = tempfile.mkdtemp(prefix="merge-", dir=a.dir)
        out = os.path.join(folder, "rec.h5")
        write_parts(out, a.particles, a.workers, a.rows, S, rng)
        size = sum(os.path.getsize(p) for p in parts.part_names(out))
        t = time.monotonic()
        peak = peak_mib([sys.executable, "-m", "extrapolate", "merge", out])
        seconds = time.monotonic() - t
        print(f"{S} samples, {a.particles} particles, {a.workers} workers: parts "
              f"{size / 2**20:.0f} MiB, merged {os.path.getsize(out) / 2**20:.0f} MiB in "
              f"{seconds:.1f} s, peak memory {peak:.0f} MiB", flush=True)
        shutil.rmtree(folder)


if __name__ == "__main__":
    main()
