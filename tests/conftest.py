"""Helpers the test files share."""
import hashlib
import os
import subprocess
import sys
import time

import pytest

def answer_of(recording, extrapolation, scheme="exact"):
    """trust.answer of the extrapolation at this path, made from the
    recording at that one, as `run` gives it (files opened once)."""
    from extrapolate.analysis import trust
    from extrapolate.files.inputs import open_inputs
    inputs = open_inputs(recording, [extrapolation], reference=False, own_case=False)
    return trust.answer(inputs.recording, inputs.extrapolation, scheme)


#: the project's folder
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: seconds after which a wait is taken for a hang rather than a slow machine
HANG = 1800.0


def _wait_for(condition, process, what, poll=0.05):
    """Wait until condition() is true (an event, not a time: a busy machine
    only makes it later); fails if `process` (a Popen) ends first, or after
    HANG seconds (a hang).  Returns condition()'s last value."""
    start = time.monotonic()
    while True:
        value = condition()
        if value:
            return value
        if process.poll() is not None:
            out = process.communicate()
            pytest.fail(f"the process ended (status {process.returncode}) before {what}: "
                        f"{out[-1][-2000:] if out[-1] else ''}")
        if time.monotonic() - start > HANG:
            pytest.fail(f"no {what} after {HANG:.0f} s: taken for a hang")
        time.sleep(poll)


@pytest.fixture
def wait_for():
    """wait_for(condition, process, what): see :func:`_wait_for`."""
    return _wait_for


def small_disk_at(tmp_path, size):
    """A tmpfs of `size` mounted at tmp_path/disk (root only), or skip; the
    caller unmounts it."""
    disk = tmp_path / "disk"
    disk.mkdir()
    if os.geteuid() != 0 or subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}",
                                            "tmpfs", str(disk)]).returncode:
        pytest.skip("needs root to mount a small disk")
    return disk


def digest(path):
    """The sha256 of a file's bytes (hex): equal digests, an untouched file."""
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def tree(folder):
    """{relative path: sha256} of every file under folder."""
    out = {}
    for d, _, files in os.walk(folder):
        for name in files:
            p = os.path.join(d, name)
            out[os.path.relpath(p, folder)] = digest(p)
    return out


def cli(*args, timeout=300):
    """`python3 -m extrapolate ARGS` in its own process, from the project's
    folder; the CompletedProcess (text output)."""
    return subprocess.run([sys.executable, "-m", "extrapolate", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)
