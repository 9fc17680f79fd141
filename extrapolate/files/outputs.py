"""Output files that appear whole or not at all, and never over an input.

Every command of the package writes through :func:`replacing`: the file is
written under a temporary name in its own folder and renamed into place
(atomically, ``os.replace``) only when complete; a failure or an
interruption removes the temporary file and leaves any earlier output under
the final name untouched.  :func:`refuse_overwrite` compares real paths
(after symbolic links; hard links too) so that no output can be an input.
"""
from __future__ import annotations

import contextlib
import csv
import errno
import os
import shutil
import signal
import sys
import tempfile

from ..errors import DiskFull, OutputError


#: set once an HDF5 file failed to be written or closed (a full disk): the
#: HDF5 library then still holds it, and freeing h5py's objects of it, or
#: the library's own shutdown, crashes (a segmentation fault); the failed
#: writes' exceptions (whose tracebacks hold those objects) are kept here,
#: and a command line program ends with os._exit (see __main__)
hdf5_left_open = False
_never_freed = []


def disk_full(e) -> bool:
    """Whether the exception `e` says the disk is full (ENOSPC), as OSError
    or as the RuntimeError h5py raises for a failed flush."""
    return (isinstance(e, OSError) and e.errno == errno.ENOSPC) or (
        isinstance(e, (OSError, RuntimeError)) and "No space left on device" in str(e))


def allocated(path):
    """Bytes of disk that `path` holds (its blocks: a file HDF5 extended
    past what it could write is sparse), 0 if it is not there."""
    try:
        return os.stat(path).st_blocks * 512
    except FileNotFoundError:
        return 0


def size_text(n):
    """Bytes `n` in MiB or GiB, as text."""
    return f"{n / 2**30:.3g} GiB" if n >= 2**30 else f"{n / 2**20:.3g} MiB"


def disk_full_error(path, written, need=None):
    """DiskFull for `path`, `written` bytes of it on disk when it failed;
    need: what it needs, as text (None: unknown)."""
    folder = os.path.dirname(os.path.abspath(path))
    free = shutil.disk_usage(folder).free
    needs = f"it had reached {size_text(written)} when the disk filled" + (
        f" ({need})" if need else "")
    return DiskFull(f"{path}: the disk is full (No space left on device): {needs}, and "
                    f"{folder} has {size_text(free)} free once its partial file is removed; free "
                    "some space or write elsewhere (nothing was written, an earlier file "
                    "of that name is kept)")


class Interrupted(Exception):
    """SIGTERM (or SIGHUP) received: raised in the main thread so that
    temporary files are removed on the way out, as on Ctrl-C."""

    def __init__(self, signum):
        self.signum = signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")

    def __reduce__(self):
        return type(self), (self.signum,)


def _same(a, b) -> bool:
    if os.path.realpath(a) == os.path.realpath(b):
        return True
    try:
        return os.path.samefile(a, b)
    except OSError:                # one of them does not exist yet
        return False


def refuse_overwrite(inputs, outputs):
    """Raise OutputError, before any work is done, if an output path is
    (after links) one of the inputs, is a folder, or lies in a folder that
    does not exist; None entries (options not given) are skipped."""
    inputs = [p for p in inputs if p is not None]
    for out in (p for p in outputs if p is not None):
        for inp in inputs:
            if _same(out, inp):
                raise OutputError(f"output {out} is the input {inp}: refusing to write over it "
                                  "(choose another output name)")
        folder = os.path.dirname(os.path.abspath(out))
        if os.path.isdir(out):
            raise OutputError(f"output {out} is a folder: give a file name")
        if not os.path.isdir(folder):
            raise OutputError(f"output {out}: its folder {folder} does not exist")


def distinct(named):
    """Raise OutputError if two of the files `named` ({what: path}; empty
    or None paths skipped) are one file (after links): a run's outputs and
    inputs must each have a file of their own."""
    given = [(what, p) for what, p in named.items() if p]
    for k, (wa, a) in enumerate(given):
        for wb, b in given[k + 1:]:
            if _same(a, b) or os.path.abspath(a) == os.path.abspath(b):
                raise OutputError(f"{wa} and {wb} are the same file, {a}: each needs its own "
                                  "name")


def partial_name(path):
    """Where a file that must stay readable if its writer dies is written
    until it is complete (the DEM's recording): beside `path`, with
    ``.partial`` before its extension ("rec.h5" -> "rec.partial.h5"); it is
    renamed to `path` when complete, and left as it is if the run dies."""
    stem, ext = os.path.splitext(path)
    return f"{stem}.partial{ext}"


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def replacing(path, need=None):
    """Yield a temporary path beside `path`; rename it to `path` when the
    block ends normally, remove it when the block raises (anything,
    KeyboardInterrupt included).  A full disk is raised as DiskFull
    naming `path` and the space it needs (`need`, text; None: unknown)."""
    global hdf5_left_open
    folder, name = os.path.split(os.path.abspath(path))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".part", dir=folder)
    except OSError as e:
        if disk_full(e):
            raise disk_full_error(path, 0, need) from None
        raise
    os.close(fd)
    try:
        yield tmp
        os.chmod(tmp, 0o666 & ~_umask())       # mkstemp makes it 0600
        os.replace(tmp, path)
    except BaseException as e:
        written = allocated(tmp)
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)
        if disk_full(e):
            hdf5_left_open = True
            _never_freed.append(e)
            raise disk_full_error(path, written, need) from None
        raise


def write_text(path, text):
    """`text` to `path`, whole or not at all."""
    with replacing(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


def write_csv(path, fields, rows):
    """Rows (dicts with keys `fields`) to the CSV file `path`, whole or not at all."""
    with replacing(path) as tmp, open(tmp, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields)
        w.writeheader()
        w.writerows(rows)


@contextlib.contextmanager
def quiet_disk_full():
    """Within the block, the errors that h5py's objects meet when they are
    freed after a failed write to a full disk (tracebacks from
    ``ObjectID.__dealloc__``, which Cython prints through sys.excepthook and
    then sys.unraisablehook) are not printed: the failure is reported once,
    by :func:`replacing`.  Other errors are printed as usual."""
    unraisable, excepthook = sys.unraisablehook, sys.excepthook

    def quiet_unraisable(u):
        if not disk_full(u.exc_value):
            unraisable(u)

    def quiet_excepthook(kind, value, tb):
        if not disk_full(value):
            excepthook(kind, value, tb)
    sys.unraisablehook, sys.excepthook = quiet_unraisable, quiet_excepthook
    try:
        yield
    finally:
        sys.unraisablehook, sys.excepthook = unraisable, excepthook


@contextlib.contextmanager
def interruptible(signals=(signal.SIGTERM, signal.SIGHUP)):
    """Within the block, `signals` raise :class:`Interrupted` in the main
    thread instead of killing the process without clean-up."""
    def handler(signum, frame):
        raise Interrupted(signum)
    old = {s: signal.signal(s, handler) for s in signals}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
