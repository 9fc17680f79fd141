"""Benchmark (not a test): what recording the contacts costs the DEM.

    /usr/bin/python3 benchmarks/bench_recording.py [SCENE] [--sample-every 10 1] [--reference 3]
                                                   [--set section.key=value ...]

For each sampling interval, one YADE run of the scene: the recorded period
[t0, t1] runs with the recorder, then --reference periods of the same length
run with the same engines and no recorder, in the same process.  Prints the
DEM seconds of both and the overhead of recording (recorded period against the
median reference period).  The paper: building the collision file took 7619 s
against 3900 s for one period of DEM.
"""
import argparse
import os
import statistics
import subprocess
import tempfile

from extrapolate.files.recording import read_recording, root_attributes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene", nargs="?", default=os.path.join(ROOT, "scenes", "drum.toml"))
    ap.add_argument("--sample-every", type=int, nargs="+", default=[10], metavar="STEPS")
    ap.add_argument("--reference", type=int, default=3, help="periods without the recorder")
    ap.add_argument("--set", nargs="*", default=[], metavar="KEY=VALUE",
                    help="scene overrides, e.g. time.tau=0.1 for a shorter period")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sample_every:
            out = os.path.join(tmp, f"n{n}.h5")
            subprocess.run(["yade", "-n", "-x", os.path.join(ROOT, "yade_scripts", "drum.py"),
                            args.scene, out, f"time.sample_every={n}",
                            f"time.reference_periods={args.reference}", *args.set],
                           check=True, stdout=subprocess.DEVNULL)
            a = root_attributes(out)
            rec = float(a["seconds_record"])
            ref = statistics.median(a["seconds_reference_periods"])
            size = os.path.getsize(out) / 2**20
            rows.append((n, rec, ref, read_recording(out, rows=False).n_contact_rows, size))
    print(f"scene {args.scene}")
    print(f"{'sample_every':>12} {'recorded s':>11} {'DEM-only s':>11} {'overhead':>9} "
          f"{'contact rows':>13} {'file MiB':>9}")
    for n, rec, ref, c, size in rows:
        print(f"{n:>12} {rec:>11.1f} {ref:>11.1f} {100 * (rec / ref - 1):>8.1f}% {c:>13} {size:>9.1f}")


if __name__ == "__main__":
    main()
