"""Benchmark (not a test): pairing time and replay throughput on synthetic
drum-like periods.  Prints measured figures; nothing passes or fails.

    /usr/bin/python3 benchmarks/bench_extrapolate.py [--sizes 80000 400000] [--repeat 3]

Replay: a synthetic period of N particles (coordination 4, collisions of 15
samples on average, n = 1), replayed by every scheme; throughput in table
rows (collisions) per second and seconds per period, median of --repeat.
Pairing: a drum bed at t0 and the same bed with its particles exchanged and
moved by 0.3 radii at t1; the paper took 551 s (80,000) and 3060 s (400,000).
"""
import argparse
import statistics
import tempfile
import time


from extrapolate.files import synthetic
from extrapolate.method.collisions import build_table
from extrapolate.method.pairing import pair
from extrapolate.files.recording import read_recording
from extrapolate.method.replay import SCHEMES, scheme as make_scheme


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[80000, 400000])
    ap.add_argument("--samples", type=int, default=200, help="contact samples in the period")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"{'N':>8} {'stage':<22} {'median s':>10} {'rows':>11} {'rows/s':>10}")
    for n in args.sizes:
        with tempfile.TemporaryDirectory() as tmp:
            path = f"{tmp}/rec.h5"
            synthetic.recording(path, n=n, samples=args.samples, rng=1, mean_duration=15.0)
            rec = read_recording(path)
            t = time.perf_counter()
            f = pair(rec.x1, rec.x0)
            print(f"{n:>8} {'pairing':<22} {time.perf_counter() - t:>10.3f}", flush=True)
            contacts = rec.contacts()
            for scheme in SCHEMES:
                max_slots = SCHEMES[scheme].table_slots(10)
                t = time.perf_counter()
                table = build_table(*contacts, max_slots=max_slots)
                built = time.perf_counter() - t
                rp = make_scheme(scheme, rec.heat_capacity, rec.dt)
                T = rec.T1[f].copy()
                prepared = rp.prepare(table)   # once, as the driver does
                rp.apply(T, prepared)          # compile and warm up
                s = median_time(lambda: rp.apply(T, prepared), args.repeat)
                rows = len(table["i"])
                print(f"{n:>8} {'table (' + scheme + ')':<22} {built:>10.3f} {rows:>11}")
                print(f"{n:>8} {'replay period (' + scheme + ')':<22} {s:>10.4f} {rows:>11} "
                      f"{rows / s:>10.3g}", flush=True)


if __name__ == "__main__":
    main()
