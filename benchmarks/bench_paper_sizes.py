"""Benchmark (not a test): the extrapolation at the paper's sizes, 80,000 and
400,000 particles (its Tables 6 and 7), on recordings generated with the
contact statistics of a measured YADE recording.

    /usr/bin/python3 benchmarks/bench_paper_sizes.py [--measured out/demo/recording.h5]
        [--sizes 80000 400000] [--samples 500] [--periods 2 10] [--cache default 0]
        [--repeat 1] [--dir /tmp]

The generated recordings (`extrapolate.files.synthetic.measured_like`) keep the
measured coordination, pairs met per particle, collisions per pair and
collision durations; `--samples` samples the measured period more coarsely
(500 instead of the demo's 5,000: contacts every 100 DEM steps) so that the
400,000-particle table fits this machine's disk.  For each size and each
`--periods`, `extrapolate run` runs in its own process: pairing, table
building, replay seconds per period, table size on disk and the process's
peak memory.  The same peak for few and for many periods shows that memory
does not grow with the periods.  Each `--cache` value (GiB, or `default`:
half the memory available) is run in turn for every size and number of
periods, `--repeat` times interleaved (A B A B): a table within the cache is
prepared once and kept in memory; a larger one (`--cache 0`) is read from
disk chunk by chunk every period, never held whole.
"""
import argparse
import os
import sys
import tempfile
import time


ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
from extrapolate.files import synthetic
from extrapolate.files.extrapolation_file import table_bytes
from extrapolate.files.recording import root_attributes
from peak_memory import peak_mib

PAPER = {80000: {"pairing": 551, "table": 7619, "one_period": 6},
         400000: {"pairing": 3060, "one_period": 24}}


def _run(rec, n, k, cache, tmp):
    """One `extrapolate run` process of k periods; its figures."""
    ext = os.path.join(tmp, f"ext{n}_{k}.h5")
    t = time.monotonic()
    extra = [] if cache == "default" else ["--cache", cache]
    peak = peak_mib([sys.executable, "-m", "extrapolate", "run", rec, "-o", ext,
                     "--periods", str(k), "--save-every", str(k), "--quiet"] + extra)
    a = root_attributes(ext)
    row = {"n": n, "periods": k, "cache": cache, "pairing": a["seconds_pairing"],
           "table": a["seconds_table"], "one_period": a["seconds_per_period"],
           "rows": int(a["table_rows"]), "in_memory": bool(a["tables_in_memory"]),
           "table_gib": table_bytes(ext) / 2**30, "peak_mib": peak,
           "drift": a["energy_relative_drift"]}
    print(f"{n}, {k} periods, cache {cache} ({time.monotonic() - t:.0f} s): " +
          ", ".join(f"{key} {v:.4g}" if isinstance(v, float) else f"{key} {v}"
                    for key, v in row.items() if key not in ("n", "periods", "cache")),
          flush=True)
    os.remove(ext)
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--measured", default=os.path.join(ROOT, "out", "demo", "recording.h5"),
                    help="YADE recording whose contact statistics are kept (make demo writes it)")
    ap.add_argument("--sizes", type=int, nargs="+", default=[80000, 400000])
    ap.add_argument("--samples", type=int, default=500)
    ap.add_argument("--periods", type=int, nargs="+", default=[2, 10])
    ap.add_argument("--cache", nargs="+", default=["default"],
                    help="replay cache sizes, GiB, or default (extrapolate run --cache)")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each setting, interleaved")
    ap.add_argument("--dir", default=None, help="folder for the generated files (default: a temp dir)")
    args = ap.parse_args()
    if not os.path.exists(args.measured):
        sys.exit(f"{args.measured} not found: run `make demo` first, or give --measured")
    stats = synthetic.contact_statistics(args.measured)
    print(f"measured ({args.measured}): coordination {stats['coordination']:.2f}, "
          f"{stats['pairs_per_particle']:.1f} pairs met per particle, "
          f"{stats['collisions_per_pair']:.2f} collisions per pair, durations median "
          f"{int(sorted(stats['durations'])[len(stats['durations']) // 2])} of "
          f"{stats['samples']} samples", flush=True)
    rows = []
    with tempfile.TemporaryDirectory(dir=args.dir) as tmp:
        for n in args.sizes:
            rec = os.path.join(tmp, f"rec{n}.h5")
            t = time.monotonic()
            made = synthetic.measured_like(rec, n, stats, samples=args.samples, rng=1)
            print(f"{n}: generated {made['rows']:,} contact rows in "
                  f"{time.monotonic() - t:.0f} s ({os.path.getsize(rec) / 2**30:.1f} GiB)",
                  flush=True)
            for _ in range(args.repeat):
                for k in args.periods:
                    for cache in args.cache:
                        rows.append(_run(rec, n, k, cache, tmp))
            os.remove(rec)
    print(f"\n{'N':>8} {'periods':>7} {'cache':>7} {'memory':>6} {'pairing s':>10} {'table s':>9} {'s/period':>9} "
          f"{'rows':>12} {'table GiB':>9} {'peak MiB':>9}   paper: pairing, table, s/period")
    for r in rows:
        p = PAPER.get(r["n"], {})
        print(f"{r['n']:>8} {r['periods']:>7} {r['cache']:>7} {str(r['in_memory']):>6} "
              f"{r['pairing']:>10.2f} {r['table']:>9.1f} "
              f"{r['one_period']:>9.3f} {r['rows']:>12,} {r['table_gib']:>9.2f} "
              f"{r['peak_mib']:>9.0f}   {p.get('pairing', '-')}, {p.get('table', '-')}, "
              f"{p.get('one_period', '-')}")


if __name__ == "__main__":
    main()
