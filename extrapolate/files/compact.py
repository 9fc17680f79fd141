"""A recording of the full format rewritten compact: its overlaps coded
(:mod:`extrapolate.files.overlap_code`), its conductances left to its law,
its contact rows compressed; everything else copied as it is.

The conductances a compact recording's reader computes are its law's of
the overlaps rounded to the quantum; :func:`compact` refuses a recording
whose stored conductances are not that law's (to `RTOL`), whose extrapolation
would change.
"""
from __future__ import annotations

import json
import os

import numpy as np

from ..errors import RecordingError
from ..method.conductance import LAWS, conductance
from .outputs import refuse_overwrite, replacing
from .recording import CODED, open_hdf5, read_recording
from .recording_writer import RecordingWriter

#: the stored conductances and the law's of the overlaps rounded to the
#: quantum agree to this, relatively (the quantum's own effect: at most
#: q / 2d for YADE's law, 2.5e-9 for touching spheres; about q / overlap for
#: Kern's)
RTOL = 1e-6


def recording_law(path, attrs):
    """The law a recording's conductances are of: its root attribute
    conductance_law, else its scene's thermal.conductance_law."""
    law = attrs.get("conductance_law")
    if law is None:
        try:
            law = json.loads(str(attrs.get("scene", "")))["thermal"]["conductance_law"]
        except (ValueError, KeyError, TypeError):
            raise RecordingError(f"{path}: names no conductance law (root attribute "
                                 "conductance_law, or its scene's thermal.conductance_law): "
                                 "its conductances cannot be left to one") from None
    if str(law) not in LAWS:
        raise RecordingError(f"{path}: conductance law {law!r} is none of {', '.join(LAWS)}")
    return str(law)


def compact(source, out, chunk_samples=4096, progress=None, quantum=None):
    """Write `out`: the recording `source` compact.  chunk_samples: the
    contact samples rewritten at a time (memory bounded by them); quantum:
    m (None: the writer's default).  Returns (bytes of source, bytes of
    out)."""
    refuse_overwrite([source], [out])
    rec = read_recording(source)
    with open_hdf5(source) as f:
        if CODED in f:
            raise RecordingError(f"{source}: already compact (/record/contacts/overlap_code)")
        if not rec.thermal:
            raise RecordingError(f"{source}: no contact rows (a recording for motion only): "
                                 "nothing to make compact")
        if not rec.complete:
            raise RecordingError(f"{source}: incomplete (its DEM died before t1)")
        if not rec.has_overlap:
            raise RecordingError(f"{source}: no /record/contacts/overlap: the conductances "
                                 "of a compact recording are computed from the overlaps")
        law = recording_law(source, f.attrs)
        with replacing(out) as tmp:
            _write(f, rec, tmp, law, chunk_samples, progress, quantum)
    return os.path.getsize(source), os.path.getsize(out)


def _write(f, rec, tmp, law, chunk_samples, progress, quantum):
    particles = {k: v[()] for k, v in f["particles"].items()}
    wall = "/record/wall" in f
    if wall and not rec.has_wall_overlap:
        raise RecordingError(f"{rec.path}: no /record/wall/overlap, which a compact "
                             "recording's wall rows hold")
    w = RecordingWriter(tmp, particles, {k: v for k, v in f.attrs.items()
                                         if k not in ("recording_id", "complete")},
                        rec.x0, rec.T0, reference="/reference/time" in f,
                        dem_temperatures=rec.T1 is not None, wall=wall, law=law,
                        quantum=quantum)
    try:
        w.f.attrs["recording_id"] = f.attrs.get("recording_id", rec.identity)
        w.f.attrs["compacted_from"] = rec.path
        times = rec.sample_time
        for s in range(0, len(times), chunk_samples):
            e = min(len(times), s + chunk_samples)
            a, b = int(rec.offsets[s]), int(rec.offsets[e])
            sample, i, j, h = rec.contacts(a, b)
            overlap = rec.overlaps(a, b)
            mine = conductance(rec.radius[i], rec.radius[j], rec.conductivity[i],
                               rec.conductivity[j], np.rint(overlap / w.quantum) * w.quantum,
                               law)
            bad = np.flatnonzero(~np.isclose(mine, h, rtol=RTOL, atol=0))
            if len(bad):
                raise RecordingError(f"{rec.path}: /record/contacts/conductance: row "
                                     f"{a + bad[0]}: {h[bad[0]]!r} W/K, not the {law} law's "
                                     f"{mine[bad[0]]!r} W/K of its overlap: only a recording "
                                     "whose conductances are its law's can be compact")
            rows = None
            if wall:
                wa, wb = int(rec.wall_offsets[s]), int(rec.wall_offsets[e])
                rows = tuple(f[f"/record/wall/{k}"][wa:wb] for k in ("sample", "i",
                                                                       "conductance",
                                                                       "overlap"))
            w.add_samples(times[s:e], sample, i, j, None, overlap, rows)
            if progress:
                progress(e, len(times))
        for name, add in (("positions", w.add_position), ("boundaries", w.add_boundary),
                          ("reference", w.add_reference)):
            group = f"/record/{name}" if name != "reference" else "/reference"
            if group not in f:
                continue
            t = f[f"{group}/time"][()]
            for m in range(len(t)):
                T = (f[f"{group}/temperature"][m] if f"{group}/temperature" in f else None)
                add(t[m], f[f"{group}/position"][m], *(() if name == "positions" else (T,)))
        w.set_t1(rec.x1, rec.T1)
        for group in ("/", "/record"):          # anything else the file holds, as it is
            for name in f[group]:
                if f"{group}/{name}" not in w.f:
                    f.copy(f[group][name], w.f[group], name)
    except BaseException:
        w.f.close()
        raise
    w.close()
