"""The period boundaries of a recording or an extrapolation, as one kind of
series, and the checks that a file is what it is given as: a complete
extrapolation of a given recording, or a twin of it (another DEM of the
same system).  Units: s, K, m.
"""
from __future__ import annotations

import dataclasses
import json
import os

import numpy as np

from ..errors import FileError
from .extrapolation_file import check_extrapolation
from .recording import open_hdf5


@dataclasses.dataclass
class Series:
    """Temperatures and positions at period boundaries."""
    path: str
    time: np.ndarray         # (K,) s
    temperature: np.ndarray  # (K, N) K
    position: np.ndarray     # (K, N, 3) m
    radius: np.ndarray | None = None     # (N,) m, if the file has them


def load_series(path, made_from=None, twin_of=None):
    """The boundaries of a recording (its full-DEM ``/reference``; in a run
    that died, its whole boundaries) or of a complete extrapolation (its
    ``/periods``).  made_from: a :class:`~extrapolate.files.recording.Recording`
    an extrapolation must have been made from (checked by its identity);
    twin_of: one the file must be a twin of (a recording, another run)."""
    with open_hdf5(path) as f:
        return series_in(f, path, made_from, twin_of)


def series_in(f, path, made_from=None, twin_of=None):
    """:func:`load_series` of the file `path` already open (h5py.File f)."""
    group = "periods" if "periods" in f else "reference" if "reference" in f else None
    if group is None:
        raise FileError(f"{path}: neither /periods (an extrapolation) nor /reference "
                        "(a recording with reference periods)")
    if twin_of is not None:
        _check_twin(f, path, twin_of)
    if made_from is not None and group != "periods":
        raise FileError(f"{path}: a recording of a DEM, not an extrapolation (no "
                        "/periods): give the file `extrapolate run` wrote")
    if group == "periods":
        check_extrapolation(f, path, made_from)
    if "temperature" not in f[group]:
        raise FileError(f"{path}: /{group} has no temperatures (a scene without "
                        "conduction): nothing to compare")
    for name in ("time", "position"):
        if name not in f[group]:
            raise FileError(f"{path}: /{group} has temperatures but no {name} "
                            "(docs/data-contract.md)")
    time = f[group]["time"][:]
    # a recording's boundary counts once its time is written (the last)
    T = f[group]["temperature"][:len(time)]
    if not np.all(T > 0):           # NaN fails too
        k = np.unravel_index(int(np.flatnonzero(~(T > 0))[0]), T.shape)
        raise FileError(f"{path}: /{group}/temperature: temperatures are absolute, "
                        f"finite and > 0 K; got {T[k]} at boundary {k[0]}, "
                        f"particle {k[1]}")
    radius = f["particles/radius"][:] if "particles/radius" in f else None
    return Series(str(path), time, T, f[group]["position"][:len(time)], radius)


#: scene keys a twin may differ by: how it is perturbed, and how long it runs
TWIN_KEYS = ("perturbation", "perturb_at", "twin", "reference_periods")


def check_twin(path, rec):
    """The reference boundary times (s; empty if none) of the twin at
    `path` of the Recording `rec`, refused as :func:`_check_twin` does."""
    with open_hdf5(path) as f:
        _check_twin(f, path, rec)
        return f["reference/time"][()] if "reference/time" in f else np.zeros(0)


def run_id(f, path):
    """What tells one DEM run from another: the recording_id of the open
    file f (at `path`), else its real path."""
    return str(f.attrs.get("recording_id", os.path.realpath(path)))


def refuse_repeated(paths, ids):
    """Refuse twins (at `paths`, their :func:`run_id` `ids`) of which two are
    one DEM run (the same recording_id: one file given twice, or a copy of
    it): each twin counts as one DEM of the ensemble."""
    seen = {}
    for p, key in zip(paths, ids):
        if key in seen:
            raise FileError(f"{p}: the same DEM run as the twin {seen[key]} (the same "
                            "recording_id): give each twin once")
        seen[key] = p


def _check_twin(f, path, rec):
    """Refuse as a twin of the Recording `rec` a file (open h5py.File f)
    that is an extrapolation, `rec` itself (the same recording_id), a twin
    from the state at t1 of another recording (its twin_of), or the
    recording of another scene (where both name theirs: any key but
    TWIN_KEYS of [time] differs)."""
    if "periods" in f:
        raise FileError(f"{path}: an extrapolation, not a twin DEM (a twin is a recording "
                        "of the same scene, perturbed)")
    if str(f.attrs.get("recording_id")) == rec.identity:
        raise FileError(f"{path}: the recording {rec.path} itself (the same recording_id), "
                        "not a twin: a twin is another DEM run")
    of = f.attrs.get("twin_of")
    if of is not None and str(of) != rec.identity:
        raise FileError(f"{path}: a twin from the state at t1 of {f.attrs.get('twin_of_file')} "
                        f"(recording_id {of}), not of {rec.path}")
    _check_same_system(f, path, rec)
    ours, theirs = (scene_keys(text) for text in (rec.scene, str(f.attrs.get("scene", ""))))
    if ours and theirs and ours != theirs:
        key = differing_keys(ours, theirs)[0]
        raise FileError(f"{path}: the recording of another scene than {rec.path} ({key} = "
                        f"{theirs.get(key)!r}, not {ours.get(key)!r}): a twin is the same "
                        "scene, perturbed")


def _check_same_system(f, path, rec):
    """Refuse as a twin of `rec` a file (open h5py.File f) of other
    particles, another DEM step or another wall: what a twin shares with
    its recording whether or not either names its scene."""
    def differs(what, theirs, ours):
        raise FileError(f"{path}: not a twin of {rec.path}: its {what} is {theirs}, not "
                        f"{ours} (a twin is the same system, perturbed)")
    n = f["particles/radius"].shape[0] if "particles/radius" in f else None
    if n != rec.n:
        differs("particle count", n, rec.n)
    for name, ours in (("radius", rec.radius), ("mass", rec.mass),
                       ("heat_capacity", rec.heat_capacity),
                       ("conductivity", rec.conductivity)):
        theirs = f[f"particles/{name}"][()] if f"particles/{name}" in f else None
        if ours is not None and (theirs is None or not np.array_equal(theirs, ours)):
            differs(f"/particles/{name}", "absent" if theirs is None else "another",
                    "the recording's")
    for name, ours in (("dt", rec.dt), ("wall_temperature", rec.wall_temperature),
                       ("wall_conductivity", rec.wall_conductivity)):
        theirs = f.attrs.get(name)
        theirs = None if theirs is None else float(theirs)
        if theirs != ours:
            differs(f"attribute {name}", theirs, ours)


def differing_keys(ours, theirs):
    """The keys, sorted, whose values differ between two scene_keys dicts
    (a key one lacks differs)."""
    return sorted(k for k in set(ours) | set(theirs) if ours.get(k) != theirs.get(k))


def scene_keys(text, ignored=TWIN_KEYS):
    """{section.key: value} of a recording's scene (drum.py's JSON) but the
    `ignored` keys of [time] and the derived values; {} if it names none."""
    try:
        scene = json.loads(text)
    except ValueError:
        return {}
    if not isinstance(scene, dict) or "scene" not in scene:
        return {}
    return {f"{section}.{k}": v for section, keys in scene.items() if section != "derived"
            and isinstance(keys, dict) for k, v in keys.items()
            if not (section == "time" and k in ignored)}
