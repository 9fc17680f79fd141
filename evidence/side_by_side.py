"""Two replicates of R recorded periods side by side against one recording
of 2R periods of the same drum (docs/trust.md section 19).

    /usr/bin/python3 evidence/side_by_side.py OUT [--scene scenes/tiny.toml]
        [--recorded 8] [--reference 40] [--twins 3] [--variants tiny k300 ...]

For each variant of the scene (VARIANTS, overrides of it), from one
spun-up bed (OUT/NAME/bed.xml.bz2):
  pooled: replicate 0 (R recorded periods, then `reference` periods of
      plain DEM) and replicate 1 (the bed moved by 1e-7 m, 3 periods, then
      R recorded: what `extrapolate replicates` runs), side by side;
  single: one DEM recording 2R periods, then `reference`;
and for each arm `twins` twins perturbed by 1e-7 m at its t1.  Two DEM
processes at a time, in that order, so that every recording runs beside
another DEM (the single one beside its first twin).  Then each arm's
default extrapolation over `reference` periods with the interval it
prints, its heating times against its DEM-and-twins' mean (inside twice
the interval or not), its wall clock to t1 (the replicates': the longer
of the two) and its DEM seconds to t1 (summed).  The runs are kept (a
second call measures again without the DEM); OUT/side_by_side.json holds
what is printed.
"""
import argparse
import json
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from extrapolate.analysis import trust  # noqa: E402
from extrapolate.files.inputs import open_inputs  # noqa: E402
from extrapolate.files.outputs import write_text  # noqa: E402
from extrapolate.files.recording import root_attributes  # noqa: E402
from extrapolate.observables import (TIMED_FRACTIONS, fall_times, gap, hot_labels,  # noqa: E402
                                     spread)
from extrapolate.pipeline import replicates  # noqa: E402
from extrapolate.pipeline.replicates import yade_command  # noqa: E402

#: drums varied from the scene: name -> drum.py overrides
VARIANTS = {"tiny": (), "as_is": (), "k300": ("particles.conductivity=300.0",),
            "fast": ("drum.rotation_period=0.5",), "full": ("particles.count=300",),
            "k40": ("particles.conductivity=40.0",)}
def moved(scene, extra):
    """replicate 1's overrides: what `extrapolate replicates` gives it."""
    return replicates.commands(scene, "", 2, overrides=extra)[1][1][-5:]


def jobs(scene, folder, extra, R, P, twins):
    """[(output, argv)] of one variant, in the order they run."""
    bed = os.path.join(folder, "bed.xml.bz2")
    def at(name, *args):
        out = os.path.join(folder, name + ".h5")
        return out, yade_command(scene, out, f"bed={bed}", *extra, *args)
    def twin(arm, periods, k):
        return at(f"{arm}_twin{k}", f"time.recorded_periods={periods}",
                  f"time.reference_periods={P}", "time.perturbation=1e-7",
                  'time.perturb_at="t1"', f"time.twin={k}")
    return ([at("replicate0", f"time.recorded_periods={R}", f"time.reference_periods={P}"),
             at("replicate1", f"time.recorded_periods={R}", *moved(scene, extra)),
             at("single", f"time.recorded_periods={2 * R}", f"time.reference_periods={P}")]
            + [twin("single", 2 * R, k) for k in range(1, twins + 1)]
            + [twin("pooled", R, k) for k in range(1, twins + 1)])


def run_dem(job):
    out, argv = job
    log = os.path.splitext(out)[0].removesuffix(".xml") + ".log"
    if not os.path.exists(out):
        with open(log, "w") as f:
            if subprocess.run(argv, stdout=f, stderr=subprocess.STDOUT).returncode:
                raise RuntimeError(f"DEM failed: see {log}")
    return out


def ensemble_times(inputs):
    """{"NAME F%": (mean, sd) s after t1} of the DEM's reference and its twins."""
    rec = inputs.recording
    hot, C = hot_labels(rec.own_T0), rec.heat_capacity
    runs = [inputs.reference] + list(inputs.twins.values())
    per = []
    for s in runs:
        t = s.time - s.time[0]
        row = {}
        for name, series in (("gap", gap(s.temperature, hot)), ("std", spread(s.temperature, C))):
            for f, v in fall_times(t, series, TIMED_FRACTIONS).items():
                row[f"{name} {f:.0%}"] = v
        per.append(row)
    return {k: (float(np.mean([r[k] for r in per])), float(np.std([r[k] for r in per], ddof=1)))
            for k in per[0]}


def arm(paths, twin_paths, out, P):
    """One arm: its extrapolation, answer, ensemble and timing."""
    if not os.path.exists(out):
        subprocess.run([sys.executable, "-m", "extrapolate", "run", *paths, "--periods", str(P),
                        "-o", out, "--quiet"], check=True, stdout=subprocess.DEVNULL)
    inputs = open_inputs(paths, [out], twin_paths)
    a = trust.answer(inputs.recording, inputs.extrapolation)
    ens = ensemble_times(inputs)
    rows = {}
    for k, (t, d) in a.times.items():
        m, sd = ens[k]
        if not (np.isfinite(t) and np.isfinite(m)) or d is None:
            continue
        rows[k] = {"extrapolated": t, "interval": d, "dem_mean": m, "dem_sd": sd,
                   "z": (t - m) / d, "inside": bool(abs(t - m) <= 2 * d)}
    attrs = [root_attributes(p) for p in paths]
    to_t1 = [float(a_["seconds_until_t0"]) + float(a_["seconds_record"]) for a_ in attrs]
    return {"recordings": paths, "recorded_periods": inputs.recording.recorded_periods,
            "times": rows, "wall_to_t1_s": max(to_t1), "dem_to_t1_s": sum(to_t1),
            "relative_interval": a.sampling}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "tiny.toml"))
    ap.add_argument("--recorded", type=int, default=8)
    ap.add_argument("--reference", type=int, default=40)
    ap.add_argument("--twins", type=int, default=3)
    ap.add_argument("--variants", nargs="+", default=["tiny", "k300", "fast", "full"],
                    choices=list(VARIANTS))
    a = ap.parse_args()
    report = {}
    for name in a.variants:
        folder = os.path.join(a.out, name)
        os.makedirs(folder, exist_ok=True)
        extra = VARIANTS[name]
        bed = os.path.join(folder, "bed.xml.bz2")
        if not os.path.exists(bed):
            run_dem((bed, yade_command(a.scene, None, f"bed={bed}", *extra)))
        t = time.monotonic()
        with ThreadPoolExecutor(2) as pool:     # two YADE processes at a time, in order
            list(pool.map(run_dem, jobs(a.scene, folder, extra, a.recorded, a.reference,
                                        a.twins)))
        print(f"[{name}] DEM runs there ({time.monotonic() - t:.0f} s)", flush=True)
        f = lambda n: os.path.join(folder, n + ".h5")  # noqa: E731
        twins = lambda arm_: [f(f"{arm_}_twin{k}") for k in range(1, a.twins + 1)]  # noqa: E731
        report[name] = {
            "pooled": arm([f("replicate0"), f("replicate1")], twins("pooled"), f("pooled_ext"),
                          a.reference),
            "single": arm([f("single")], twins("single"), f("single_ext"), a.reference)}
        for arm_name, r in report[name].items():
            inside = sum(v["inside"] for v in r["times"].values())
            print(f"[{name}] {arm_name}: {r['recorded_periods']} periods, to t1 "
                  f"{r['wall_to_t1_s']:.1f} s wall clock, {r['dem_to_t1_s']:.1f} s DEM; "
                  f"{inside}/{len(r['times'])} heating times inside twice the interval; "
                  + ", ".join(f"{k} {v['extrapolated']:.3g} +- {v['interval']:.2g} s vs "
                              f"{v['dem_mean']:.3g} +- {v['dem_sd']:.2g} (z {v['z']:+.1f})"
                              for k, v in r["times"].items()), flush=True)
    for arm_name in ("pooled", "single"):
        rows = [v for r in report.values() for v in r[arm_name]["times"].values()]
        if rows:
            print(f"all drums, {arm_name}: {sum(v['inside'] for v in rows)}/{len(rows)} inside "
                  f"twice the interval; RMS z {np.sqrt(np.mean([v['z'] ** 2 for v in rows])):.2f}")
    write_text(os.path.join(a.out, "side_by_side.json"), json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
