"""What a refactor must keep: 12 YADE runs of the tiny drum and the
extrapolate commands on their recordings, and a manifest of every output.

    /usr/bin/python3 tools/baseline.py OUTDIR            # runs, then OUTDIR/manifest.json
    /usr/bin/python3 tools/baseline.py OUTDIR --dem-from BASE   # the DEM's files of BASE reused
    /usr/bin/python3 tools/baseline.py --compare A B     # two manifests (or their folders)
    /usr/bin/python3 tools/baseline.py --manifest-only OUTDIR   # its manifest written again

The runs (about 10 min here): 12 DEM runs of the tiny drum. Its spun-up
bed; from it the recording (4 recorded periods, 1 reference period, the
state at t1 saved), a twin from that state, a twin perturbed at t0, and
eight variations of the scene (sample factor, law, conductivity, uniform
T(t0) with a heated shell, mechanics only, position pace, one period, a
shorter period; the law, the conductivity and mechanics only spin up a
bed of their own). Then `run` (the default, the exact scheme, another law,
a sample factor), `compare`, `heating`, `check`, `sweep` and `vtk` on
them.  OUTDIR must not exist (nothing is written over).

The manifest holds, per output file, a SHA-256 of every HDF5 dataset (its
dtype, shape and bytes) and every attribute, of every JSON value and CSV
cell, and of other files' bytes; left out, because they differ between
two runs of the same code: wall-clock seconds, ids drawn at random, host
names; absolute paths are written relative to OUTDIR and the repository.
`--compare` prints what differs and exits 1 if anything does.
"""
import argparse
import csv
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PY = "/usr/bin/python3"
TINY = os.path.join(ROOT, "scenes", "tiny.toml")
DRUM = os.path.join(ROOT, "yade_scripts", "drum.py")
SHORT = ["time.recorded_periods=2", "time.reference_periods=1"]
FOUR = ["time.recorded_periods=4", "time.reference_periods=1"]     # enough for `check`
#: name: (overrides, extra file arguments) of drum.py runs from the bed
VARIANTS = {
    "recording": (FOUR, ["save_t1={d}/t1.xml.bz2"]),
    "twin_t1": (FOUR + ["time.perturbation=1e-7", 'time.perturb_at="t1"', "time.twin=1"],
                ["from_t1={d}/t1.xml.bz2"]),
    "twin_t0": (SHORT + ["time.perturbation=1e-7", 'time.perturb_at="t0"'], []),
    "every10": (SHORT + ["time.sample_every=10"], []),
    "kern": (SHORT + ['thermal.conductance_law="kern"'], []),
    "k10": (SHORT + ["particles.conductivity=10.0"], []),
    "wall": (SHORT + ['scene.effects=["gravity","rotation","rolling_resistance","conduction",'
                      '"wall_conduction"]', 'thermal.initial="uniform"',
                      "wall.temperature=60.0", "wall.conductivity=100.0"], []),
    "motion": (SHORT + ['scene.effects=["gravity","rotation","rolling_resistance"]'], []),
    "positions50": (SHORT + ["time.position_every=50"], []),
    "one_period": (["time.recorded_periods=1", "time.reference_periods=0"], []),
    "tau005": (SHORT + ["time.tau=0.05"], []),
}
#: variants whose scene spins up another bed than the tiny drum's: their bed files
OWN_BED = {"kern": "bed_kern", "k10": "bed_k10", "motion": "bed_motion"}
#: attribute and field names whose values differ between two runs of the same code
VOLATILE = ("seconds", "timing", "recording_id", "twin_of", "run", "created", "host", "elapsed",
            "wall_clock", "steps_per_s", "gain", "pace")

#: printed lines that hold wall-clock seconds (compare's cost table, the gains)
TIMING_LINES = ("gain", "cost for", "until t1  ", "pairing  ", "collision table  ",
                "one period  ", "total, ")


def volatile(name):
    return any(v in name.lower() for v in VOLATILE)


def yade_run(d, name, overrides, extra):
    # a variant that changes the spun-up bed (scene.bed_key) makes its own
    bed = [] if name == "twin_t1" else [f"bed={d}/{OWN_BED.get(name, 'bed')}.xml.bz2"]
    args = ["yade", "-n", "-x", DRUM, TINY, f"{d}/{name}.h5", *bed, *overrides,
            *(a.format(d=d) for a in extra)]
    print(f"[baseline] {name}", flush=True)
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, cwd=ROOT)


def extrapolate(d, *args, stdout=None):
    print(f"[baseline] extrapolate {' '.join(args)}", flush=True)
    out = subprocess.run([PY, "-m", "extrapolate", *args], check=True, cwd=ROOT,
                         stdout=subprocess.PIPE, text=True).stdout
    if stdout:
        with open(os.path.join(d, stdout), "w") as f:
            f.write(out)


def dem_files():
    """The files the DEM runs make (beds, the state at t1, recordings)."""
    return (["bed.xml.bz2", "t1.xml.bz2"] + [f"{b}.xml.bz2" for b in OWN_BED.values()]
            + [f"{name}.h5" for name in VARIANTS])


def dem_runs(d, dem_from=None):
    """The DEM runs into the new folder d, or their files copied from the
    baseline folder `dem_from` (for a change that leaves the YADE side as
    it was: the DEM files are then the same by construction)."""
    os.makedirs(d)
    if dem_from:
        for name in dem_files():
            shutil.copy2(os.path.join(dem_from, name), os.path.join(d, name))
        print(f"[baseline] the DEM's files copied from {dem_from}", flush=True)
        return
    subprocess.run(["yade", "-n", "-x", DRUM, TINY, f"bed={d}/bed.xml.bz2"], check=True,
                   stdout=subprocess.DEVNULL, cwd=ROOT)
    for name, (overrides, extra) in VARIANTS.items():
        yade_run(d, name, overrides, extra)


def extrapolate_runs(d):
    rec = f"{d}/recording.h5"
    q = ["--quiet", "--periods", "20"]
    extrapolate(d, "run", rec, "-o", f"{d}/e.h5", *q)
    extrapolate(d, "run", rec, "-o", f"{d}/e_exact.h5", "--scheme", "exact", *q)
    extrapolate(d, "run", rec, "-o", f"{d}/e_kern.h5", "--law", "kern", *q)
    extrapolate(d, "run", f"{d}/every10.h5", "-o", f"{d}/e_n10.h5", "--sample-factor", "2", *q)
    extrapolate(d, "run", f"{d}/wall.h5", "-o", f"{d}/e_wall.h5", *q)
    extrapolate(d, "compare", rec, f"{d}/e.h5", "--twin", f"{d}/twin_t1.h5",
                "--report", f"{d}/compare.json", stdout="compare.txt")
    extrapolate(d, "heating", f"{d}/wall.h5", f"{d}/e_wall.h5", stdout="heating.txt")
    extrapolate(d, "check", rec, "--json", stdout="check.json")
    extrapolate(d, "sweep", rec, "-o", f"{d}/sweep", "--conductivity", "10", "100",
                "--periods", "10")
    extrapolate(d, "vtk", f"{d}/e.h5", f"{d}/vtk", "--quiet")


# ---------------------------------------------------------------- manifest

def digest(value):
    a = np.asarray(value)
    if a.dtype.kind == "O":
        a = np.array([str(v) for v in a.ravel()])
    h = hashlib.sha256(f"{a.dtype.str}{a.shape}".encode())
    h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:16]


def local(text, d):
    """Absolute paths in `text` made relative to OUTDIR and the repository
    (of the scenes and scripts)."""
    text = text.replace(os.path.abspath(d), "{OUTDIR}")
    # any checkout's scenes (the code before a change runs from a worktree)
    text = re.sub(r"/[^\s\"']*/(scenes|yade_scripts)/", r"{ROOT}/\1/", text)
    # the beds and state a recording names, also when copied (--dem-from)
    return re.sub(r"/[^\s\"']*/((bed\w*|t1)\.xml\.bz2)", r"{OUTDIR}/\1", text)


def hdf5_entries(path, d):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            for k, v in obj.attrs.items():
                if not volatile(k):
                    out[f"{name}@{k}"] = digest(local(v, d) if isinstance(v, str) else v)
            if isinstance(obj, h5py.Dataset):
                out[name] = digest(obj[()])
        visit("/", f)
        f.visititems(visit)
    return out


def json_entries(value, d, prefix=""):
    if isinstance(value, dict):
        return {k2: v2 for k, v in value.items() if not volatile(str(k))
                for k2, v2 in json_entries(v, d, f"{prefix}/{k}").items()}
    if isinstance(value, list):
        return {k2: v2 for i, v in enumerate(value)
                for k2, v2 in json_entries(v, d, f"{prefix}[{i}]").items()}
    return {prefix: digest(local(value, d) if isinstance(value, str) else value)}


def entries(path, d):
    if path.endswith(".h5"):
        return hdf5_entries(path, d)
    if path.endswith(".json"):
        with open(path) as f:
            return json_entries(json.load(f), d)
    if path.endswith(".csv"):
        with open(path, newline="") as f:
            return {f"[{i}]/{k}": digest(local(v, d)) for i, row in enumerate(csv.DictReader(f))
                    for k, v in row.items() if not volatile(k)}
    if path.endswith(".txt"):                  # the printed report: timings left out
        with open(path) as f:
            return {f"line {i}": digest(local(line, d)) for i, line in enumerate(f)
                    if not any(w in line for w in TIMING_LINES)}
    if path.endswith(".xml.bz2"):
        return {}                              # YADE's saved states: their runs' files say it
    with open(path, "rb") as f:
        return {"bytes": hashlib.sha256(f.read()).hexdigest()[:16]}


def manifest(d):
    out = {}
    for folder, _, names in os.walk(d):
        for n in sorted(names):
            p = os.path.join(folder, n)
            if n != "manifest.json":
                out[os.path.relpath(p, d)] = entries(p, d)
    return out


def load_manifest(path):
    """The manifest `path`, or the one in the folder `path`."""
    with open(os.path.join(path, "manifest.json") if os.path.isdir(path) else path) as f:
        return json.load(f)


def compare(a, b):
    A, B = load_manifest(a), load_manifest(b)
    bad = [f"only in {a if f in A else b}: {f}" for f in sorted(set(A) ^ set(B))]
    for f in sorted(set(A) & set(B)):
        for k in sorted(set(A[f]) | set(B[f])):
            if A[f].get(k) != B[f].get(k):
                bad.append(f"{f}: {k} differs")
    print("\n".join(bad) if bad else
          f"identical: {len(A)} files, {sum(map(len, A.values()))} datasets, attributes "
          "and values")
    return 1 if bad else 0


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("outdir", nargs="?")
    p.add_argument("--compare", nargs=2, metavar=("A", "B"))
    p.add_argument("--dem-from", metavar="DIR",
                   help="copy the DEM runs' files from the baseline folder DIR instead of "
                        "running YADE (a change to the extrapolate side only)")
    p.add_argument("--manifest-only", action="store_true",
                   help="write the manifest of an OUTDIR made before (no runs)")
    args = p.parse_args()
    if args.compare:
        return compare(*args.compare)
    if args.manifest_only:
        if not os.path.isdir(args.outdir or ""):
            p.error("--manifest-only needs an OUTDIR made before")
    elif not args.outdir or os.path.exists(args.outdir):
        p.error("give an OUTDIR that does not exist yet")
    else:
        if args.dem_from and not os.path.isdir(args.dem_from):
            p.error(f"--dem-from {args.dem_from}: no such folder")
        dem_runs(args.outdir, args.dem_from)
        extrapolate_runs(args.outdir)
    with open(os.path.join(args.outdir, "manifest.json.part"), "w") as f:
        json.dump(manifest(args.outdir), f, indent=1, sort_keys=True)
    os.replace(os.path.join(args.outdir, "manifest.json.part"),
               os.path.join(args.outdir, "manifest.json"))
    print(f"[baseline] wrote {args.outdir}/manifest.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
