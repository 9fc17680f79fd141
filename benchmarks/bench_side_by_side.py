"""Benchmark (not a test): K = 2 replicates of R periods side by side
against one recording of 2R periods, on this machine's two cores.

    /usr/bin/python3 benchmarks/bench_side_by_side.py [SCENE] [--recorded 8] [--rounds 3]
                                                      [--set section.key=value ...]

The spun-up bed is made once; then, in turn (A B A B ...), A: `extrapolate
replicates SCENE -k 2 --workers 2` recording R periods each (no reference
periods), B: one `drum.py` run recording 2R periods from the same bed.
Printed per round and as medians: each one's wall clock (the whole
command), its DEM seconds to t1 (the recordings' seconds_until_t0 +
seconds_record, summed over A's two), and the ratio B / A of each pair.
"""
import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from extrapolate.files.recording import root_attributes  # noqa: E402
from extrapolate.pipeline.replicates import yade_command  # noqa: E402


def dem_seconds(paths):
    return sum(float(a["seconds_until_t0"]) + float(a["seconds_record"])
               for a in map(root_attributes, paths))


def timed(argv):
    t = time.monotonic()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.monotonic() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", nargs="?", default=os.path.join(ROOT, "scenes", "tiny.toml"))
    ap.add_argument("--recorded", type=int, default=8, metavar="R")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE")
    a = ap.parse_args()
    work = tempfile.mkdtemp(prefix="side_by_side.")
    try:
        bed = os.path.join(work, "bed.xml.bz2")
        subprocess.run(yade_command(a.scene, None, f"bed={bed}", *a.set), check=True,
                       stdout=subprocess.DEVNULL)
        rows = []
        for k in range(a.rounds):
            folder = os.path.join(work, f"a{k}")
            os.makedirs(folder)
            shutil.copy(bed, folder)
            wall_a = timed([sys.executable, "-m", "extrapolate", "replicates", a.scene, "-o",
                            folder, "-k", "2", "--workers", "2", "--set",
                            f"time.recorded_periods={a.recorded}", "time.reference_periods=0",
                            *a.set])
            dem_a = dem_seconds([os.path.join(folder, f"replicate{i}.h5") for i in (0, 1)])
            single = os.path.join(work, f"b{k}.h5")
            wall_b = timed(yade_command(a.scene, single, f"bed={bed}",
                                        f"time.recorded_periods={2 * a.recorded}",
                                        "time.reference_periods=0", *a.set))
            dem_b = dem_seconds([single])
            rows.append((wall_a, dem_a, wall_b, dem_b))
            print(f"round {k + 1}: A (2 x {a.recorded} side by side) {wall_a:.1f} s wall, "
                  f"{dem_a:.1f} s DEM; B (1 x {2 * a.recorded}) {wall_b:.1f} s wall, "
                  f"{dem_b:.1f} s DEM; B / A wall {wall_b / wall_a:.2f}", flush=True)
        med = [statistics.median(c) for c in zip(*rows)]
        wall, dem = (statistics.median(r[k + 2] / r[k] for r in rows) for k in (0, 1))
        print(f"median of {a.rounds}: A {med[0]:.1f} s wall, {med[1]:.1f} s DEM; B {med[2]:.1f} "
              f"s wall, {med[3]:.1f} s DEM; B / A wall {wall:.2f}, DEM {dem:.2f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
