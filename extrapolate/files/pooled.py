"""Recordings of one scene made side by side, pooled into one Recording
whose recorded periods are all of theirs (docs/trust.md sections 18, 19).

Replicates of a scene (``extrapolate replicates``: the spun-up bed moved
and run a few periods before each one's t0) record periods that are
independent samples of the flow's.  :func:`pool` chains them: the periods
of the others first, in the order given, then those of the first, the
recording's own, whose end is t1 (its T(t1), its reference periods, its
twins and its identity).  Between two replicates is a seam: the end of
one's last period and the start of the next's first are two states, paired
as the chain pairs any two of its tables (:meth:`Recording.end_position`).
The pooled time axis ends at the first's t1, its periods of one tau each
from t0 = t1 - R tau; the rows stay in their files.
"""
from __future__ import annotations

import dataclasses
import json

import numpy as np

from ..errors import RecordingError
from .recording import TIME_TOLERANCE, read_recording
from .series import differing_keys, scene_keys

#: time keys in which replicates of one scene may differ: how long each
#: records, whether it runs reference periods, and how it was moved apart
POOLED_KEYS = ("recorded_periods", "reference_periods", "perturbation", "perturb_at", "twin",
               "decorrelate")


def read_pooled(paths):
    """The Recording of the recordings at `paths` pooled (:func:`pool`),
    each read and checked with its rows; the one recording at a single path."""
    return pool([read_recording(p) for p in paths])


def pool(recordings):
    """One Recording of the recorded periods of `recordings` (Recordings of
    one scene, read with their rows, each complete): the others' first, in
    the order given, then the first's own, which ends at its t1.  Refuses
    (RecordingError, one line naming the file) another scene or system, an
    incomplete recording, one given twice."""
    main, others = recordings[0], list(recordings[1:])
    if not others:
        return main
    seen = {}
    for rec in recordings:
        if rec.identity in seen:
            raise RecordingError(f"{rec.path}: the same recording as {seen[rec.identity]} (the "
                                 "same recording_id): give each replicate once")
        seen[rec.identity] = rec.path
        if not rec.complete:
            raise RecordingError(f"{rec.path}: incomplete (its DEM died before the end): "
                                 "only complete recordings are pooled")
        if rec.thermal and rec.offsets is None:
            raise ValueError(f"{rec.path}: read without its rows (read_recording(rows=True) "
                             "finds the samples' rows a pooled recording reads)")
    for rec in others:
        _refuse_other(main, rec)
    for rec in recordings:
        _refuse_angle(rec)
    parts = others + [main]
    R = sum(p.recorded_periods for p in parts)
    t0 = main.t1 - R * main.tau
    x, T, seams, times = [], [], {}, []
    offsets, wall = [np.zeros(1, np.int64)], [np.zeros(1, np.int64)]
    first = 0
    for k, p in enumerate(parts):
        if k:
            before = parts[k - 1]
            seams[first] = (before.x1, before.T1)
        x += [p.boundary_position(q) for q in range(p.recorded_periods)]
        T += [p.boundary_temperature(q) for q in range(p.recorded_periods)]
        if p.sample_time is not None:
            times.append(p.sample_time - p.t0 + t0 + first * main.tau)
            offsets.append(p.offsets[1:] + offsets[-1][-1])
            if p.wall_offsets is not None:
                wall.append(p.wall_offsets[1:] + wall[-1][-1])
        first += p.recorded_periods
    thermal = main.sample_time is not None
    known = all(t is not None for t in T)
    return dataclasses.replace(
        main, t0=t0, x0=x[0], T0=T[0], recorded_periods=R, inner_x=np.array(x[1:]),
        inner_T=np.array(T[1:]) if known and main.thermal else None,
        sample_time=np.concatenate(times) if thermal else None,
        offsets=np.concatenate(offsets) if thermal else None,
        wall_offsets=np.concatenate(wall) if main.wall_offsets is not None else None,
        n_contact_rows=sum(p.n_contact_rows for p in parts),
        n_wall_rows=sum(p.n_wall_rows for p in parts), parts=tuple(parts), seams=seams)


def _refuse_other(main, rec):
    """RecordingError where `rec` is not a replicate of `main`: other
    particles, DEM step, sampling, period, wall or heat engine, or a scene
    that differs in more than POOLED_KEYS."""
    def differs(what, theirs, ours):
        raise RecordingError(f"{rec.path}: not a replicate of {main.path}: its {what} is "
                             f"{theirs}, not {ours} (recordings pooled are of one scene)")
    if rec.n != main.n:
        differs("particle count", rec.n, main.n)
    for name in ("radius", "mass", "heat_capacity", "conductivity", "material"):
        a, b = getattr(rec, name), getattr(main, name)
        if (a is None) != (b is None) or (a is not None and not np.array_equal(a, b)):
            differs(f"/particles/{name}", "another", "the first's")
    for name in ("dt", "sample_every", "wall_temperature", "wall_conductivity", "thermal",
                 "has_overlap", "has_wall_overlap"):
        if getattr(rec, name) != getattr(main, name):
            differs(name, getattr(rec, name), getattr(main, name))
    if abs(rec.tau - main.tau) > TIME_TOLERANCE * main.tau:
        differs("period tau", f"{rec.tau} s", f"{main.tau} s")
    if (rec.T1 is None) != (main.T1 is None):
        differs("T(t1)", "absent" if rec.T1 is None else "recorded",
                "absent" if main.T1 is None else "recorded")
    ours, theirs = (scene_keys(r.scene, POOLED_KEYS) for r in (main, rec))
    if ours and theirs and ours != theirs:
        key = differing_keys(ours, theirs)[0]
        differs(f"scene's {key}", repr(theirs.get(key)), repr(ours.get(key)))


def _refuse_angle(rec):
    """RecordingError where a replicate of a drum with lifters starts or
    ends with them at another angle than the others (its decorrelation or
    its recorded periods not whole lifter spacings: its seams would pair
    two beds at two angles)."""
    try:
        scene = json.loads(rec.scene)
        lifters, tau = int(scene["drum"].get("lifters", 0) or 0), float(scene["time"]["tau"])
    except (ValueError, KeyError, TypeError, AttributeError):
        return                       # a scene that names no drum: nothing to check
    for what, periods in (("decorrelation", scene["time"].get("decorrelate", 0)),
                          ("recorded periods", rec.recorded_periods)):
        turns = periods * tau * lifters
        if abs(turns - round(turns)) > 1e-9:
            raise RecordingError(f"{rec.path}: {periods} periods of {tau} rotations (its {what})"
                                 f" turn the drum by {periods * tau:g} rotations, not a "
                                 f"whole number of its {lifters} lifters' spacing: pooled, its "
                                 "seams would pair beds with the lifters at two angles")


def paths_of(recording):
    """[path, ...]: a recording's path, or the paths of recordings to pool
    (the first's own periods last)."""
    if isinstance(recording, (str, bytes)) or hasattr(recording, "__fspath__"):
        return [recording]
    return list(recording)


def recording_of(recording):
    """A Recording with its rows: `recording` itself (read again from its
    file where it was read without them), or read from its path, or pooled
    from several paths (:func:`read_pooled`)."""
    if hasattr(recording, "recorded_periods"):
        return (read_recording(recording.path) if recording.thermal
                and recording.offsets is None else recording)
    return read_pooled(paths_of(recording))
