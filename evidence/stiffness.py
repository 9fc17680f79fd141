"""The paper's conduction law at the real material's stiffness, from the soft
DEM's recording (docs/scenes.md, "The paper's law and the stiffness
correction"; issue: the paper's law and the real material's stiffness).

    /usr/bin/python3 evidence/stiffness.py OUT [--scene scenes/tiny.toml] [--moduli 1e7 1e8 1e9]
        [--periods 16] [--recorded 4] [--twins 2] [--conductivity K] [--jobs 2]
        [--effects gravity rotation rolling_resistance] [--set KEY=VALUE ...]

For each Young's modulus E (particles and wall; the DEM step scaled as
E^(-1/2) from the scene's, at the same fraction of the Rayleigh time): the
DEM of the scene without YADE's heat engine (mechanics only, every step's
contacts recorded with their overlaps, `periods` periods) and `twins` twins
perturbed by 1e-7 m at t0, each on the modulus's own spun-up bed.  Heat
does not act on the mechanics, so the DEM's conduction by the paper's law
is the explicit step of every step's contacts (the dem scheme at
sample_every = 1, tests/test_yade_drum.py: to round-off): each run's
heating times from t0 are measured on its whole history so replayed, at
`conductivity` (W/(m K), every sphere).  Against them: the softest DEM's
first `recorded` periods, extrapolated with `--law paper --young E` (the
stiffness correction), and without it.  Printed: per modulus and heating
time, the ensemble's mean and standard deviation, the corrected
extrapolation's time and its distance in those deviations; the DEM
seconds of each modulus against the extrapolation's seconds.  OUT/E/ holds
the runs (kept: a second call measures again without the DEM), OUT/stiffness.json
what is printed.
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tomllib

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

from extrapolate.files.extrapolation_file import read_extrapolation  # noqa: E402
from extrapolate.files.outputs import write_text  # noqa: E402
from extrapolate.files.recording import read_recording, root_attributes  # noqa: E402
from extrapolate.files.table_store import scratch  # noqa: E402
from extrapolate.method.conductance import conductance  # noqa: E402
from extrapolate.method.extrapolation import Settings  # noqa: E402
from extrapolate.method.thermal_case import ThermalCase, apply  # noqa: E402
from extrapolate.observables import (JUDGED_FRACTIONS, fall_times, gap, hot_labels,  # noqa: E402
                                     spread)
from extrapolate.pipeline.tables import Tables  # noqa: E402

PY = "/usr/bin/python3"
DRUM = os.path.join(ROOT, "yade_scripts", "drum.py")
#: the scene's effects by default: the mechanics, no heat engine (the paper's law is
#: the toolkit's)
EFFECTS = ("gravity", "rotation", "rolling_resistance")


def overrides(scene, E, periods, twin, effects=EFFECTS, more=()):
    """drum.py's overrides of the run at modulus E (twin 0: the DEM)."""
    dt = scene["time"]["dt"] * (scene["particles"]["young"] / E) ** 0.5
    listed = ",".join(f'"{e}"' for e in effects)
    out = [*more, f"scene.effects=[{listed}]", 'thermal.conductance_law="paper"',
           f"particles.young={E!r}", f"wall.young={E!r}", f"time.dt={dt!r}",
           f"time.recorded_periods={periods}", "time.reference_periods=0",
           "time.sample_every=1"]
    if twin:
        out += ["time.perturbation=1e-7", 'time.perturb_at="t0"', f"time.twin={twin}"]
    return out


def dem(scene_path, scene, folder, E, periods, twin, name=None, effects=EFFECTS, more=()):
    """Run (or keep) the DEM run `twin` at modulus E in `folder`, of
    `periods` recorded periods, into FOLDER/NAME (default runTWIN.h5);
    more: further drum.py overrides."""
    out = os.path.join(folder, name or f"run{twin}.h5")
    if os.path.exists(out):
        return out
    bed = os.path.join(folder, "bed.xml.bz2")
    cmd = ["yade", "-n", "-x", DRUM, scene_path, out, f"bed={bed}",
           *overrides(scene, E, periods, twin, effects, more)]
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if p.returncode:
        sys.exit(f"{' '.join(cmd)}: {p.stderr[-2000:]}")
    return out


def history(path, case, scheme="dem"):
    """(times from t0 s, T (R + 1, N) K): a recording's whole history
    replayed in order under the thermal case `case`, its temperatures at
    every recorded boundary."""
    rec = apply(read_recording(path), case)
    with scratch() as f:
        tables = Tables(rec, f, key=Settings(scheme=scheme).table_key(rec.sample_every))
        sch = tables.scheme(scheme)
        stores = tables.stores(sch)
        T = [rec.T0.copy()]
        for q in range(rec.recorded_periods):
            T.append(sch.replay(T[-1].copy(), stores[q]))
    return rec.tau * np.arange(rec.recorded_periods + 1), np.array(T), rec


def contact_stats(path, conductivity, young=None):
    """(contacts a step, the paper law's summed conductance a step W/K,
    the median overlap m) over the recording's last recorded period, its
    overlaps corrected to `young` (Pa) where given."""
    rec = read_recording(path)
    if young is not None:
        rec = apply(rec, ThermalCase(law="paper", conductivity=conductivity, young=young))
    a, b = rec.period_samples(rec.recorded_periods - 1)
    lo, hi = int(rec.offsets[a]), int(rec.offsets[b])
    _, i, j, _ = rec.contacts(lo, hi)
    overlap = rec.overlaps(lo, hi) * rec.overlap_scale
    H = conductance(rec.radius[i], rec.radius[j], conductivity, conductivity, overlap, "paper")
    return len(i) / (b - a), float(H.sum() / (b - a)), float(np.median(overlap))


def times(t, T, rec):
    """{"gap 50%": s from t0, ...}: the heating times of a history."""
    hot = hot_labels(rec.T0)
    out = {}
    for name, y in (("gap", gap(T, hot)), ("std", spread(T, rec.heat_capacity))):
        for f, v in fall_times(t, y, JUDGED_FRACTIONS).items():
            out[f"{name} {f:.0%}"] = v
    return out


def extrapolated(cut, periods, case, folder, name):
    """The heating times from t0 of the recording at `cut` extrapolated over
    `periods` periods under `case` (`extrapolate run`), and run's seconds."""
    out = os.path.join(folder, f"ext-{name}-k{case.conductivity:g}.h5")
    args = [PY, "-m", "extrapolate", "run", cut, "-o", out, "--periods", str(periods),
            "--quiet", "--scheme", "dem", "--law", "paper",
            "--conductivity", repr(case.conductivity)]
    if case.young is not None:
        args += ["--young", repr(case.young)]
    if not os.path.exists(out):
        p = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
        if p.returncode:
            sys.exit(f"{' '.join(args)}: {p.stderr}")
    e = read_extrapolation(out, own_case=False, temperatures=True)
    t, T = e.time, e.temperature
    seconds = float(e.attrs["seconds_pairing"] + e.attrs["seconds_table"]
                    + periods * e.attrs["seconds_per_period"])
    tp, Tp, rec = history(cut, ThermalCase(law="paper", conductivity=case.conductivity,
                                           young=case.young))
    # the replayed recorded periods from t0, then the extrapolated ones after t1
    tt = np.concatenate([tp, t[1:] - t[0] + tp[-1]])
    TT = np.vstack([Tp, T[1:]])
    return times(tt, TT, rec), seconds


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("out")
    ap.add_argument("--scene", default=os.path.join(ROOT, "scenes", "tiny.toml"))
    ap.add_argument("--moduli", type=float, nargs="+", default=[1e7, 1e8, 1e9])
    ap.add_argument("--periods", type=int, default=16)
    ap.add_argument("--recorded", type=int, default=4)
    ap.add_argument("--twins", type=int, default=2)
    ap.add_argument("--conductivity", type=float, default=2000.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--effects", nargs="+", default=EFFECTS)
    ap.add_argument("--set", nargs="+", default=(), metavar="KEY=VALUE",
                    help="more scene overrides, as drum.py takes them")
    a = ap.parse_args()
    with open(a.scene, "rb") as f:
        scene = tomllib.load(f)
    soft = min(a.moduli)
    runs = {}
    with concurrent.futures.ThreadPoolExecutor(a.jobs) as pool:
        for E in a.moduli:
            folder = os.path.join(a.out, f"{E:g}")
            os.makedirs(folder, exist_ok=True)
            # the bed first (made by the DEM run, shared by its twins)
            runs[E] = [dem(a.scene, scene, folder, E, a.periods, 0, None, a.effects, a.set)]
        for E in a.moduli:
            folder = os.path.join(a.out, f"{E:g}")
            runs[E] += list(pool.map(lambda k: dem(a.scene, scene, folder, E, a.periods, k,
                                                   None, a.effects, a.set),
                                     range(1, a.twins + 1)))
        # the soft DEM's first periods, the recording an extrapolation starts from: the
        # same bed and steps as its long run's (the DEM is deterministic)
        short = dem(a.scene, scene, os.path.join(a.out, f"{soft:g}"), soft, a.recorded, 0,
                    f"recorded{a.recorded}.h5", a.effects, a.set)
    case = ThermalCase(law="paper", conductivity=a.conductivity)
    report = {"conductivity": a.conductivity, "recorded": a.recorded, "moduli": {}}
    for E in a.moduli:
        ens = []
        for path in runs[E]:
            t, T, rec = history(path, case)
            ens.append(times(t, T, rec))
        dem_s = [float(root_attributes(p)["seconds_record"]) for p in runs[E]]
        folder = os.path.join(a.out, f"{soft:g}")
        corrected, seconds = extrapolated(short, a.periods - a.recorded,
                                          ThermalCase(law="paper", conductivity=a.conductivity,
                                                      young=None if E == soft else E),
                                          folder, f"{E:g}")
        row = {"dem_seconds_per_run": float(np.median(dem_s)),
               "extrapolation_seconds": seconds, "times": {},
               "contacts": contact_stats(runs[E][0], a.conductivity),
               "soft_corrected_contacts": contact_stats(runs[soft][0], a.conductivity,
                                                        None if E == soft else E)}
        for key in ens[0]:
            v = np.array([e[key] for e in ens])
            m, sd = float(np.mean(v)), float(np.std(v, ddof=1))
            x = corrected[key]
            row["times"][key] = {"ensemble": v.tolist(), "mean": m, "sd": sd, "corrected": x,
                                 "in_sd": (x - m) / sd if sd > 0 else None}
            print(f"E = {E:.3g} Pa, {key:>7}: DEM and twins {m:.4g} +- {sd:.2g} s; soft "
                  f"recording {'corrected to E' if E != soft else 'as recorded'} {x:.4g} s "
                  f"({(x - m) / m:+.1%}, {(x - m) / sd if sd > 0 else float('nan'):+.1f} sd)")
        (n, h, o), (n0, h0, o0) = row["contacts"], row["soft_corrected_contacts"]
        print(f"E = {E:.3g} Pa: its DEM {n:.1f} contacts a step, summed conductance {h:.4g} W/K, "
              f"median overlap {o:.3g} m; the soft DEM's corrected to it {n0:.1f}, {h0:.4g} W/K, "
              f"{o0:.3g} m")
        print(f"E = {E:.3g} Pa: DEM {row['dem_seconds_per_run']:.3g} s of recording a run "
              f"({a.periods} periods), the corrected extrapolation {seconds:.3g} s")
        report["moduli"][f"{E:g}"] = row
    write_text(os.path.join(a.out, "stiffness.json"), json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
