"""Recording files, written: incrementally and crash-safely, by a DEM run.

Writing is crash-safe: :class:`RecordingWriter` creates every dataset up front,
then switches the file to HDF5 single-writer/multiple-reader (SWMR) mode, in
which the library keeps the file readable whatever moment the writer dies at.
A contact sample becomes visible only when ``/record/sample_time`` grows, and
that happens after its contact rows are written, so a reader that cuts the
contact rows at the last complete sample (as
:func:`~extrapolate.files.recording.read_recording` does) never sees half a
sample.  ``complete`` turns true only in :meth:`RecordingWriter.close`.
"""
from __future__ import annotations

import os
import shutil
import uuid

import h5py
import numpy as np

from ..method.conductance import LAWS
from . import overlap_code
from .outputs import replacing
from .recording import T1_TEMPERATURE, UNITS, open_hdf5

#: readable by any HDF5 library (deflate level 4: on the demo recording 9 %
#: smaller than level 1 for 35 % more time, 0.4 s a million rows)
COMPRESSION = {"shuffle": True, "compression": "gzip", "compression_opts": 4}


def grow(f, name, shape, dtype, chunk=None, compress=False):
    """The empty dataset `name` of the open file f, of rows of `shape`, that
    :func:`append` extends (chunks of `chunk` rows, by default about 64 Ki
    values; 4 Ki in a compact recording, whose small datasets then take
    32 kB each, not 512), through COMPRESSION's filters if `compress`."""
    chunk = chunk or max(1, (1 << (12 if compress else 16)) // int(np.prod(shape) or 1))
    return f.create_dataset(name, shape=(0,) + shape, maxshape=(None,) + shape, dtype=dtype,
                            chunks=(chunk,) + shape, **(COMPRESSION if compress else {}))


def append(f, name, rows):
    """`rows` (an array of rows) appended to the dataset `name` of f, flushed."""
    d = f[name]
    rows = np.asarray(rows)
    if rows.shape[0] == 0:
        return
    n0 = d.shape[0]
    d.resize(n0 + rows.shape[0], axis=0)
    d[n0:] = rows
    d.flush()


class RecordingWriter:
    """Write a recording incrementally and crash-safely (see module docstring).

    Parameters
    ----------
    path : str
    particles : dict of (N,) arrays: radius (m), mass (kg), and for a thermal
        scene heat_capacity (J/K) and conductivity (W/(m K)); optional
        body_id, material.
    attrs : dict of root attributes (dt, t0, t1, sample_every, scene, ...).
    x0 : (N, 3) float, m; T0 : (N,) float, K or None (motion only).
    reference : bool, whether reference datasets are to be written.
    dem_temperatures : False for a DEM without a heat engine: contacts and
        T0 recorded, no temperatures after t0.
    wall : True for a scene whose wall is held at attrs' wall_temperature
        (K): the wall contacts get their own datasets, /record/wall.
    law : the name of the law (method.conductance.LAWS) the conductances
        given to add_samples are of: the recording is then compact, its
        overlaps coded (files.overlap_code) and compressed, its conductances
        not stored but computed by the reader; None: both stored as given.
    quantum : m, the overlaps' quantum in a compact recording (None: the
        default, files.overlap_code.quantum_for of the radii).
    """

    def __init__(self, path, particles, attrs, x0, T0=None, reference=False,
                 dem_temperatures=True, wall=False, law=None, quantum=None):
        if law is not None and law not in LAWS:
            raise ValueError(f"unknown conductance law {law!r}; choose one of {', '.join(LAWS)}")
        n = len(particles["radius"])
        self.n, self.thermal = n, T0 is not None
        self.dem_temperatures = self.thermal and dem_temperatures
        self.compact = self.thermal and law is not None
        self.compress = self.compact        # filters and small chunks (grow)
        self.f = f = h5py.File(path, "w", libver="latest")
        # what an extrapolation copies, so that compare knows it was made from this file
        f.attrs["recording_id"] = uuid.uuid4().hex
        for k, v in attrs.items():
            f.attrs[k] = v
        f.attrs["complete"] = False
        if self.compact:
            self.quantum = (overlap_code.quantum_for(particles["radius"]) if quantum is None
                            else float(quantum))
            self.carry = None
            f.attrs.update({"conductance_law": law, "overlap_quantum": self.quantum,
                            "overlap_key_every": overlap_code.KEY_EVERY})
        for k, v in particles.items():
            self._put(f"/particles/{k}", np.asarray(v))
        self._put("/record/t0/position", np.asarray(x0, float))
        self._put("/record/t1/position", np.full((n, 3), np.nan))
        self._grow("/record/positions/time", (), float)
        self._grow("/record/positions/position", (n, 3), float)
        self._grow("/record/boundaries/time", (), float)
        self._grow("/record/boundaries/position", (n, 3), float)
        if self.dem_temperatures:
            self._put("/record/t1/temperature", np.full(n, np.nan))
            self._grow("/record/boundaries/temperature", (n,), float)
        if self.thermal:
            self._put("/record/t0/temperature", np.asarray(T0, float))
            self._grow("/record/sample_time", (), float)
            for k, dt in (("sample", np.int32), ("i", np.int32), ("j", np.int32)) + (
                    (("overlap_code", np.uint32),) if self.compact else
                    (("conductance", float), ("overlap", float))):
                self._grow(f"/record/contacts/{k}", (), dt, chunk=1 << 16)
            if wall:
                if "wall_temperature" not in attrs:
                    raise ValueError("a recording with wall contacts needs the attribute "
                                     "wall_temperature (K)")
                for k, dt in (("sample", np.int32), ("i", np.int32), ("conductance", float),
                              ("overlap", float)):
                    self._grow(f"/record/wall/{k}", (), dt, chunk=1 << 14)
        self.wall = self.thermal and wall
        if reference:
            self._grow_reference()
        f.swmr_mode = True
        self.n_samples = 0

    @classmethod
    def twin_of(cls, source, path, attrs):
        """A writer of `path`, a twin of the recording `source` from its
        state at t1 (or of its .partial.h5 while its DEM still runs the
        reference periods): the source's root attributes with `attrs` over
        them, its /particles, a new recording_id, complete = false, and
        attrs twin_of (the source's recording_id) and twin_of_file (its
        path); only the twin's own reference periods are written, by
        add_reference: the source's recorded periods are not copied."""
        self = cls.__new__(cls)
        with open_hdf5(source) as src:
            self.f = f = h5py.File(path, "w", libver="latest")
            f.attrs.update(dict(src.attrs))
            src.copy(src["particles"], f, "particles")
            self.thermal = "/record/t0/temperature" in src
            self.dem_temperatures = T1_TEMPERATURE in src
            f.attrs.update({"twin_of": str(src.attrs.get("recording_id", "")),
                            "twin_of_file": os.path.abspath(source)})
        f.attrs["recording_id"] = uuid.uuid4().hex
        f.attrs.update(attrs)
        f.attrs["complete"] = False
        self.n = len(f["/particles/radius"])
        self.wall, self.compact, self.compress, self.n_samples = False, False, True, 0
        self._grow_reference()
        f.swmr_mode = True
        return self

    def _grow_reference(self):
        """The full DEM's reference boundaries, appended by add_reference."""
        self._grow("/reference/time", (), float)
        self._grow("/reference/position", (self.n, 3), float)
        if self.dem_temperatures:
            self._grow("/reference/temperature", (self.n,), float)

    def _put(self, name, data):
        self.f.create_dataset(name, data=data).attrs["units"] = UNITS.get(name, "1")

    def _grow(self, name, shape, dtype, chunk=None):
        grow(self.f, name, shape, dtype, chunk, self.compress).attrs["units"] = UNITS.get(name,
                                                                                          "1")

    def _append(self, name, rows):
        append(self.f, name, rows)

    def add_samples(self, times, sample, i, j, conductance, overlap, wall=None):
        """Append whole contact samples: times (S,) s; rows with sample index
        in [n_samples, n_samples + S), i < j, ordered by sample; wall: the
        wall contacts of those samples, (sample, i, conductance W/K,
        overlap m) ordered by sample.  A compact recording stores the
        overlaps coded, and not the conductances (its law's)."""
        if self.compact:
            code, self.carry = overlap_code.encode(sample, i, j, overlap, self.n, self.quantum,
                                                   carry=self.carry)
            columns = (("sample", sample), ("i", i), ("j", j), ("overlap_code", code))
        else:
            columns = (("sample", sample), ("i", i), ("j", j), ("conductance", conductance),
                       ("overlap", overlap))
        for k, v in columns:
            self._append(f"/record/contacts/{k}", v)
        if self.wall:
            for k, v in zip(("sample", "i", "conductance", "overlap"), wall):
                self._append(f"/record/wall/{k}", v)
        self._append("/record/sample_time", times)   # last: commits the samples
        self.n_samples += len(times)

    def add_position(self, t, x):
        self.add_positions([t], np.asarray(x, float)[None])

    def add_positions(self, times, x):
        """Position samples: times (S,) s, x (S, N, 3) m."""
        self._append("/record/positions/position", np.asarray(x, float))
        self._append("/record/positions/time", np.asarray(times, float))

    def add_boundary(self, t, x, T=None):
        """The state at an inner boundary t0 + r tau (r = 1..R-1)."""
        self._append("/record/boundaries/position", np.asarray(x, float)[None])
        if self.dem_temperatures:
            self._append("/record/boundaries/temperature", np.asarray(T, float)[None])
        self._append("/record/boundaries/time", [t])

    def set_t1(self, x1, T1=None):
        self.f["/record/t1/position"][...] = x1
        self.f["/record/t1/position"].flush()
        if self.dem_temperatures:
            self.f["/record/t1/temperature"][...] = T1
            self.f["/record/t1/temperature"].flush()

    def add_reference(self, t, x, T=None):
        self._append("/reference/position", np.asarray(x, float)[None])
        if self.dem_temperatures:
            self._append("/reference/temperature", np.asarray(T, float)[None])
        self._append("/reference/time", [t])

    def close(self, complete=True, **attrs):
        """Close the file; mark it complete (and set attrs) only on success,
        and then rewrite it without the space its appends left (repack)."""
        path = self.f.filename
        self.f.close()
        with h5py.File(path, "r+") as f:
            for k, v in attrs.items():
                f.attrs[k] = v
            f.attrs["complete"] = bool(complete)
        if complete:
            repack(path)


def repack(path):
    """Rewrite the HDF5 file `path` in place without the space its appends
    left unused (in SWMR mode each flush writes the last compressed chunk
    again, elsewhere: 28 % of a 200-sphere recording of 8 periods): the same
    groups, datasets (chunks, filters, attributes) and root attributes
    (their types), whole or not at all.  Where the disk has less room than
    the file takes, it is left as it is.  Returns (bytes before, after)."""
    before = os.path.getsize(path)
    if shutil.disk_usage(os.path.dirname(os.path.abspath(path))).free < before:
        return before, before
    with replacing(path) as tmp:
        with h5py.File(path, "r") as src, h5py.File(tmp, "w", libver="latest") as dst:
            for k in src.attrs:
                dst.attrs.create(k, src.attrs[k], dtype=src.attrs.get_id(k).dtype)
            for k in src:
                src.copy(src[k], dst, k)
    return before, os.path.getsize(path)
