"""Recording files, read: the HDF5 interface between a DEM run and the
extrapolation, opened, checked against the data contract and served as a
:class:`Recording` of arrays (the writer: :mod:`.recording_writer`).

The schema is ``docs/data-contract.md``.
All values are SI and every dataset carries a ``units`` attribute.  A
file whose writer died is read up to its last complete contact sample
(see :mod:`.recording_writer` for why that is always well defined).
"""
from __future__ import annotations

import dataclasses
import hashlib
import math
import os

import h5py
import numpy as np

from ..errors import RecordingError
from ..method.collisions import check_rows, first_repeat
from ..method.conductance import LAWS, conductance, wall_conductance
from . import overlap_code
from .outputs import partial_name

#: required root attributes of a recording
REQUIRED_ATTRS = ("dt", "t0", "t1", "sample_every")
#: required datasets of any recording (motion-only ones too)
REQUIRED_MOTION = ("/particles/radius", "/particles/mass",
                   "/record/t0/position", "/record/t1/position")
#: required datasets of a recording with heat conduction
REQUIRED_THERMAL = ("/particles/heat_capacity", "/particles/conductivity",
                    "/record/sample_time", "/record/contacts/sample",
                    "/record/contacts/i", "/record/contacts/j", "/record/t0/temperature")
#: the conductances recorded, or the overlaps coded (overlap_code) and the
#: law that computes the conductances from them (a compact recording)
CONDUCTANCE = "/record/contacts/conductance"
CODED = "/record/contacts/overlap_code"
#: root attributes of a compact recording
CODED_ATTRS = ("conductance_law", "overlap_quantum", "overlap_key_every")
#: the DEM's temperatures at t1: absent from a recording whose DEM ran
#: without a heat engine (its contacts recorded all the same)
T1_TEMPERATURE = "/record/t1/temperature"

PER_PARTICLE_THERMAL = ("/particles/heat_capacity", "/particles/conductivity",
                        "/record/t0/temperature")

UNITS = {
    "/particles/radius": "m", "/particles/mass": "kg",
    "/particles/heat_capacity": "J/K", "/particles/conductivity": "W/(m K)",
    "/particles/body_id": "1", "/particles/material": "1",
    "/record/sample_time": "s", "/record/contacts/sample": "1",
    "/record/contacts/i": "1", "/record/contacts/j": "1",
    "/record/contacts/conductance": "W/K", "/record/contacts/overlap": "m",
    "/record/contacts/overlap_code": "overlap_quantum",
    "/record/wall/sample": "1", "/record/wall/i": "1", "/record/wall/conductance": "W/K",
    "/record/wall/overlap": "m",
    "/record/t0/position": "m", "/record/t0/temperature": "K",
    "/record/t1/position": "m", "/record/t1/temperature": "K",
    "/record/positions/time": "s", "/record/positions/position": "m",
    "/record/boundaries/time": "s", "/record/boundaries/position": "m",
    "/record/boundaries/temperature": "K",
    "/reference/time": "s", "/reference/temperature": "K",
    "/reference/position": "m",
}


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


def open_hdf5(path):
    """An input HDF5 file (a recording, a twin, an extrapolation) open for
    reading, also one whose writer died or is still running (the DEM's
    ``.partial.h5``).  Raises RecordingError, one line naming the file:
    missing (saying so if only its partial file is there), a folder, or not
    HDF5."""
    path = str(path)
    if os.path.isdir(path):
        raise RecordingError(f"{path}: a folder, not an HDF5 file")
    if not os.path.exists(path):
        partial = partial_name(path)
        if os.path.exists(partial):
            raise RecordingError(f"{path}: not there yet: its DEM is still running, or died "
                                 f"({partial} holds what it recorded)")
        raise RecordingError(f"{path}: no such file")
    try:
        return _open(path)
    except OSError as e:
        reason = os.strerror(e.errno) if e.errno else str(e).splitlines()[0]
        raise RecordingError(f"{path}: not a readable HDF5 file ({reason})") from None


def root_attributes(path):
    """{name: value} of the root attributes of any of the project's HDF5
    files (a recording, a twin, an extrapolation)."""
    with open_hdf5(path) as f:
        return dict(f.attrs)


#: contact rows checked at a time: memory stays near 20 bytes x this
CHECK_ROWS = 1 << 22
#: relative tolerance on sample times and on the period against the samples' span
TIME_TOLERANCE = 1e-3


@dataclasses.dataclass
class Recording:
    """A recording of R >= 1 consecutive periods [t0, t1], in memory
    except for the contact rows.

    Shapes: N particles, S contact samples.  Temperatures are None for a
    motion-only file.  Boundary r (0..R) is t0 + r tau: boundary 0 is t0,
    boundary R is t1.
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
    identity: str = ""              # recording_id, or a fingerprint of its content
    scene: str = ""
    offsets: np.ndarray | None = None   # (S + 1,) int: sample s's rows are [off[s], off[s + 1])
    recorded_periods: int = 1       # R
    inner_x: np.ndarray | None = None   # (R - 1, N, 3) m, positions at boundaries 1..R-1
    inner_T: np.ndarray | None = None   # (R - 1, N) K
    has_overlap: bool = False       # /record/contacts/overlap present
    has_wall_overlap: bool = False  # /record/wall/overlap present
    # None: the recorded conductances; a law's name: computed from the
    # overlaps, radii and conductivities as the rows are read (a compact
    # recording's own law, or another thermal case's: thermal_case)
    conductance_law: str | None = None
    # a compact recording: its overlaps coded (files.overlap_code) in quanta
    # of this many m, from key samples every overlap_key_every samples
    overlap_quantum: float | None = None
    overlap_key_every: int = 0
    # None: the recorded wall conductances (a compact recording's too: they
    # sum the facets a sphere touches); a law's name: that law's (thermal_case)
    wall_conductance_law: str | None = None
    # the recorded overlaps times this before the law (the stiffness
    # correction of a thermal case: method.thermal_case)
    overlap_scale: float = 1.0
    # a wall at a fixed temperature (None: adiabatic walls): its contacts
    # are rows (sample, i) of /record/wall, node N in the tables
    wall_temperature: float | None = None       # K
    wall_conductivity: float | None = None      # W/(m K)
    wall_offsets: np.ndarray | None = None      # (S + 1,) int, as offsets
    n_wall_rows: int = 0
    reference_time: np.ndarray | None = None    # (P + 1,) s, the full DEM's boundaries after t1
    # a pooled recording (:mod:`.pooled`): the recordings of one scene whose
    # periods it chains, its own last (its t1, T(t1), reference and identity);
    # their rows read from their files.  () for one file.
    parts: tuple = ()
    # {boundary r: (x (N, 3) m, T (N,) K or None)}: where period r is another
    # replicate's first, the state at the end of period r - 1 (the previous
    # replicate's at its t1); boundary r is the start of period r
    seams: dict = dataclasses.field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.radius)

    @property
    def thermal(self) -> bool:
        return self.T0 is not None

    @property
    def tau(self) -> float:
        """Length of one recorded period, s: (t1 - t0) / R."""
        return (self.t1 - self.t0) / self.recorded_periods

    def boundary_position(self, r):
        """(N, 3) m, the positions at boundary r = 0..R."""
        return self.x0 if r == 0 else self.x1 if r == self.recorded_periods else self.inner_x[r - 1]

    def boundary_temperature(self, r):
        """(N,) K, the temperatures at boundary r = 0..R (None: motion only,
        or not known: a thermal case other than the DEM's)."""
        if not self.thermal:
            return None
        if r == 0:
            return self.T0
        return self.T1 if r == self.recorded_periods else (
            None if self.inner_T is None else self.inner_T[r - 1])

    def end_position(self, r):
        """(N, 3) m, the positions at the end of recorded period r - 1 (r =
        1..R): boundary r's, but at a seam the previous replicate's at its t1."""
        return self.seams[r][0] if r in self.seams else self.boundary_position(r)

    def end_temperature(self, r):
        """(N,) K or None, the temperatures at the end of recorded period r - 1,
        as :meth:`end_position`."""
        return self.seams[r][1] if r in self.seams else self.boundary_temperature(r)

    @property
    def own_T0(self):
        """(N,) K, T at the start of the recording's own DEM, whose particles'
        labels (initially hot or cold) its observables follow: T0, or in a
        pooled recording its own's, after the periods pooled before it."""
        return self.boundary_temperature(max(self.seams)) if self.seams else self.T0

    @property
    def pooled_ids(self):
        """The recording_ids of the recordings pooled before this one's own
        periods (() for one file)."""
        return tuple(p.identity for p in self.parts[:-1])

    def period_samples(self, r):
        """(a, b): the contact samples [a, b) of recorded period r = 0..R-1,
        those taken in [t0 + r tau, t0 + (r + 1) tau) (in a pooled recording,
        its part's, numbered after the samples of the parts before it)."""
        if self.parts:
            first = sample = 0
            for part in self.parts:
                if r < first + part.recorded_periods:
                    a, b = part.period_samples(r - first)
                    return a + sample, b + sample
                first, sample = first + part.recorded_periods, sample + len(part.sample_time)
            raise IndexError(f"recorded period {r} of {self.recorded_periods}")
        spacing = self.sample_every * self.dt
        edge = [math.ceil(q * self.tau / spacing - TIME_TOLERANCE) for q in (r, r + 1)]
        last = len(self.sample_time)
        return min(edge[0], last), last if r == self.recorded_periods - 1 else min(edge[1], last)

    def contacts(self, start: int = 0, stop: int | None = None):
        """Contact rows [start, stop) as (sample, i, j, conductance) arrays,
        checked on the way (0 <= i < j < N, conductances finite and >= 0;
        the sample indices were checked by :func:`read_recording`): no row
        reaches a kernel unchecked.  With a conductance_law, the conductances
        are that law's of the recorded overlaps, radii and conductivities.
        Raises RecordingError naming the row."""
        if self.parts:
            return self._pooled("contacts", start, stop)
        stop = self.n_contact_rows if stop is None else min(stop, self.n_contact_rows)
        with _open(self.path) as f:
            g = f["/record/contacts"]
            i, j = g["i"][start:stop], g["j"][start:stop]
            sample = g["sample"][start:stop].astype(np.int64)
            try:
                if self.conductance_law is None:
                    h = g["conductance"][start:stop]
                else:                   # indices first: they index the radii
                    check_rows(i, j, np.zeros(len(i)), self.n, first=start)
                    overlap = self._overlap(g, start, sample, i, j)
                    if self.overlap_scale != 1.0:
                        overlap = overlap * self.overlap_scale
                    h = conductance(self.radius[i], self.radius[j], self.conductivity[i],
                                    self.conductivity[j], overlap, self.conductance_law)
                check_rows(i, j, h, self.n, first=start)
            except ValueError as e:
                raise RecordingError(f"{self.path}: /record/contacts/{e}") from None
            k = first_repeat(sample, i, j, self.n)
            if k >= 0:
                raise RecordingError(f"{self.path}: /record/contacts: row {start + k}: the pair "
                                     f"i = {i[k]}, j = {j[k]} twice in sample {sample[k]} (a "
                                     "contact is one row per sample)")
            return sample, i.astype(np.int64), j.astype(np.int64), h.astype(np.float64)

    def _overlap(self, g, start, sample, i, j):
        """m: the overlaps of the rows (sample, i, j) from row `start` of the
        open group g, decoded from the key sample before them in a compact
        recording."""
        stop = start + len(sample)
        if self.overlap_quantum is None:
            return g["overlap"][start:stop]
        if start == stop:
            return np.zeros(0)
        key = int(sample[0]) - int(sample[0]) % self.overlap_key_every
        a = (int(self.offsets[key]) if self.offsets is not None else
             int(np.searchsorted(g["sample"][:start], key)))
        before = g["sample"][a:start].astype(np.int64)
        rows = [np.concatenate([before, sample])] + [
            np.concatenate([g[k][a:start], part]) for k, part in
            (("i", i), ("j", j), ("overlap_code", g["overlap_code"][start:stop]))]
        return overlap_code.decode(*rows, self.n, self.overlap_quantum,
                                   self.overlap_key_every)[start - a:]

    def overlaps(self, start: int = 0, stop: int | None = None):
        """(rows,) m: the recorded overlaps of contact rows [start, stop)
        (rounded to overlap_quantum in a compact recording)."""
        if not self.has_overlap:
            raise RecordingError(f"{self.path}: no /record/contacts/overlap (nor overlap_code)")
        if self.parts:
            return self._pooled("overlaps", start, stop)
        stop = self.n_contact_rows if stop is None else min(stop, self.n_contact_rows)
        with _open(self.path) as f:
            g = f["/record/contacts"]
            return self._overlap(g, start, g["sample"][start:stop].astype(np.int64),
                                 g["i"][start:stop], g["j"][start:stop])

    def wall_contacts(self, start: int = 0, stop: int | None = None):
        """Wall rows [start, stop) as (sample, i, j = N, conductance),
        checked as :meth:`contacts` checks its rows (0 <= i < N, conductances
        finite and >= 0); with a wall_conductance_law, that law's against
        the wall (:func:`extrapolate.conductance.wall_conductance`)."""
        if self.parts:
            return self._pooled("wall_contacts", start, stop)
        stop = self.n_wall_rows if stop is None else min(stop, self.n_wall_rows)
        with _open(self.path) as f:
            g = f["/record/wall"]
            i = g["i"][start:stop].astype(np.int64)
            j = np.full(len(i), self.n, np.int64)
            bad = np.flatnonzero((i < 0) | (i >= self.n))
            if len(bad):                  # named as the file has it: a particle, no j
                raise RecordingError(f"{self.path}: /record/wall/i: row {start + bad[0]}: "
                                     f"particle {i[bad[0]]}, not one of the {self.n} (0 to "
                                     f"{self.n - 1})")
            try:
                check_rows(i, j, np.zeros(len(i)), self.n + 1, first=start)
                h = (g["conductance"][start:stop] if self.wall_conductance_law is None else
                     wall_conductance(self.radius[i], self.conductivity[i],
                                      self.wall_conductivity, g["overlap"][start:stop],
                                      self.wall_conductance_law))
                check_rows(i, j, h, self.n + 1, first=start)
            except ValueError as e:
                raise RecordingError(f"{self.path}: /record/wall/{e}") from None
            sample = g["sample"][start:stop].astype(np.int64)
            k = first_repeat(sample, i, j, self.n + 1)
            if k >= 0:
                raise RecordingError(f"{self.path}: /record/wall: row {start + k}: particle "
                                     f"{i[k]} twice in sample {sample[k]} (its wall contacts "
                                     "are one row per sample, summed over the facets it touches)")
            return sample, i, j, h.astype(np.float64)

    def _pooled(self, name, start, stop):
        """A pooled recording's rows [start, stop) by the method `name`
        (contacts, wall_contacts, overlaps), read from the parts that hold
        them (checked, and named in errors, as theirs), their samples
        numbered after those of the parts before."""
        count = "n_wall_rows" if name == "wall_contacts" else "n_contact_rows"
        stop = getattr(self, count) if stop is None else min(stop, getattr(self, count))
        out, row, sample = [], 0, 0
        for part in self.parts:
            a, b = max(start - row, 0), min(stop - row, getattr(part, count))
            if a < b or (not out and part is self.parts[-1]):     # none: its empty arrays
                got = getattr(part, name)(*((a, b) if a < b else (0, 0)))
                out.append(got if name == "overlaps" else (got[0] + sample,) + tuple(got[1:]))
            row, sample = row + getattr(part, count), sample + len(part.sample_time)
        if name == "overlaps":
            return np.concatenate(out)
        return tuple(np.concatenate(column) for column in zip(*out))

    @property
    def row_offsets(self):
        """(S + 1,) int: the rows of sample s, sphere contacts then wall
        contacts, are [off[s], off[s + 1]) of :meth:`sample_rows`."""
        return self.offsets if self.wall_offsets is None else self.offsets + self.wall_offsets

    def sample_rows(self, s0: int, s1: int):
        """The rows of samples [s0, s1) as (sample, i, j, conductance): each
        sample's sphere contacts, then its wall contacts (j = N)."""
        rows = self.contacts(int(self.offsets[s0]), int(self.offsets[s1]))
        if self.wall_offsets is None:
            return rows
        wall = self.wall_contacts(int(self.wall_offsets[s0]), int(self.wall_offsets[s1]))
        order = np.argsort(np.concatenate([rows[0], wall[0]]), kind="stable")
        return tuple(np.concatenate([a, b])[order] for a, b in zip(rows, wall))

    def check_rows(self, chunk_rows: int = CHECK_ROWS):
        """Check every contact row now, about `chunk_rows` at a time, in
        whole samples (what :meth:`contacts` checks as the rows are read)."""
        for read, offsets in ((self.contacts, self.offsets), (self.wall_contacts,
                                                              self.wall_offsets)):
            if offsets is None:
                continue
            a = 0
            while a < offsets[-1]:
                b = max(int(offsets[np.searchsorted(offsets, a + int(chunk_rows), "right") - 1]),
                        int(offsets[np.searchsorted(offsets, a, "right")]))
                read(a, b)
                a = b


def fingerprint(x0, x1, T0=None, T1=None) -> str:
    """A content fingerprint of a recording (sha256 of its positions and
    temperatures at t0 and t1, as float64): identifies a file that was
    written without a ``recording_id``."""
    h = hashlib.sha256()
    for a in (x0, x1, T0, T1):
        if a is not None:
            h.update(np.ascontiguousarray(a, np.float64).tobytes())
    return "sha256:" + h.hexdigest()


class _Checker:
    """Reads names of an open recording, refusing anything malformed with
    a message that names the file and the dataset or attribute."""

    def __init__(self, f, path):
        self.f, self.path = f, path

    def error(self, name, message):
        return RecordingError(f"{self.path}: {name}: {message}")

    def number(self, name, integer=False):
        v = self.f.attrs[name]
        a = np.asarray(v)
        if a.ndim != 0 or a.dtype.kind not in ("iu" if integer else "iuf"):
            raise self.error(f"root attribute '{name}'",
                             f"must be {'a whole number' if integer else 'a number'}, got {v!r}")
        x = a.item()
        if not math.isfinite(x):
            raise self.error(f"root attribute '{name}'", f"must be finite, got {x}")
        return x

    def dataset(self, name, kinds="iuf"):
        """The h5py dataset `name`, of dtype kind `kinds` ('iu' integers, 'iuf' numbers)."""
        d = self.f[name]
        if not isinstance(d, h5py.Dataset):
            raise self.error(name, "is not a dataset")
        if d.dtype.kind not in kinds:
            raise self.error(name, f"must hold {'integers' if kinds == 'iu' else 'numbers'}, "
                                   f"got dtype {d.dtype}")
        return d

    def array(self, name, shape, kinds="iuf", finite=True, sign=None):
        """The dataset `name` read, checked: shape, dtype kind, finite values,
        sign '>0' or '>=0'."""
        d = self.dataset(name, kinds)
        if d.shape != tuple(shape):
            raise self.error(name, f"has shape {d.shape}, expected {tuple(shape)}")
        a = d[()]
        if finite and a.dtype.kind == "f" and not np.all(np.isfinite(a)):
            raise self.error(name, "holds NaN or inf")
        bad = (a <= 0) if sign == ">0" else (a < 0) if sign == ">=0" else None
        if bad is not None and bad.any():
            k = int(np.flatnonzero(bad.ravel())[0])
            units = UNITS.get(name, "1")
            raise self.error(name, f"must be {sign[:-1]} {sign[-1]}"
                                   f"{'' if units == '1' else ' ' + units}, got "
                                   f"{a.ravel()[k]!r} at index {k}")
        return a

    def particle_count(self, names):
        """N: the length most of the per-particle datasets `names` agree on
        (so that a wrong length is blamed on the dataset that has it)."""
        lengths = [self.f[d].shape[0] if self.f[d].ndim else -1 for d in names]
        return max(set(lengths), key=lambda n: (lengths.count(n), n == lengths[0]))

    def samples(self, n_samples, complete, chunk, group="/record/contacts"):
        """Check the contact columns' dtypes and lengths, and every row's
        sample index, `chunk` rows at a time; returns (rows of complete
        samples, (S + 1,) sample offsets)."""
        g = self.f[group]
        names = [c for c in ("sample", "i", "j", "conductance", "overlap", "overlap_code")
                 if c in g]
        for c in names:
            kinds = "iu" if c in ("sample", "i", "j", "overlap_code") else "iuf"
            if self.dataset(f"{group}/{c}", kinds).ndim != 1:
                raise self.error(f"{group}/{c}", "must be a 1-D dataset")
        lengths = {c: len(g[c]) for c in names}
        if complete and len(set(lengths.values())) > 1:
            raise self.error(group, "columns of unequal length in a complete file ("
                             + ", ".join(f"{c} {k}" for c, k in lengths.items()) + ")")
        rows = min(lengths.values())
        below = np.zeros(n_samples + 1, np.int64)     # rows with a sample index < k
        last = 0
        for a in range(0, rows, chunk):
            s = g["sample"][a:min(rows, a + chunk)]
            if s.min() < 0:
                k = int(np.flatnonzero(s < 0)[0])
                raise self.error(f"{group}/sample", f"row {a + k}: negative sample "
                                 f"index {s[k]}")
            if s[0] < last or np.any(s[1:] < s[:-1]):
                k = 0 if s[0] < last else int(np.flatnonzero(s[1:] < s[:-1])[0]) + 1
                raise self.error(f"{group}/sample", f"row {a + k}: sample {s[k]} after "
                                 f"sample {s[k - 1] if k else last}: rows must be ordered by sample")
            below += np.searchsorted(s, np.arange(n_samples + 1))
            last = s[-1]
        past = rows - int(below[n_samples])
        if past and complete:
            raise self.error(f"{group}/sample",
                             f"{past} rows have a sample index >= {n_samples}, the number of "
                             "samples in /record/sample_time")
        # in an unfinished file these are the rows of the sample being written
        return rows - past, below


def read_recording(path: str, rows: bool = True, chunk_rows: int = CHECK_ROWS) -> Recording:
    """Open and validate a recording; contact rows stay on disk.

    Every name is checked (shapes, dtypes, finite and positive values where
    physics asks, timing consistent with the samples); with rows=True also
    the sample index of every contact row, `chunk_rows` at a time (bounded
    memory), which finds the sample offsets on the way.  rows=False skips
    that pass, for callers that do not read the rows.  The particle indices
    and conductances of the rows are checked as they are read
    (:meth:`Recording.contacts`; all at once: :meth:`Recording.check_rows`).
    Raises RecordingError naming the file and the first missing or
    malformed entry.  Works on an incomplete file (a run that died): only
    complete samples count.
    """
    with open_hdf5(path) as f:
        return recording_in(f, path, rows, chunk_rows)


def recording_in(f, path, rows=True, chunk_rows=CHECK_ROWS):
    """:func:`read_recording` of the file `path` already open (h5py.File f)."""
    c = _Checker(f, path)
    thermal, needed = _check_names(f, path)
    fields = _times(c, f)
    fields.update(_particles(c, f, thermal, fields["complete"]), path=str(path),
                  heat_capacity=None, conductivity=None, T0=None, T1=None,
                  sample_time=None, n_contact_rows=0, scene=str(f.attrs.get("scene", "")))
    n, complete = len(fields["radius"]), fields["complete"]
    for name in ("/reference/position", "/reference/temperature"):
        if name in f and f[name].shape[1:] != ((n, 3) if name.endswith("position") else (n,)):
            raise c.error(name, f"has shape {f[name].shape}, expected (P+1, {n}"
                                f"{', 3' if name.endswith('position') else ''})")
    if thermal:
        fields.update(_thermal(c, f, fields, needed, rows, int(chunk_rows)))
    if "/reference/time" in f:
        fields["reference_time"] = f["/reference/time"][()]
    rid = f.attrs.get("recording_id")
    fields["identity"] = (str(rid) if rid is not None else
                          fingerprint(fields["x0"], fields["x1"], fields["T0"], fields["T1"]))
    fields.update(_check_boundaries(c, n, fields["t0"], fields["t1"], complete,
                                    fields["T1"] is not None))
    return Recording(**fields)


def _check_names(f, path):
    """Refuse a file that is no recording, or lacks a required name;
    (whether it records heat conduction, the contact datasets it needs)."""
    if "periods" in f and "dt" not in f.attrs:
        raise RecordingError(f"{path}: an extrapolation (written by `extrapolate run`), "
                             "not a recording of a DEM")
    if "twin_of" in f.attrs and "record" not in f:
        raise RecordingError(f"{path}: a twin from the state at t1 of "
                             f"{f.attrs.get('twin_of_file', 'another recording')}: it holds "
                             "its reference periods only, not the recorded ones (give it "
                             "as --twin, and the recording as the recording)")
    for a in REQUIRED_ATTRS:
        if a not in f.attrs:
            raise RecordingError(f"{path}: missing root attribute '{a}'")
    for d in REQUIRED_MOTION:
        if d not in f:
            raise RecordingError(f"{path}: missing dataset '{d}'")
    present = [d for d in REQUIRED_THERMAL + (CONDUCTANCE, CODED) if d in f]
    thermal = bool(present)
    needed = REQUIRED_THERMAL + ((CODED,) if CODED in f else (CONDUCTANCE,))
    if thermal and any(d not in f for d in needed):
        missing = [d for d in needed if d not in f]
        raise RecordingError(f"{path}: missing dataset '{missing[0]}' (a recording with heat "
                             f"conduction needs all of {', '.join(REQUIRED_THERMAL)}; "
                             f"missing: {', '.join(missing)})")
    return thermal, needed


def _times(c, f):
    """{dt, t0, t1 (s), sample_every, complete}, checked."""
    dt, t0, t1 = (c.number(k) for k in ("dt", "t0", "t1"))
    every = c.number("sample_every", integer=True)
    if dt <= 0:
        raise c.error("root attribute 'dt'", f"must be > 0 s, got {dt}")
    if every < 1:
        raise c.error("root attribute 'sample_every'", f"must be >= 1 DEM step, got {every}")
    if not t1 > t0:
        raise c.error("root attribute 't1'", f"must be after t0 = {t0} s, got {t1}")
    complete = f.attrs.get("complete", True)
    if not isinstance(complete, (bool, np.bool_)):
        raise c.error("root attribute 'complete'", f"must be a boolean, got {complete!r}")
    return dict(dt=dt, t0=t0, t1=t1, sample_every=every, complete=bool(complete))


def _particles(c, f, thermal, complete):
    """{radius (m), mass (kg), material, x0, x1 (m)}, checked, with the
    particle count every per-particle name agrees on."""
    per_particle = ["/particles/radius", "/particles/mass", "/record/t0/position",
                    "/record/t1/position"] + [
        d for d in PER_PARTICLE_THERMAL if thermal] + [
        d for d in (T1_TEMPERATURE,) if thermal and d in f] + [
        d for d in ("/particles/material", "/particles/body_id") if d in f]
    n = c.particle_count(per_particle)
    out = dict(radius=c.array("/particles/radius", (n,), sign=">0").astype(float),
               mass=c.array("/particles/mass", (n,), sign=">0").astype(float),
               x0=c.array("/record/t0/position", (n, 3)).astype(float),
               # an incomplete file (the run died before t1) has NaN at t1: readable,
               # but not extrapolatable; callers check rec.complete
               x1=c.array("/record/t1/position", (n, 3), finite=complete).astype(float))
    out["material"] = np.asarray(c.array("/particles/material", (n,), kinds="iu")
                                 if "/particles/material" in f else np.zeros(n, int))
    if "/particles/body_id" in f:
        c.array("/particles/body_id", (n,), kinds="iu")
    return out


def _thermal(c, f, fields, needed, rows, chunk_rows):
    """The heat conduction's fields: heat capacity (J/K), conductivity
    (W/(m K)), T0 and T1 (K), the sample times, the compact coding, the
    wall rows and the contact rows' count (and offsets, with rows), checked."""
    n, complete = len(fields["radius"]), fields["complete"]
    t0, t1, dt, every = fields["t0"], fields["t1"], fields["dt"], fields["sample_every"]
    out = dict(
        heat_capacity=c.array("/particles/heat_capacity", (n,), sign=">0").astype(float),
        conductivity=c.array("/particles/conductivity", (n,), sign=">=0").astype(float),
        # absolute temperatures: a value <= 0 K is not one (Celsius, or a sign lost)
        T0=c.array("/record/t0/temperature", (n,), sign=">0").astype(float),
        sample_time=_check_samples(c, t0, t1 - t0, every * dt, complete),
        has_overlap="overlap" in f["/record/contacts"] or CODED in f)
    if CODED in f:
        out.update(_check_coded(c, fields["radius"]))
    if T1_TEMPERATURE in f:
        out["T1"] = c.array(T1_TEMPERATURE, (n,), finite=complete, sign=">0").astype(float)
    samples = len(out["sample_time"])
    out.update(_check_wall(c, samples, rows, complete, chunk_rows))
    if rows:
        out["n_contact_rows"], out["offsets"] = c.samples(samples, complete, chunk_rows)
    else:
        out["n_contact_rows"] = min(len(f[d]) for d in needed
                                    if d.startswith("/record/contacts/"))
    return out


def _check_coded(c, radius):
    """The fields of a compact recording (its overlaps coded, its
    conductances computed by its law): root attributes conductance_law,
    overlap_quantum (m, > 0) and overlap_key_every (samples, >= 1)."""
    for a in CODED_ATTRS:
        if a not in c.f.attrs:
            raise RecordingError(f"{c.path}: missing root attribute '{a}' (needed by "
                                 f"{CODED})")
    law = str(c.f.attrs["conductance_law"])
    if law not in LAWS:
        raise c.error("root attribute 'conductance_law'", f"{law!r} is none of the laws "
                      f"{', '.join(LAWS)}")
    quantum, every = c.number("overlap_quantum"), c.number("overlap_key_every", integer=True)
    if not 0 < quantum < radius.min():
        raise c.error("root attribute 'overlap_quantum'", f"must be > 0 m and below the "
                      f"smallest radius, got {quantum}")
    if every < 1:
        raise c.error("root attribute 'overlap_key_every'", f"must be >= 1 sample, got {every}")
    return {"conductance_law": law, "overlap_quantum": quantum, "overlap_key_every": every}


def _check_wall(c, samples, rows, complete, chunk):
    """A wall at a fixed temperature: attr wall_temperature (K) and the
    rows of /record/wall (sample, i, conductance; overlap optional) of
    `samples` contact samples, or neither (adiabatic walls).  Returns the
    Recording's wall fields ({} for adiabatic walls)."""
    has_rows, has_T = "/record/wall" in c.f, "wall_temperature" in c.f.attrs
    if not (has_rows or has_T):
        return {}
    if not (has_rows and has_T):
        raise RecordingError(f"{c.path}: " + (
            "missing root attribute 'wall_temperature' (K), needed by the rows of /record/wall"
            if has_rows else "missing group '/record/wall' (the wall contacts), needed with "
                             "root attribute 'wall_temperature'"))
    for name in ("sample", "i", "conductance"):
        if name not in c.f["/record/wall"]:
            raise RecordingError(f"{c.path}: missing dataset '/record/wall/{name}'")
    wall = {"wall_temperature": c.number("wall_temperature")}
    if wall["wall_temperature"] <= 0:
        raise c.error("root attribute 'wall_temperature'", "must be > 0 K (an absolute "
                      f"temperature), got {wall['wall_temperature']}")
    if "wall_conductivity" in c.f.attrs:
        wall["wall_conductivity"] = c.number("wall_conductivity")
        if wall["wall_conductivity"] < 0:
            raise c.error("root attribute 'wall_conductivity'",
                          f"must be >= 0 W/(m K), got {wall['wall_conductivity']}")
    wall["has_wall_overlap"] = "overlap" in c.f["/record/wall"]
    if rows:
        wall["n_wall_rows"], wall["wall_offsets"] = c.samples(samples, complete, chunk,
                                                              "/record/wall")
    else:
        wall["n_wall_rows"] = min(len(c.f[f"/record/wall/{k}"]) for k in ("sample", "i",
                                                                          "conductance"))
    return wall


def _check_boundaries(c, n, t0, t1, complete, with_T):
    """attr recorded_periods R (default 1) and, for R >= 2, the state of
    the n particles at the R - 1 inner boundaries t0 + r tau (temperatures
    too if with_T).  Returns the Recording's fields of them."""
    if "recorded_periods" not in c.f.attrs:
        return {}
    R = c.number("recorded_periods", integer=True)
    if R < 1:
        raise c.error("root attribute 'recorded_periods'", f"must be >= 1, got {R}")
    if R == 1:
        return {"recorded_periods": R}
    tau = (t1 - t0) / R
    names = ["/record/boundaries/time", "/record/boundaries/position"] + (
        ["/record/boundaries/temperature"] if with_T else [])
    for name in names:
        if name not in c.f:
            raise RecordingError(f"{c.path}: missing dataset '{name}' (a recording of "
                                 f"recorded_periods = {R} periods needs the inner boundaries)")
    want = R - 1 if complete else min(R - 1, len(c.f[names[0]]))
    t = c.array(names[0], (want,)).astype(float)
    expected = t0 + tau * np.arange(1, want + 1)
    off = np.abs(t - expected) > TIME_TOLERANCE * tau
    if off.any():
        k = int(np.flatnonzero(off)[0])
        raise c.error(names[0], f"boundary {k + 1} at {t[k]} s, not t0 + {k + 1} tau = "
                                f"{expected[k]} s (tau = (t1 - t0) / recorded_periods)")
    out = {"recorded_periods": R, "inner_x": c.array(names[1], (want, n, 3)).astype(float)}
    if with_T:
        out["inner_T"] = c.array(names[2], (want, n), sign=">0").astype(float)
    return out


def _check_samples(c, t0, span_s, spacing, complete):
    """Sample times: S finite times from t0, one sample spacing (s,
    sample_every x dt) apart, spanning span_s = t1 - t0 (whole in a
    complete file, at most in an unfinished one).  Returns them, (S,) s."""
    d = c.f["/record/sample_time"]
    if d.ndim != 1:
        raise c.error("/record/sample_time", f"must be 1-D, has shape {d.shape}")
    st = c.array("/record/sample_time", d.shape).astype(float)
    tol = TIME_TOLERANCE * spacing
    if len(st) and abs(st[0] - t0) > tol:
        raise c.error("/record/sample_time", f"starts at {st[0]} s, not at t0 = {t0} s")
    gaps = np.diff(st)
    off = np.abs(gaps - spacing) > tol
    if off.any():
        k = int(np.flatnonzero(off)[0])
        raise c.error("/record/sample_time", f"samples {k} and {k + 1} are {gaps[k]:.6g} s "
                      f"apart, not sample_every x dt = {spacing:.6g} s")
    span = len(st) * spacing
    if span > span_s + spacing + tol or (complete and span < span_s - spacing - tol):
        raise c.error("root attribute 't1'",
                      f"t1 - t0 = {span_s:.6g} s, but the {len(st)} samples of /record/sample_time, "
                      f"sample_every x dt = {spacing:.6g} s each, span {span:.6g} s")
    return st


#: HDF5's filters on the contact rows of a compact recording: lossless,
