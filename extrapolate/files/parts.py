"""A recording made in parts, one per MPI rank, and their merge into one.

Under YADE's MPI (``yade.mpy``) each worker rank k >= 1 integrates the
spheres of its own subdomain and writes ``OUT.part-k.h5``: the contacts it
owns at every sample (those of its spheres with each other, and with a
sphere of a subdomain numbered higher than k: each contact in exactly one
part) and its spheres' positions.  Rank 0 writes the head, ``OUT.part-0.h5``:
what is known of the whole bed at t0 (the particles, the root attributes,
x0 and T0).  :func:`merge` streams them into ``OUT.h5``, a recording of the
data contract (docs/data-contract.md), sample block by sample block, in
memory bounded by its `chunk_samples`.

A part's names (all SI):

| name | shape | unit | |
|---|---|---|---|
| attrs `part`, `parts`, `complete` | | | which rank of how many; true once closed normally |
| attr `run` | | | the run's id, the same in every part of one run (merge refuses a mix) |
| `/local` | n | - | the part's particle indices p (0..N-1), fixed for the run |
| `/sample_time` | S | s | the part's samples, t0 + s x sample_every x dt |
| `/contacts/sample`, `i`, `j`, `overlap` | C | -, -, -, m | rows ordered by sample, i < j particle indices |
| `/positions/time`, `position` | M; M, n, 3 | s; m | its spheres every `position_every` steps |
| `/boundaries/time`, `position` | R-1; R-1, n, 3 | s; m | at the inner period boundaries |
| `/t1/position` | n, 3 | m | at t1 |

The head holds `/particles/...`, `/record/t0/position`,
`/record/t0/temperature` and the recording's root attributes (with
`conductance_law`, the law of the merged recording's conductances: it is
written compact, its readers compute them).
"""
from __future__ import annotations

import contextlib
import fcntl
import glob
import os
import re

import h5py
import numpy as np

from ..errors import RecordingError
from ..method.conductance import LAWS
from .outputs import disk_full, partial_name, refuse_overwrite, replacing, size_text
from .recording import open_hdf5
from .recording_writer import RecordingWriter, append, grow

ROWS = 1 << 20          # contact rows read from a part at a time


def part_name(out, k):
    """The part of rank k of the recording `out` (OUT.h5 -> OUT.part-k.h5)."""
    return f"{os.path.splitext(out)[0]}.part-{k}.h5"


def part_names(out):
    """The parts of `out` on disk, head first, ordered by rank."""
    found = glob.glob(glob.escape(os.path.splitext(out)[0]) + ".part-*.h5")
    rank = {p: re.search(r"\.part-(\d+)\.h5$", p) for p in found}
    return sorted((p for p in found if rank[p]), key=lambda p: int(rank[p].group(1)))


class _Grower:
    """An HDF5 file (written as its .partial name), complete = false until closed."""

    def __init__(self, path):
        self.path, self.partial = path, partial_name(path)
        refuse_overwrite([], [path, self.partial])
        self.f = h5py.File(self.partial, "w", libver="latest")
        self.f.attrs["complete"] = False

    def close(self, complete):
        """Closes the file; a complete one is renamed to its final name."""
        self.f.attrs["complete"] = bool(complete)
        self.f.close()
        if complete:
            os.replace(self.partial, self.path)


def write_head(out, parts, particles, attrs, x0, T0, law, run=""):
    """Rank 0's part of `out`: the whole bed at t0 (particles: the
    RecordingWriter's dict; attrs: the recording's root attributes; x0
    (N, 3) m; T0 (N,) K), the law of the conductances and the run's id
    (every part of one run bears it)."""
    if law not in LAWS:
        raise ValueError(f"unknown conductance law {law!r}; choose one of {', '.join(LAWS)}")
    head = _Grower(part_name(out, 0))
    f = head.f
    f.attrs.update({"part": 0, "parts": int(parts), "conductance_law": law, "run": run})
    f.create_group("attrs").attrs.update(attrs)
    for k, v in particles.items():
        f[f"particles/{k}"] = np.asarray(v)
    f["x0"], f["T0"] = np.asarray(x0, float), np.asarray(T0, float)
    head.close(True)


class PartWriter(_Grower):
    """A worker's part (rank `part` of `parts`) for its particles `local`
    (indices p); see the module docstring."""

    def __init__(self, out, part, parts, local, run=""):
        super().__init__(part_name(out, part))
        self.f.attrs.update({"part": int(part), "parts": int(parts), "run": run})
        self.n = len(local)
        self.f["local"] = np.asarray(local, np.int64)
        grow(self.f, "sample_time", (), float)
        for k, dt in (("sample", np.int64), ("i", np.int32), ("j", np.int32),
                      ("overlap", float)):
            grow(self.f, f"contacts/{k}", (), dt)
        for g in ("positions", "boundaries"):
            grow(self.f, f"{g}/time", (), float)
            grow(self.f, f"{g}/position", (self.n, 3), float)
        self.n_samples = 0

    def add_samples(self, times, sample, i, j, overlap):
        """Whole samples: times (S,) s; rows with sample index in
        [n_samples, n_samples + S), ordered by sample."""
        for k, v in (("sample", sample), ("i", i), ("j", j), ("overlap", overlap)):
            append(self.f, f"contacts/{k}", v)
        append(self.f, "sample_time", times)
        self.n_samples += len(times)

    def add_position(self, group, t, x):
        """The part's positions x (n, 3) m at t (s), into `group`
        ("positions" or "boundaries")."""
        append(self.f, f"{group}/position", np.asarray(x, float)[None])
        append(self.f, f"{group}/time", [t])

    def set_t1(self, x1):
        self.f["t1/position"] = np.asarray(x1, float)


class _Rows:
    """A part's contact rows, read forward ROWS at a time."""

    def __init__(self, f):
        self.c, self.n, self.at, self.buf = f["contacts"], len(f["contacts/sample"]), 0, None

    def until(self, end):
        """Every row not yet taken whose sample is < end: (sample, i, j, overlap)."""
        out = []
        while True:
            if self.buf is None or not len(self.buf[0]):
                if self.at >= self.n:
                    break
                stop = min(self.n, self.at + ROWS)
                self.buf = [self.c[k][self.at:stop] for k in ("sample", "i", "j", "overlap")]
                self.at = stop
            k = np.searchsorted(self.buf[0], end)
            out.append([b[:k] for b in self.buf])
            self.buf = [b[k:] for b in self.buf]
            if len(self.buf[0]):
                break
        return [np.concatenate(c) for c in zip(*out)] if out else [np.zeros(0, int)] * 3 + [
            np.zeros(0)]


def _open_parts(out):
    """The head's and workers' files of `out`, checked: all there, complete,
    one run (same sample times), and the workers' particles each once."""
    names = part_names(out)
    if not names or not names[0].endswith(".part-0.h5"):
        raise RecordingError(f"{part_name(out, 0)}: no head part (rank 0's) of {out}")
    files = []
    try:
        for p in names:
            f = open_hdf5(p)
            files.append(f)
            if "part" not in f.attrs:
                raise RecordingError(f"{p}: not a part of a recording made on MPI (no "
                                     "attribute 'part')")
            if not f.attrs.get("complete", False):
                raise RecordingError(f"{p}: incomplete part (its rank's run died)")
        run = str(files[0].attrs.get("run", ""))
        for f, p in zip(files[1:], names[1:]):
            theirs = str(f.attrs.get("run", ""))
            if theirs != run:
                raise RecordingError(f"{p}: a part of another run than the head "
                                     f"{names[0]}'s (run id {theirs[:8] or 'none'}, not "
                                     f"{run[:8] or 'none'}): remove the parts of the older "
                                     "run, or record again")
        law = str(files[0].attrs.get("conductance_law", ""))
        if law not in LAWS:
            raise RecordingError(f"{names[0]}: conductance_law {law!r} is none of "
                                 f"{', '.join(LAWS)}")
        parts = int(files[0].attrs["parts"])
        if [int(f.attrs["part"]) for f in files] != list(range(parts)):
            raise RecordingError(f"{out}: parts {[int(f.attrs['part']) for f in files]} on "
                                 f"disk, the run had ranks 0..{parts - 1}")
        n = len(files[0]["particles/radius"])
        local = np.concatenate([f["local"][:] for f in files[1:]])
        if not np.array_equal(np.sort(local), np.arange(n)):
            raise RecordingError(f"{out}: the parts' particles are not each of the {n} "
                                 "particles once")
        times = files[1]["sample_time"][:]
        for f, p in zip(files[2:], names[2:]):
            if not np.array_equal(f["sample_time"][:], times):
                raise RecordingError(f"{p}: other sample times than {names[1]}'s")
    except BaseException:
        for f in files:
            f.close()
        raise
    return names, files


def merge(out, chunk_samples=64, remove_parts=True, wait=None):
    """Merge the parts of `out` (see the module docstring) into the
    recording `out` (written as a temporary file beside it, renamed when
    complete), chunk_samples contact samples at a time; the parts are
    removed afterwards if `remove_parts`.  Merges in one folder run one at a
    time (a lock on the folder): a second waits for the first, calling
    wait() first if given, then finds the parts merged.  A full disk is
    raised as DiskFull, nothing written.  Returns `out`."""
    refuse_overwrite([], [out])
    with _merging(out, wait):
        if not part_names(out) and os.path.exists(out):
            raise RecordingError(f"{part_name(out, 0)}: no parts of {out}, which is there "
                                 "(merged already, or a recording not made on MPI)")
        names, files = _open_parts(out)
        try:
            need = f"the parts hold {size_text(sum(map(os.path.getsize, names)))}"
            with replacing(out, need) as tmp:
                _write(files, tmp, chunk_samples)
        finally:
            for f in files:
                f.close()
        if remove_parts:
            for p in names:
                os.remove(p)
    return out


@contextlib.contextmanager
def _merging(out, wait):
    """Holds the lock of merges in `out`'s folder (flock on the folder:
    released when the process ends, however it ends)."""
    fd = os.open(os.path.dirname(os.path.abspath(out)), os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if wait:
                wait()
            fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def _write(files, path, chunk_samples):
    """The merged recording of the parts' open `files` (head first) into `path`."""
    head, workers = files[0], files[1:]
    particles = {k: v[:] for k, v in head["particles"].items()}
    n = len(particles["radius"])
    locals_ = [f["local"][:] for f in workers]

    def whole(name, m=()):
        """The bed's positions (N, 3) m from the workers' dataset `name` [m]."""
        x = np.empty((n, 3))
        for f, loc in zip(workers, locals_):
            x[loc] = f[name][m]
        return x

    writer = RecordingWriter(path, particles, dict(head["attrs"].attrs), head["x0"][:],
                             head["T0"][:], dem_temperatures=False,
                             law=str(head.attrs["conductance_law"]))
    try:
        times = workers[0]["sample_time"][:]
        rows = [_Rows(f) for f in workers]
        for s in range(0, len(times), chunk_samples):
            e = min(len(times), s + chunk_samples)
            sample, i, j, overlap = (np.concatenate(c) for c in zip(
                *(p.until(e) for p in rows)))
            order = np.lexsort((j, i, sample))
            writer.add_samples(times[s:e], sample[order], i[order], j[order], None,
                               overlap[order])
        for group in ("positions", "boundaries"):
            t = workers[0][group]["time"][:]
            for m in range(len(t)):
                (writer.add_position if group == "positions" else writer.add_boundary)(
                    t[m], whole(f"{group}/position", m))
        writer.set_t1(whole("t1/position"))
    except BaseException as e:
        if not disk_full(e):            # a file that failed on a full disk is left to HDF5
            writer.f.close()
        raise
    # the recorded periods' wall clock: the slowest worker's
    writer.close(complete=True, seconds_record=max(
        float(f.attrs.get("seconds_record", np.nan)) for f in workers))
