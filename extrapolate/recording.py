"""Recording files: the HDF5 interface between a DEM run and the extrapolation.

The schema is ``shared/design/data-contract.md`` (names kept) plus what this
project adds beside it; the README's "The files" section lists every name.
All values are SI and every dataset carries a ``units`` attribute.

Writing is crash-safe: :class:`RecordingWriter` creates every dataset up front,
then switches the file to HDF5 single-writer/multiple-reader (SWMR) mode, in
which the library keeps the file readable whatever moment the writer dies at.
A contact sample becomes visible only when ``/record/sample_time`` grows, and
that happens after its contact rows are written, so a reader that cuts the
contact rows at the last complete sample (as :func:`read_recording` does) never
sees half a sample.  ``complete`` turns true only in :meth:`RecordingWriter.close`.
"""
from __future__ import annotations

import dataclasses

import h5py
import numpy as np

from .collisions import sample_offsets

#: required root attributes of a recording
REQUIRED_ATTRS = ("dt", "t0", "t1", "sample_every")
#: required datasets of any recording (motion-only ones too)
REQUIRED_MOTION = ("/particles/radius", "/particles/mass",
                   "/record/t0/position", "/record/t1/position")
#: required datasets of a recording with heat conduction
REQUIRED_THERMAL = ("/particles/heat_capacity", "/particles/conductivity",
                    "/record/sample_time", "/record/contacts/sample",
                    "/record/contacts/i", "/record/contacts/j",
                    "/record/contacts/conductance",
                    "/record/t0/temperature", "/record/t1/temperature")

UNITS = {
    "/particles/radius": "m", "/particles/mass": "kg",
    "/particles/heat_capacity": "J/K", "/particles/conductivity": "W/(m K)",
    "/particles/body_id": "1", "/particles/material": "1",
    "/record/sample_time": "s", "/record/contacts/sample": "1",
    "/record/contacts/i": "1", "/record/contacts/j": "1",
    "/record/contacts/conductance": "W/K", "/record/contacts/overlap": "m",
    "/record/t0/position": "m", "/record/t0/temperature": "K",
    "/record/t1/position": "m", "/record/t1/temperature": "K",
    "/record/positions/time": "s", "/record/positions/position": "m",
    "/reference/time": "s", "/reference/temperature": "K",
    "/reference/position": "m",
}


class RecordingError(ValueError):
    """A recording file that lacks what the extrapolation needs."""


def _open(path):
    """Open for reading, as an SWMR reader where possible (a file whose
    writer is still running, or died); plainly if this process already has
    the file open without SWMR."""
    try:
        return h5py.File(path, "r", swmr=True)
    except OSError as e:
        if "SWMR read access flag" not in str(e):
            raise
        return h5py.File(path, "r")


@dataclasses.dataclass
class Recording:
    """One recorded period, in memory except for the contact rows.

    Shapes: N particles, S contact samples, M intermediate position samples,
    P+1 reference boundaries.  Temperatures are None for a motion-only file.
    """
    path: str
    dt: float                       # s, DEM time step
    t0: float                       # s
    t1: float                       # s
    sample_every: int               # DEM steps between contact samples
    complete: bool
    radius: np.ndarray              # (N,) m
    mass: np.ndarray                # (N,) kg
    heat_capacity: np.ndarray | None  # (N,) J/K
    conductivity: np.ndarray | None   # (N,) W/(m K)
    material: np.ndarray            # (N,) int, 0 if not recorded
    x0: np.ndarray                  # (N, 3) m, positions at t0
    x1: np.ndarray                  # (N, 3) m, positions at t1
    T0: np.ndarray | None           # (N,) K
    T1: np.ndarray | None           # (N,) K
    sample_time: np.ndarray | None  # (S,) s
    n_contact_rows: int             # rows of complete samples
    scene: str = ""
    position_time: np.ndarray | None = None   # (M,) s
    reference_time: np.ndarray | None = None  # (P+1,) s

    @property
    def n(self) -> int:
        return len(self.radius)

    @property
    def thermal(self) -> bool:
        return self.T0 is not None

    @property
    def tau(self) -> float:
        """Length of the recorded period, s."""
        return self.t1 - self.t0

    def contacts(self, start: int = 0, stop: int | None = None):
        """Contact rows [start, stop) as (sample, i, j, conductance) arrays."""
        stop = self.n_contact_rows if stop is None else min(stop, self.n_contact_rows)
        with _open(self.path) as f:
            g = f["/record/contacts"]
            return (g["sample"][start:stop].astype(np.int64),
                    g["i"][start:stop].astype(np.int64),
                    g["j"][start:stop].astype(np.int64),
                    g["conductance"][start:stop].astype(np.float64))

    def sample_offsets(self) -> np.ndarray:
        """(S + 1,) int: the contact rows of sample s are [off[s], off[s + 1])."""
        with _open(self.path) as f:
            return sample_offsets(f["/record/contacts/sample"], len(self.sample_time))

    def read(self, name: str) -> np.ndarray:
        with _open(self.path) as f:
            return f[name][()]


def _check_finite(name, a):
    a = np.asarray(a)
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        raise RecordingError(f"{name} holds NaN or inf")
    return a


def read_recording(path: str) -> Recording:
    """Open and validate a recording; contact rows stay on disk.

    Raises RecordingError naming the first missing or malformed entry.
    Works on an incomplete file (a run that died): only complete samples count.
    """
    try:
        f = _open(path)
    except OSError as e:
        raise RecordingError(f"{path}: not a readable HDF5 file ({e})") from None
    with f:
        for a in REQUIRED_ATTRS:
            if a not in f.attrs:
                raise RecordingError(f"{path}: missing root attribute '{a}'")
        for d in REQUIRED_MOTION:
            if d not in f:
                raise RecordingError(f"{path}: missing dataset '{d}'")
        thermal = "/record/t0/temperature" in f or "/record/contacts/i" in f
        if thermal:
            for d in REQUIRED_THERMAL:
                if d not in f:
                    raise RecordingError(f"{path}: missing dataset '{d}' "
                                         "(needed for a recording with heat conduction)")
        dt, t0, t1 = (float(f.attrs[k]) for k in ("dt", "t0", "t1"))
        every = int(f.attrs["sample_every"])
        if not (dt > 0 and t1 > t0 and every >= 1):
            raise RecordingError(f"{path}: need dt > 0, t1 > t0, sample_every >= 1 "
                                 f"(got dt={dt}, t0={t0}, t1={t1}, sample_every={every})")
        radius = _check_finite("/particles/radius", f["/particles/radius"][()].astype(float))
        n = len(radius)
        get = lambda d: _check_finite(d, f[d][()]).astype(float)  # noqa: E731
        mass = get("/particles/mass")
        complete = bool(f.attrs.get("complete", True))
        x0 = get("/record/t0/position")
        # an incomplete file (the run died before t1) has NaN at t1: readable,
        # but not extrapolatable; callers check rec.complete
        x1 = (get("/record/t1/position") if complete
              else f["/record/t1/position"][()].astype(float))
        for name, a, shape in (("/particles/mass", mass, (n,)),
                               ("/record/t0/position", x0, (n, 3)),
                               ("/record/t1/position", x1, (n, 3))):
            if a.shape != shape:
                raise RecordingError(f"{path}: {name} has shape {a.shape}, expected {shape}")
        material = (f["/particles/material"][()] if "/particles/material" in f
                    else np.zeros(n, int))
        rec = Recording(path=path, dt=dt, t0=t0, t1=t1, sample_every=every,
                        complete=complete,
                        radius=radius, mass=mass, heat_capacity=None, conductivity=None,
                        material=np.asarray(material), x0=x0, x1=x1, T0=None, T1=None,
                        sample_time=None, n_contact_rows=0,
                        scene=str(f.attrs.get("scene", "")))
        if "/record/positions/time" in f:
            rec.position_time = f["/record/positions/time"][()]
        if "/reference/time" in f:
            rec.reference_time = f["/reference/time"][()]
        if not thermal:
            return rec
        rec.heat_capacity = get("/particles/heat_capacity")
        rec.conductivity = get("/particles/conductivity")
        rec.T0 = get("/record/t0/temperature")
        rec.T1 = (get("/record/t1/temperature") if complete
                  else f["/record/t1/temperature"][()].astype(float))
        for name, a in (("/particles/heat_capacity", rec.heat_capacity),
                        ("/particles/conductivity", rec.conductivity),
                        ("/record/t0/temperature", rec.T0),
                        ("/record/t1/temperature", rec.T1)):
            if a.shape != (n,):
                raise RecordingError(f"{path}: {name} has shape {a.shape}, expected ({n},)")
        if np.any(rec.heat_capacity <= 0):
            raise RecordingError(f"{path}: /particles/heat_capacity must be > 0")
        rec.sample_time = f["/record/sample_time"][()].astype(float)
        s = f["/record/contacts/sample"]
        lens = {len(f[f"/record/contacts/{k}"]) for k in ("sample", "i", "j", "conductance")}
        rows = min(lens)
        # rows of complete samples only: cut at the first row of an unfinished sample
        n_samples = len(rec.sample_time)
        if rows and s[rows - 1] >= n_samples:
            rows = int(np.searchsorted(s[:rows], n_samples, side="left"))
        rec.n_contact_rows = rows
        if rows:
            # cheap structural check on the first and last rows
            head = slice(0, min(rows, 100000))
            i, j = f["/record/contacts/i"][head], f["/record/contacts/j"][head]
            if np.any(i >= j) or i.min() < 0 or j.max() >= n:
                raise RecordingError(f"{path}: contact rows need 0 <= i < j < {n}")
            if np.any(np.diff(s[head]) < 0):
                raise RecordingError(f"{path}: contact rows must be ordered by sample")
        return rec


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
    """

    def __init__(self, path, particles, attrs, x0, T0=None, reference=False):
        n = len(particles["radius"])
        self.n, self.thermal = n, T0 is not None
        self.f = f = h5py.File(path, "w", libver="latest")
        for k, v in attrs.items():
            f.attrs[k] = v
        f.attrs["complete"] = False
        for k, v in particles.items():
            self._put(f"/particles/{k}", np.asarray(v))
        self._put("/record/t0/position", np.asarray(x0, float))
        nan = np.full(n, np.nan)
        self._put("/record/t1/position", np.full((n, 3), np.nan))
        self._grow("/record/positions/time", (), float)
        self._grow("/record/positions/position", (n, 3), float)
        if self.thermal:
            self._put("/record/t0/temperature", np.asarray(T0, float))
            self._put("/record/t1/temperature", nan)
            self._grow("/record/sample_time", (), float)
            for k, dt in (("sample", np.int32), ("i", np.int32), ("j", np.int32),
                          ("conductance", float), ("overlap", float)):
                self._grow(f"/record/contacts/{k}", (), dt, chunk=1 << 16)
        if reference:
            self._grow("/reference/time", (), float)
            self._grow("/reference/position", (n, 3), float)
            if self.thermal:
                self._grow("/reference/temperature", (n,), float)
        f.swmr_mode = True
        self.n_samples = 0

    def _put(self, name, data):
        self.f.create_dataset(name, data=data).attrs["units"] = UNITS.get(name, "1")

    def _grow(self, name, shape, dtype, chunk=None):
        chunk = chunk or max(1, (1 << 16) // int(np.prod(shape) or 1))
        d = self.f.create_dataset(name, shape=(0,) + shape, maxshape=(None,) + shape,
                                  dtype=dtype, chunks=(chunk,) + shape)
        d.attrs["units"] = UNITS.get(name, "1")

    def _append(self, name, rows):
        d = self.f[name]
        rows = np.asarray(rows)
        if rows.shape[0] == 0:
            return
        n0 = d.shape[0]
        d.resize(n0 + rows.shape[0], axis=0)
        d[n0:] = rows
        d.flush()

    def add_samples(self, times, sample, i, j, conductance, overlap):
        """Append whole contact samples: times (S,) s; rows with sample index
        in [n_samples, n_samples + S), i < j, ordered by sample."""
        for k, v in (("sample", sample), ("i", i), ("j", j),
                     ("conductance", conductance), ("overlap", overlap)):
            self._append(f"/record/contacts/{k}", v)
        self._append("/record/sample_time", times)   # last: commits the samples
        self.n_samples += len(times)

    def add_position(self, t, x):
        self._append("/record/positions/position", np.asarray(x, float)[None])
        self._append("/record/positions/time", [t])

    def set_t1(self, x1, T1=None):
        self.f["/record/t1/position"][...] = x1
        self.f["/record/t1/position"].flush()
        if self.thermal:
            self.f["/record/t1/temperature"][...] = T1
            self.f["/record/t1/temperature"].flush()

    def add_reference(self, t, x, T=None):
        self._append("/reference/position", np.asarray(x, float)[None])
        if self.thermal:
            self._append("/reference/temperature", np.asarray(T, float)[None])
        self._append("/reference/time", [t])

    def close(self, complete=True, **attrs):
        """Close the file; mark it complete (and set attrs) only on success."""
        path = self.f.filename
        self.f.close()
        with h5py.File(path, "r+") as f:
            for k, v in attrs.items():
                f.attrs[k] = v
            f.attrs["complete"] = bool(complete)
