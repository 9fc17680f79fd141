"""Benchmark (not a test): a mechanics-only recording on one process against
the same on YADE's MPI, alternated, from one saved bed.

    /usr/bin/python3 benchmarks/bench_mpi.py SCENE.toml --dir out/mpi \\
        [--common KEY=VALUE ...] [--ranks 2 3] [--repeat 2]

The spun-up bed is made once (`drum.py SCENE bed=FILE` with --common), then
in turn, --repeat times: `yade -n -x drum.py` (one process, one thread) and
for each K of --ranks `mpiexec -n K yade -n -x drum_mpi.py` (K - 1
workers), each recording from the bed (--common must make the scene
mechanics only, with time.reference_periods=0).  Compared: the recorded
periods' wall clock a DEM step (`seconds_record`: the recorder included;
under MPI the slowest worker's, without the 200 steps before t0 and the
merge), medians and the ratio to one process; the recordings are deleted
after they are read.
"""
import argparse
import os
import subprocess
import sys

import numpy as np

from extrapolate.files.recording import root_attributes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DRUM = os.path.join(ROOT, "yade_scripts", "drum.py")
DRUM_MPI = os.path.join(ROOT, "yade_scripts", "drum_mpi.py")


def run(command, log):
    with open(log, "w") as f:
        p = subprocess.run(command, stdout=f, stderr=subprocess.STDOUT)
    if p.returncode:
        sys.exit(f"{' '.join(command[:6])} ... failed ({p.returncode}): see {log}")


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("--dir", required=True, help="folder for the bed, the runs and their logs")
    ap.add_argument("--common", nargs="*", default=[])
    ap.add_argument("--ranks", nargs="*", type=int, default=[2, 3])
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    os.makedirs(a.dir, exist_ok=True)
    bed = os.path.join(a.dir, "bed.xml.bz2")
    run(["yade", "-n", "-x", DRUM, a.scene, f"bed={bed}", *a.common],
        os.path.join(a.dir, "bed.log"))
    per_step = {}
    for r in range(1, a.repeat + 1):
        for k in [1] + a.ranks:
            name = "one process" if k == 1 else f"mpi {k} ranks ({k - 1} workers)"
            out = os.path.join(a.dir, f"run-{k}-{r}.h5")
            script = DRUM if k == 1 else DRUM_MPI
            mpi = [] if k == 1 else ["mpiexec", "--allow-run-as-root", "--oversubscribe",
                                     "-n", str(k)]
            run(mpi + ["yade", "-n", "-x", script, a.scene, out, f"bed={bed}", *a.common],
                os.path.join(a.dir, f"run-{k}-{r}.log"))
            attrs = root_attributes(out)
            steps = round((attrs["t1"] - attrs["t0"]) / attrs["dt"])
            per_step.setdefault(name, []).append(float(attrs["seconds_record"]) / steps)
            os.remove(out)
            print(f"run {r}, {name}: {1e3 * per_step[name][-1]:.2f} ms a step "
                  f"({steps} steps)", flush=True)
    base = float(np.median(per_step["one process"]))
    for name, v in per_step.items():
        m = float(np.median(v))
        print(f"{name}: median {1e3 * m:.2f} ms a step ({len(v)} runs), x{m / base:.2f} "
              "of one process")


if __name__ == "__main__":
    main()
