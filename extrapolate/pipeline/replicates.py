"""Replicates of a scene recorded side by side (docs/trust.md section 18).

Replicate 0 is the scene as it is: its t1 is where the answer starts, its
reference periods and twins are the answer's.  Replicate k >= 1 loads the
same spun-up bed, is moved by `perturbation` m (its own random vector k),
runs `decorrelate` periods of tau, and records its own periods from there
(none after them): measured on the tiny drum, three periods make them
independent samples of the flow's; with lifters, as many more as turn the
drum by whole lifter spacings (the seams pair beds at one angle).  Each is one YADE process
(``yade -n -x yade_scripts/drum.py``), `workers` at a time on this machine
or on a Dask cluster; each recording of the data contract appears under its
name when complete.  Pool them: ``extrapolate run DIR/replicate0.h5
DIR/replicate1.h5 ...``.
"""
from __future__ import annotations

import collections
import os
import subprocess
import time

from ..dem import bed_geometry, scene as scenes
from ..errors import RecordingError, SettingError
from ..files.recording import root_attributes
from ..files.series import differing_keys, scene_keys
from ..parallel import dask_mapper, mapper

#: the toolkit's scene script
DRUM = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(
    __file__)))), "yade_scripts", "drum.py")
#: periods of tau a replicate runs from the moved bed before its t0
DECORRELATE = 3
#: m, how far every particle of a replicate's bed is moved
PERTURBATION = 1e-7

#: one replicate to record: its recording's path, the YADE argv that
#: records it, and its scene (JSON text, as the recording stores it)
Replicate = collections.namedtuple("Replicate", "path argv scene")


def yade_command(scene, out, *args):
    """The argv of one run of the scene script."""
    return ["yade", "-n", "-x", DRUM, str(scene), *([str(out)] if out else []), *map(str, args)]


def commands(scene, folder, count, decorrelate=None, perturbation=PERTURBATION,
             overrides=()):
    """[Replicate(path, argv, scene)] of replicates 0..count-1 of `scene` into
    `folder`, from its spun-up bed folder/bed.xml.bz2; overrides: scene
    settings section.key=value given to every one; decorrelate: periods
    (None: the fewest from DECORRELATE on that turn the drum by whole
    lifter spacings, dem.bed_geometry.decorrelation).  The replicates'
    scene is checked here (SceneError, one line), before any DEM."""
    if count < 2:
        raise SettingError("count", f"{{setting}} {count}: replicates side by side are 2 or more")
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise SettingError("outdir", f"{{setting}} {folder}: a file, not a folder (the bed and "
                           "the replicates go into a folder of their own)")
    first = scenes.load(scene, _parsed(overrides))     # replicate 0's scene, checked
    if decorrelate is None:
        decorrelate = bed_geometry.decorrelation(first, DECORRELATE)
        if decorrelate is None:
            raise SettingError("decorrelate", "{setting}: no number of periods up to 1000 turns "
                               "this drum by whole lifter spacings: give one")
    if decorrelate < 1:
        raise SettingError("decorrelate", f"{{setting}} {decorrelate} periods: a replicate "
                           "runs at least one period from its moved bed before t0 (3 make its "
                           "periods independent samples, docs/trust.md section 18)")
    if not perturbation > 0:
        raise SettingError("perturbation", f"{{setting}} {perturbation} m: a replicate's bed is "
                           "moved by a length > 0")
    bed = os.path.join(folder, "bed.xml.bz2")
    out = []
    for k in range(count):
        path = os.path.join(folder, f"replicate{k}.h5")
        moved = [] if k == 0 else [f"time.perturbation={perturbation}", 'time.perturb_at="bed"',
                                   f"time.twin={k}", f"time.decorrelate={decorrelate}",
                                   "time.reference_periods=0"]
        sc = first if k == 0 else scenes.load(scene, _parsed([*overrides, *moved]))  # checked
        out.append(Replicate(path, yade_command(scene, path, f"bed={bed}", *overrides, *moved),
                             scenes.to_json(sc)))
    return out


def _parsed(settings):
    """{section.key: value} of command-line scene settings section.key=value,
    parsed as drum.py parses them (scene.parse_value)."""
    given = {}
    for o in settings:
        key, sep, value = o.partition("=")
        if not sep:
            raise SettingError("set", f"{{setting}} {o!r}: expected section.key=value")
        given[key] = scenes.parse_value(value)
    return given


def _refuse_kept(replicate):
    """RecordingError where the recording kept at replicate.path is not the
    one this command records there (another scene, settings or replicate
    number: a folder of another run; a file that is no HDF5 named so)."""
    stored = str(root_attributes(replicate.path).get("scene", ""))
    ours, theirs = scene_keys(replicate.scene, ()), scene_keys(stored, ())
    keys = differing_keys(ours, theirs)
    if keys:
        raise RecordingError(f"{replicate.path}: there from another run: its scene's {keys[0]} "
                             f"is {theirs.get(keys[0])!r}, not {ours.get(keys[0])!r}"
                             f"{f' (and {len(keys) - 1} more)' if len(keys) > 1 else ''}: "
                             "remove it or record into another folder")


def _run(job):
    """Run one command, its output into its log; (path, status, seconds)."""
    path, argv, log = job
    t = time.monotonic()
    with open(log, "w") as f:
        status = subprocess.run(argv, stdout=f, stderr=subprocess.STDOUT).returncode
    return path, status, time.monotonic() - t


def record(scene, folder, count, workers=1, scheduler=None, decorrelate=None,
           perturbation=PERTURBATION, overrides=(), progress=print):
    """Record `count` replicates of `scene` into `folder` (made if missing):
    the spun-up bed once (folder/bed.xml.bz2, loaded if there), then the
    replicates `workers` at a time (or on the Dask cluster at `scheduler`,
    whose workers see this folder and this checkout at the same paths),
    each logged in folder/replicateK.log; a recording already complete is
    kept (run the command again after a failure: only what is missing
    runs), one of another scene or settings refused (RecordingError, before
    any DEM).  Returns their paths, replicate 0 first; ChildProcessError naming
    the log of a DEM that failed."""
    jobs = commands(scene, folder, count, decorrelate, perturbation, overrides)
    kept = [r for r in jobs if os.path.exists(r.path)]
    for r in kept:
        _refuse_kept(r)
    os.makedirs(folder, exist_ok=True)
    bed = os.path.join(folder, "bed.xml.bz2")
    if not os.path.exists(bed):
        progress(f"[replicates] the spun-up bed, once: {bed}")
        _, status, seconds = _run((bed, yade_command(scene, None, f"bed={bed}", *overrides),
                                   os.path.join(folder, "bed.log")))
        if status:
            raise ChildProcessError(f"the spun-up bed failed (status {status}): see "
                                    f"{os.path.join(folder, 'bed.log')}")
    todo = [(r.path, r.argv, r.path[:-3] + ".log") for r in jobs if r not in kept]
    for r in kept:
        progress(f"[replicates] {r.path}: there, kept")
    start, failed = time.monotonic(), []
    with mapper(workers, fresh=True) if scheduler is None else dask_mapper(scheduler) as map_:
        for done, (path, status, seconds) in enumerate(map_(_run, todo), 1):
            progress(f"[replicates] {done}/{len(todo)} {path}: "
                     + (f"{seconds:.1f} s" if status == 0 else f"failed (status {status})")
                     + f", {time.monotonic() - start:.1f} s so far")
            if status:
                failed.append(path[:-3] + ".log")
    if failed:
        raise ChildProcessError(f"{len(failed)} replicate DEM(s) failed: see {', '.join(failed)} "
                                "(run the command again: the complete ones are kept)")
    return [r.path for r in jobs]
