# Benchmark (not a test): where a DEM step goes, by YADE's own engine timers.
#
#   yade -n -x benchmarks/step_breakdown.py SCENE.toml BED.xml.bz2 [steps=2000] [repeat=3]
#                                            [only=0,1,2,3,4]
#
# From one saved bed of the scene (made by `drum.py SCENE bed=BED` if it is
# not there), each variant runs `steps` DEM steps, in turn (A B C ... A B C
# ..., `repeat` times: these machines change speed within a run), with
# O.timingEnabled: mechanics only (the heat engine and its dead FlowEngine
# left dead), the heat engine, the heat engine and the recorder sampling every
# step (n = 1), every tenth (n = 10) or every twentieth (n = 20), the recorder at n = 10 with the heated
# shell exchanging at its pace (every tenth step, a step of 10 dt) or every
# step, and the heat engine with the heated shell alone (every step).
# Prints, per variant, the median microseconds per step of each engine
# group, of the rest (Python runners such as the recorder's, YADE's loop) and
# of the whole step (wall clock), and the whole step against mechanics only;
# then each recorder's whole step over the heat engine's, round by round.
# Units: microseconds per DEM step.
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
ROOT = os.path.join(HERE, "..")
sys.path.insert(0, ROOT)
from extrapolate.dem import HeatedWall, Recorder, load_bed, start_heat  # noqa: E402
from extrapolate.dem import scene as scenes  # noqa: E402
from extrapolate.dem.walls import shell_facets  # noqa: E402
from yade import O  # noqa: E402

given = [a for a in sys.argv[1:] if "=" not in a]
options = dict(a.split("=", 1) for a in sys.argv[1:] if "=" in a)
if len(given) != 2:
    sys.exit("usage: yade -n -x benchmarks/step_breakdown.py SCENE.toml BED.xml.bz2 "
             "[steps=2000] [repeat=3]")
scene_path, bed = given
steps, repeat = int(options.get("steps", 2000)), int(options.get("repeat", 3))
sc = scenes.load(scene_path, {})
if "conduction" not in sc["scene"]["effects"]:
    sys.exit("the scene has no heat engine to measure (effect conduction)")
if not os.path.exists(bed):
    subprocess.run(["yade", "-n", "-x", os.path.join(ROOT, "yade_scripts", "drum.py"), scene_path,
                    f"bed={bed}"], check=True, stdout=subprocess.DEVNULL)

#: engines by what they do (by label or type); the rest of a step (the
#: recorder's runners, which it removes when done, the file, YADE's loop) is
#: the whole step's wall clock less these
GROUPS = {"contacts": ("InsertionSortCollider", "InteractionLoop", "ForceResetter"),
          "heat engine": ("ThermalEngine", "FlowEngine"),
          "heated shell": ("wall_flux", "wall_apply"),
          "motion": ("NewtonIntegrator", "RotationEngine")}


def variant(name, folder):
    """Runs `steps` steps of the variant from the bed; {group: us/step}."""
    sids, _ = load_bed(bed, scenes.bed_key(sc))
    O.engines[[e.label for e in O.engines].index("spin")].angularVelocity = \
        sc["derived"]["angular_velocity"]
    if name != "mechanics only":
        start_heat(sids, np.full(len(sids), sc["thermal"]["cold_temperature"]), "[bench]")
    if name == "heated shell":
        HeatedWall(sids, shell_facets(), 350.0, 20.0).attach()
    shell = None
    if name.startswith("recorder") and "shell" in name:
        shell = HeatedWall(sids, shell_facets(), 350.0, 20.0,
                           every=1 if "every step" in name else 10)
    O.timingEnabled = True
    for e in O.engines:
        e.execTime = 0
    wall = time.perf_counter()
    if name.startswith("recorder"):
        n = int(name.split("=")[1].split()[0])
        Recorder(os.path.join(folder, f"{time.time_ns()}.h5"), sids, steps, sample_every=n,
                 position_every=400, wall=shell, prefix="[bench]").run()
    else:
        O.run(steps, True)
    seconds = time.perf_counter() - wall
    O.timingEnabled = False
    out = {g: 0.0 for g in GROUPS}
    for e in O.engines:
        key = e.label or type(e).__name__
        for g, members in GROUPS.items():
            if key in members or type(e).__name__ in members:
                out[g] += e.execTime / 1e3 / steps
                break
    out["whole step"] = seconds * 1e6 / steps
    out["rest"] = out["whole step"] - sum(out[g] for g in GROUPS)
    return out


VARIANTS = ["mechanics only", "heat engine", "recorder n = 1", "recorder n = 10",
            "recorder n = 20", "recorder n = 10 + shell", "recorder n = 10 + shell every step",
            "heated shell"]
if "only" in options:        # only=1,2,4: those variants (by their place above, from 0)
    VARIANTS = [VARIANTS[int(i)] for i in options["only"].split(",")]
with tempfile.TemporaryDirectory() as folder:
    runs = {v: [] for v in VARIANTS}
    for r in range(repeat):
        for v in VARIANTS:
            runs[v].append(variant(v, folder))
            for f in os.listdir(folder):
                os.remove(os.path.join(folder, f))
keys = list(GROUPS) + ["rest", "whole step"]
print(f"{sc['particles']['count']} spheres, {steps} steps a run, {repeat} runs each, interleaved; "
      "median microseconds per step")
print(f"{'variant':<36}" + "".join(f"{k:>14}" for k in keys) + f"{'vs mechanics':>14}")
base = (statistics.median(r["whole step"] for r in runs["mechanics only"])
        if "mechanics only" in runs else float("nan"))
for v in VARIANTS:
    med = {k: statistics.median(r[k] for r in runs[v]) for k in keys}
    print(f"{v:<36}" + "".join(f"{med[k]:14.1f}" for k in keys)
          + f"{med['whole step'] / base:14.2f}")
# the recorder against the plain thermal DEM, round by round (A B side by side)
if "heat engine" in runs:
    for v in (v for v in VARIANTS if v.startswith("recorder") and "shell" not in v):
        ratio = statistics.median(a["whole step"] / b["whole step"]
                                  for a, b in zip(runs[v], runs["heat engine"]))
        print(f"{v}: {ratio - 1:+.1%} a step over the heat engine without the recorder "
              f"(median of {repeat} rounds)")
# the heated shell's cost on a recording at n = 10, round by round (A B side by side)
for v in (v for v in ("recorder n = 10 + shell", "recorder n = 10 + shell every step")
          if v in runs and "recorder n = 10" in runs):
    ratio = statistics.median(a["whole step"] / b["whole step"]
                              for a, b in zip(runs[v], runs["recorder n = 10"]))
    print(f"{v}: {ratio - 1:+.1%} a step over the recorder at n = 10 without the shell "
          f"(median of {repeat} rounds)")
