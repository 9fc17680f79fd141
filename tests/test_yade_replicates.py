"""`extrapolate replicates` on the tiny drum: replicates of one bed, each
started later by its decorrelation, recorded side by side and pooled; a
second call keeps what is there; a failing DEM is one line naming its log."""
import shutil

import h5py
import numpy as np
import pytest

from extrapolate.files.pooled import read_pooled
from extrapolate.files.recording import read_recording
from conftest import cli, digest
from yade_run import TINY, needs_yade

pytestmark = [needs_yade, pytest.mark.yade]


def _args(out):
    return ("replicates", TINY, "-o", out, "-k", "2", "--decorrelate", "2", "--set",
            "time.recorded_periods=2", "time.reference_periods=1")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Two replicates of the tiny drum recorded on two processes."""
    out = tmp_path_factory.mktemp("replicates") / "reps"
    args = (*_args(out), "--workers", "2")
    r = cli(*args, timeout=600)
    assert r.returncode == 0, r.stderr
    return out, args


def test_replicates_of_one_bed_are_recorded_side_by_side_and_pooled(recorded, tmp_path):
    out, args = recorded
    paths = [out / "replicate0.h5", out / "replicate1.h5"]
    a, b = (read_recording(p) for p in paths)
    with h5py.File(paths[1]) as f:
        assert f.attrs["perturb_at"] == "bed" and f.attrs["decorrelate"] == 2
        assert "/reference/time" not in f                 # no plain periods after its t1
    with h5py.File(paths[0]) as f:
        assert len(f["/reference/time"]) == 2             # the answer's DEM: its own
    assert abs((b.t0 - a.t0) - 2 * a.tau) < 1e-9           # two periods before its t0
    p = read_pooled(paths)
    assert p.recorded_periods == 4 and sorted(p.seams) == [2]
    assert np.array_equal(p.own_T0, a.T0) and p.identity == a.identity
    kept = [digest(x) for x in paths]
    r = cli(*args, timeout=600)                            # again: nothing to run
    assert r.returncode == 0 and r.stdout.count("there, kept") == 2
    assert [digest(x) for x in paths] == kept
    other = [a if a != "time.recorded_periods=2" else "time.recorded_periods=3" for a in args]
    r = cli(*other, timeout=600)                           # another run's folder: refused
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "replicate0.h5: there from another run: its scene's time.recorded_periods is 2, " \
        "not 3" in r.stderr and "[replicates]" not in r.stdout
    assert [digest(x) for x in paths] == kept
    r = cli("run", *paths, "--periods", "3", "-o", tmp_path / "e.h5", "--quiet")
    assert r.returncode == 0, r.stderr
    with h5py.File(tmp_path / "e.h5") as f:
        assert f.attrs["recorded_periods"] == 4 and f.attrs["energy_relative_drift"] < 1e-12


def test_a_replicate_that_fails_is_one_line_naming_its_log(tmp_path):
    """A bad scene setting is refused before any DEM; DEMs that fail (a
    bed file that is none) are one line naming their logs."""
    r = cli("replicates", TINY, "-o", tmp_path / "bad", "-k", "2", "--set", "time.dt=1.0")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "time.dt = 1.0 s" in r.stderr
    assert not (tmp_path / "bad").exists()
    (tmp_path / "bed.xml.bz2").write_bytes(b"not a bed")
    r = cli("replicates", TINY, "-o", tmp_path, "-k", "2", "--workers", "2", timeout=600)
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    logs = [str(tmp_path / f"replicate{k}.log") for k in (0, 1)]
    assert "2 replicate DEM(s) failed" in r.stderr and all(log in r.stderr for log in logs)
    assert not list(tmp_path.glob("replicate*.h5"))
    r = cli("replicates", TINY, "-o", tmp_path, "-k", "1")
    assert r.returncode == 2 and "--count 1: replicates side by side are 2 or more" in r.stderr


def test_replicates_on_a_dask_cluster_are_those_on_processes(recorded, tmp_path):
    """--scheduler: the same replicates recorded by a Dask cluster's workers
    (a LocalCluster of two processes, by its tcp address), from the same
    bed, to the bit (YADE on one thread is deterministic)."""
    distributed = pytest.importorskip("distributed")
    out, args = recorded
    (tmp_path / "d").mkdir()
    shutil.copy(out / "bed.xml.bz2", tmp_path / "d")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        r = cli(*_args(tmp_path / "d"), "--scheduler", cluster.scheduler_address, timeout=600)
    assert r.returncode == 0, r.stderr
    for k in (0, 1):
        a, b = (read_recording(f / f"replicate{k}.h5") for f in (out, tmp_path / "d"))
        assert np.array_equal(a.x1, b.x1) and np.array_equal(a.T1, b.T1)
        assert a.n_contact_rows == b.n_contact_rows
