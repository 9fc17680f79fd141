"""A spun-up bed saved once and shared by several runs (twins, thermal cases).

A bed is YADE's own saved scene (``O.save``) with three tags: what made it
(`key`: any string, e.g. the scene's settings that act before t0), the
sphere ids and the wall-clock seconds it took.  Every run, the one that made
it included, goes on from the loaded file: a loaded bed is reproducible to
the bit, but is not the state a run held in memory (3.5e-4 m apart after
3,000 tiny-drum steps).  Save the mechanical bed: YADE's heat engine
re-applies its particleT0 on the first step after a load
(:func:`~extrapolate.dem.start_heat` sets the temperatures after it).
"""
from __future__ import annotations

import json
import os

from yade import O

from ..errors import BedMismatch
from .engines import after_load


def save_bed(path, key, sids, seconds):
    """Save the scene now to `path` (under a temporary name in its folder,
    then renamed), tagged with `key`, the sphere ids and `seconds` (s of
    wall clock it took to make), and load it back."""
    O.tags["bed_key"], O.tags["sphere_ids"] = key, json.dumps([int(i) for i in sids])
    O.tags["bed_seconds"] = repr(float(seconds))
    save_scene(path)
    O.load(path)


def save_scene(path):
    """O.save to `path`, under a temporary name in its folder, then renamed:
    the file appears whole or not at all.  Raises OSError if its folder is
    gone: YADE's O.save into a missing folder writes nothing and raises
    nothing for .bz2 and .bin names (measured: YADE 2023.02), and on a whole
    drum's scene did not return in 15 min."""
    folder = os.path.dirname(os.path.abspath(path))
    if os.path.isdir(path):
        raise IsADirectoryError(f"{path} is a folder: give the scene's file name")
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"{folder}: no such folder")
    tmp = os.path.join(folder, f".{os.getpid()}.{os.path.basename(path)}")
    O.save(tmp)
    if not os.path.isfile(tmp):
        raise OSError(f"YADE wrote no {tmp}")
    os.replace(tmp, path)


def load_scene(path, what="a scene"):
    """O.load(path), or ValueError in one line naming `path` when it is
    missing or not a scene YADE saved (YADE raises RuntimeError,
    MemoryError, ... with its own words); `what` says what it was to be."""
    if os.path.isdir(path):
        raise ValueError(f"{path}: a folder, not {what} saved by YADE (O.save): give its file")
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such file ({what} saved by YADE, O.save)")
    try:
        O.load(path)
    except Exception as e:                    # YADE's error types vary with the damage
        raise ValueError(f"{path}: not {what} YADE can load (truncated, or another kind of "
                         f"file: {type(e).__name__} {e})".replace(" )", ")")) from None


def load_bed(path, key):
    """Load the bed at `path`; returns (sphere ids, seconds it took to make).
    Raises BedMismatch unless it was saved with this `key` (ValueError for
    a file that is no saved scene)."""
    load_scene(path, "a spun-up bed")
    after_load()
    try:
        saved = O.tags["bed_key"]
    except KeyError:                      # a scene file saved otherwise
        saved = None
    if saved != key:
        raise BedMismatch(f"{path} holds the bed of another scene (delete it to make this "
                          "scene's)")
    return json.loads(O.tags["sphere_ids"]), float(O.tags["bed_seconds"])
