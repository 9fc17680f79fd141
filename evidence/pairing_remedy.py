"""The conductance scale against twins (docs/trust.md section 17): for
each folder holding recording.h5 and twin*.h5 (the DEM and its twins from
the state at t1), the extrapolation at scale 1 and at run's default (auto)
over PERIODS periods, each compared with the DEM and the twins.

    /usr/bin/python3 evidence/pairing_remedy.py out/poly out/poly-r16 ... [--periods 40]

Printed per folder: the check's bias (cross-validation) and the scale run
chose; per heating time and setting, the error from the DEM and twins'
mean (relative, on the time after t1), that in their standard deviations,
and whether their mean is inside twice the printed interval.  Writes
FOLDER/ext-scale1.h5, ext-auto.h5 and their reports (refused if present).
"""
import argparse
import glob
import json
import os
import subprocess
import sys

PY = "/usr/bin/python3"


def extrapolate(*args):
    p = subprocess.run([PY, "-m", "extrapolate", *map(str, args)], capture_output=True, text=True)
    if p.returncode:
        sys.exit(f"extrapolate {' '.join(map(str, args))}: {p.stderr.strip()}")
    return p.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folders", nargs="+")
    ap.add_argument("--periods", type=int, default=40)
    a = ap.parse_args()
    rows = []
    for d in a.folders:
        rec, twins = os.path.join(d, "recording.h5"), sorted(glob.glob(os.path.join(d, "twin*.h5")))
        for name, scale in (("scale1", "1"), ("auto", "auto")):
            ext, report = os.path.join(d, f"ext-{name}.h5"), os.path.join(d, f"report-{name}.json")
            said = json.loads(extrapolate("run", rec, "-o", ext, "--periods", a.periods, "--quiet",
                                          "--conductance-scale", scale))
            extrapolate("compare", rec, ext, *[x for t in twins for x in ("--twin", t)],
                        "--report", report)
            with open(report) as f:
                r = json.load(f)
            print(f"{d} {name}: scale {said.get('conductance_scale', 1.0):.4g}, "
                  f"{len(twins)} twins")
            for key, v in r["envelope"]["fall_times"].items():
                if v["inside"] is None or "interval" not in v:
                    continue
                err = (v["value"] - v["ensemble_mean"]) / v["ensemble_mean"]     # s after t1
                sd = (v["value"] - v["ensemble_mean"]) / v["ensemble_sd"]
                rows.append((d, name, key, err, sd, v["mean_in_interval"]))
                print(f"  {key:>12}: error {err:+.1%}, {sd:+.1f} sd, interval "
                      f"+-{v['interval']:.3g} s, mean inside twice it: {v['mean_in_interval']}")
    for name in ("scale1", "auto"):
        mine = [r for r in rows if r[1] == name]
        inside = sum(r[5] for r in mine)
        within = sum(abs(r[4]) <= 2 for r in mine)
        print(f"{name}: {inside} of {len(mine)} heating times with the DEM and twins' mean inside "
              f"twice the interval; {within} of {len(mine)} within 2 of their standard deviations; "
              f"mean |error| {sum(abs(r[3]) for r in mine) / max(1, len(mine)):.1%}")


if __name__ == "__main__":
    main()
