"""Benchmark (not a test): how every stage's cost grows with the number of
particles, on real YADE drums.

    /usr/bin/python3 benchmarks/bench_scaling.py [--sizes 1000 2000 5000 10000 20000]
        [--csv figures/scaling.csv] [--figure figures/scaling.png]

Each size is `scenes/tiny.toml`'s drum (radius 6 cm, 1 s per rotation,
recorded period a tenth of a rotation, contacts every 10 steps) made longer
in proportion to the number of particles, so the cross-section and the flow
stay the same.  One YADE run per size (one thread): DEM seconds per period
(median of the reference periods), the recorder's overhead, the DEM's peak
memory; then `extrapolate run` in its own process: pairing, table building,
replay seconds per period and its peak memory.  Prints a table, writes the
CSV and a log-log figure with the fitted growth exponent of each stage.
"""
import argparse
import csv
import json
import os
import statistics
import sys
import tempfile
import time

import numpy as np

from peak_memory import peak_mib

from extrapolate.files.recording import read_recording, root_attributes

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TINY = os.path.join(ROOT, "scenes", "tiny.toml")
BASE_COUNT, BASE_LENGTH = 200, 0.05      # tiny.toml: particles, m

STAGES = [("dem_period", "DEM, one period"), ("record_overhead_s", "recorder overhead"),
          ("pairing", "pairing"), ("table", "collision table"),
          ("replay_period", "replay, one period")]


def measure(n, tmp, periods):
    rec, ext = os.path.join(tmp, f"n{n}.h5"), os.path.join(tmp, f"n{n}_ext.h5")
    length = BASE_LENGTH * n / BASE_COUNT
    dem_mib = peak_mib(["yade", "-n", "-x", os.path.join(ROOT, "yade_scripts", "drum.py"),
                              TINY, rec, f"particles.count={n}", f"drum.length={length}",
                              "time.sample_every=10", "time.position_every=2000",
                              "time.reference_periods=2"])
    ext_mib = peak_mib([sys.executable, "-m", "extrapolate", "run", rec, "-o", ext,
                              "--periods", str(periods), "--quiet"])
    a = root_attributes(rec)
    dem = statistics.median(a["seconds_reference_periods"])
    row = {"particles": n, "length_m": length, "dem_period": dem,
           "record_overhead_s": float(a["seconds_record"]) - dem,
           "until_t0": float(a["seconds_until_t0"]), "dem_peak_mib": dem_mib,
           "contact_rows": read_recording(rec, rows=False).n_contact_rows}
    a = root_attributes(ext)
    row.update(pairing=float(a["seconds_pairing"]), table=float(a["seconds_table"]),
               replay_period=float(a["seconds_per_period"]),
               table_rows=int(a["table_rows"]), extrapolation_peak_mib=ext_mib)
    os.remove(rec)
    os.remove(ext)
    return row


def exponent(n, y):
    """Slope of log y against log n (least squares): y ~ n^slope."""
    n, y = np.asarray(n, float), np.asarray(y, float)
    ok = y > 0
    return float(np.polyfit(np.log(n[ok]), np.log(y[ok]), 1)[0]) if ok.sum() >= 2 else float("nan")


def figure(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = [r["particles"] for r in rows]
    fig, ax = plt.subplots(figsize=(7, 4.8))
    for key, name in STAGES:
        y = [r[key] for r in rows]
        line, = ax.loglog(n, y, "o-")
        ax.annotate(f"{name}: N^{exponent(n, y):.2f}", (n[-1], y[-1]), xytext=(6, 0),
                    textcoords="offset points", va="center", color=line.get_color(), fontsize=8)
    ax.set_xlabel("particles")
    ax.set_ylabel("wall-clock seconds (one core)")
    ax.set_xlim(right=n[-1] * 6)
    ax.set_title("Cost of each stage against drum size (fitted exponent beside each line)",
                 fontsize=9)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 2000, 5000, 10000, 20000])
    ap.add_argument("--periods", type=int, default=20, help="replayed periods per size")
    ap.add_argument("--csv", default=os.path.join(ROOT, "figures", "scaling.csv"))
    ap.add_argument("--figure", default=os.path.join(ROOT, "figures", "scaling.png"))
    ap.add_argument("--add", action="store_true",
                    help="keep the sizes already in --csv and add these (one size per run)")
    args = ap.parse_args()
    rows = []
    if args.add and os.path.exists(args.csv):
        with open(args.csv) as f:
            rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
        rows = [r for r in rows if r["particles"] not in args.sizes]
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.sizes:
            t = time.monotonic()
            rows.append(measure(n, tmp, args.periods))
            rows.sort(key=lambda r: r["particles"])
            print(f"{n} particles measured in {time.monotonic() - t:.0f} s: "
                  f"{json.dumps([r for r in rows if r['particles'] == n][0])}", flush=True)
            with open(args.csv, "w", newline="") as f:     # kept after every size
                w = csv.DictWriter(f, fieldnames=list(rows[0]))
                w.writeheader()
                w.writerows(rows)
    n = [int(r["particles"]) for r in rows]
    print(f"{'stage':<22}" + "".join(f"{x:>10}" for x in n) + f"{'exponent':>10}")
    for key, name in STAGES + [("dem_peak_mib", "DEM peak MiB"),
                               ("extrapolation_peak_mib", "extrap. peak MiB")]:
        y = [r[key] for r in rows]
        print(f"{name:<22}" + "".join(f"{v:>10.4g}" for v in y) + f"{exponent(n, y):>10.2f}")
    if len(rows) >= 2:
        figure(rows, args.figure)
        print(f"wrote {args.csv} and {args.figure}")


if __name__ == "__main__":
    main()
