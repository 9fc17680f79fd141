#!/usr/bin/python3
"""What a compact recording saves, and what it changes.

For each recording of the full format given: rewrites it compact, prints
bytes per sphere and recorded period of both, extrapolates both (the same
settings) and prints the largest temperature difference over the periods,
the recorded period's error against the DEM's T(t1) for both, the heating
times after t1 of both (with their interval where the recording has four
recorded periods or more) and their largest relative difference, and the
table's build time from each file.  With --quanta F ...: for each quantum
(F x the smallest radius) instead, the size and the largest temperature
difference, with the recorded conductances and with Kern's law (whose
conductance depends on the overlap itself).

    /usr/bin/python3 benchmarks/recording_size.py REC.h5 [REC2.h5 ...] [--periods 100]
        [--quanta 1e-9 1e-8 3e-8 1e-7]
"""
import argparse
import os
import tempfile
import time

import numpy as np

from extrapolate.analysis import trust
from extrapolate.files.compact import compact
from extrapolate.files.extrapolation_file import read_extrapolation
from extrapolate.files.inputs import open_inputs
from extrapolate.files.recording import read_recording
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from extrapolate.method.thermal_case import ThermalCase


def measure(path, periods, folder):
    rec = read_recording(path)
    small = os.path.join(folder, "compact.h5")
    t = time.perf_counter()
    before, after = compact(path, small)
    seconds = time.perf_counter() - t
    per = rec.n * rec.recorded_periods
    print(f"{path}: N = {rec.n}, R = {rec.recorded_periods}, sample_every = "
          f"{rec.sample_every}, {rec.n_contact_rows} contact rows")
    print(f"  full    {before / per:10.0f} B per sphere and recorded period "
          f"({before / 1e6:.1f} MB, {before / max(rec.n_contact_rows, 1):.2f} B per row)")
    print(f"  compact {after / per:10.0f} B per sphere and recorded period "
          f"({after / 1e6:.2f} MB, {after / max(rec.n_contact_rows, 1):.2f} B per row): "
          f"{before / after:.1f} times smaller, rewritten in {seconds:.1f} s")
    T, answers = [], []
    for name, src in (("full", path), ("compact", small)):
        out = os.path.join(folder, f"ext-{name}.h5")
        attrs = run(src, out, Settings(periods=periods), progress=False)
        T.append(read_extrapolation(out, temperatures=True).temperature)
        inputs = open_inputs(src, [out], reference=False)
        answer = trust.answer(inputs.recording, inputs.extrapolation, Settings.scheme)
        answers.append(answer.times)
        print(f"  {name:8s} table built in {attrs['seconds_table']:.2f} s, recorded period "
              f"against the DEM's T(t1): {attrs.get('recorded_period_max_error', np.nan):.3g} K")
    print(f"  largest |T_full - T_compact| over {periods} periods: "
          f"{np.abs(T[0] - T[1]).max():.3g} K")
    worst = 0.0
    for key, (t, d) in answers[0].items():
        t2, d2 = answers[1][key]
        rel = abs(t2 - t) / t if np.isfinite(t) and t > 0 else 0.0
        worst = max(worst, rel)
        print(f"    {key:12s} full {t:.6g} s{'' if d is None else f' +- {d:.2g}'}   "
              f"compact {t2:.6g} s{'' if d2 is None else f' +- {d2:.2g}'}   ({rel:.2e})")
    print(f"  heating times: largest relative difference {worst:.2e}")


def temperatures(src, out, periods, law=None):
    """(periods + 1, N) K: the extrapolation of `src` into `out`."""
    run(src, out, Settings(periods=periods, case=ThermalCase(law=law)), progress=False)
    return read_extrapolation(out, own_case=False, temperatures=True).temperature


def quanta(path, periods, fractions, folder):
    rec = read_recording(path)
    print(f"{path}: {rec.n_contact_rows} contact rows; quantum q = F x the smallest radius "
          f"{rec.radius.min():.3g} m")
    full = {law: temperatures(path, os.path.join(folder, f"full-{law}.h5"), periods, law)
            for law in (None, "kern")}
    for frac in fractions:
        small = os.path.join(folder, f"q{frac}.h5")
        before, after = compact(path, small, quantum=frac * rec.radius.min())
        dT = [np.abs(temperatures(small, os.path.join(folder, f"e{frac}-{law}.h5"), periods, law)
                     - full[law]).max() for law in (None, "kern")]
        print(f"  F = {frac:g}: {after / 1e6:.2f} MB, {before / after:.1f} times smaller; "
              f"largest |dT| over {periods} periods {dT[0]:.2g} K (recorded conductances), "
              f"{dT[1]:.2g} K (Kern's law)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("recordings", nargs="+")
    ap.add_argument("--periods", type=int, default=100)
    ap.add_argument("--quanta", type=float, nargs="+", metavar="F")
    args = ap.parse_args()
    for path in args.recordings:
        with tempfile.TemporaryDirectory(dir=os.path.dirname(os.path.abspath(path))) as d:
            if args.quanta:
                quanta(path, args.periods, args.quanta, d)
            else:
                measure(path, args.periods, d)


if __name__ == "__main__":
    main()
