"""The drum on YADE's MPI (yade_scripts/drum_mpi.py), mechanics only, on the
tiny drum: three ranks (oversubscribed on two cores), the merged recording's
contacts against the gathered positions, its extrapolation, refusals."""
import os
import shutil
import subprocess

import h5py
import numpy as np
import pytest

from extrapolate.dem.contacts import ContactFinder
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from extrapolate.files.recording import read_recording
from yade_run import ROOT, TINY, needs_yade, yade

DRUM_MPI = os.path.join(ROOT, "yade_scripts", "drum_mpi.py")
MECHANICS = 'scene.effects=["gravity","rotation","rolling_resistance"]'
SHORT = [MECHANICS, "time.reference_periods=0", "time.tau=0.02", "time.recorded_periods=2",
         "time.position_every=1"]          # 2 x 400 steps, positions at every contact sample

pytestmark = [needs_yade, pytest.mark.yade,
              pytest.mark.skipif(shutil.which("mpiexec") is None, reason="no mpiexec")]


def mpiexec(ranks, *args, timeout=300):
    return subprocess.run(["mpiexec", "--allow-run-as-root", "--oversubscribe", "-n", str(ranks),
                           "yade", "-n", "-x", DRUM_MPI, *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def mpi_recording(tmp_path_factory):
    """Three ranks from a bed that rank 0 makes (it does not exist yet)."""
    folder = tmp_path_factory.mktemp("mpi")
    out, bed = folder / "rec.h5", folder / "bed.xml.bz2"
    p = mpiexec(3, TINY, out, f"bed={bed}", *SHORT)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    return out, bed, p.stdout


def test_merged_contacts_are_those_of_the_gathered_positions(mpi_recording):
    out, bed, log = mpi_recording
    assert sorted(os.listdir(out.parent)) == ["bed.xml.bz2", "rec.h5"]    # parts merged, gone
    assert "merged 2 parts" in log
    rec = read_recording(out)
    assert rec.complete and rec.T1 is None and rec.recorded_periods == 2
    with h5py.File(out) as f:
        X = f["record/positions/position"][:]
        S = len(f["record/sample_time"])
        np.testing.assert_array_equal(f["record/positions/time"][:], f["record/sample_time"][:])
        s, i, j = (f["record/contacts"][k][:] for k in ("sample", "i", "j"))
        r = f["particles/radius"][:]
        x0, T0 = f["record/t0/position"][:], f["record/t0/temperature"][:]
        assert f.attrs["mpi_ranks"] == 3 and f.attrs["mpi_lead_steps"] == 200
    overlap, q = rec.overlaps(), rec.overlap_quantum
    assert S == 800 and len(X) == S
    np.testing.assert_array_equal(X[0], x0)
    starts = np.searchsorted(s, np.arange(S + 1))
    for k in range(S):
        a, b, o = ContactFinder(r)(X[k])
        m = slice(starts[k], starts[k + 1])
        np.testing.assert_array_equal(i[m], a, err_msg=f"sample {k}")
        np.testing.assert_array_equal(j[m], b, err_msg=f"sample {k}")
        np.testing.assert_allclose(overlap[m], o, rtol=0, atol=q / 2 + 1e-15)
    assert len(s) > 200 * S                       # a packed bed: > 2 contacts a sphere
    # the scene's T(t0), hot left half, on the gathered bed at t0
    np.testing.assert_array_equal(T0, np.where(x0[:, 0] < np.median(x0[:, 0]), 30.0, 10.0))
    # nobody left the drum (radius 6 cm, spheres of 5 mm)
    assert (np.hypot(X[..., 0], X[..., 1]) < 0.06 - 0.005 + 1e-4).all()


def test_extrapolating_the_mpi_recording_conserves_heat_within_bounds(mpi_recording, tmp_path):
    out = tmp_path / "ext.h5"
    attrs = run(str(mpi_recording[0]), str(out), Settings(periods=20), progress=False)
    assert abs(attrs["energy_relative_drift"]) < 1e-12
    with h5py.File(out) as f:
        T = f["periods/temperature"][:]
    assert T.min() >= 10.0 - 1e-9 and T.max() <= 30.0 + 1e-9      # maximum principle
    assert T[-1].std() < 0.9 * T[0].std()                          # and it does conduct


@pytest.mark.parametrize("override, why", [
    ("time.reference_periods=1", "give time.reference_periods=0"),
    ('scene.effects=["gravity","rotation","conduction"]', "the effects conduction run on one"),
    ("time.perturbation=1e-7", "twins"),
])
def test_what_needs_one_process_is_refused_in_one_line(tmp_path, override, why):
    p = yade(DRUM_MPI, TINY, tmp_path / "rec.h5", f"bed={tmp_path / 'bed.xml.bz2'}",
             *SHORT, override, check=False)
    assert p.returncode == 2 and why in p.stderr and "Traceback" not in p.stderr
    assert os.listdir(tmp_path) == []


def test_one_rank_is_refused(mpi_recording, tmp_path):
    p = yade(DRUM_MPI, TINY, tmp_path / "rec.h5", f"bed={mpi_recording[1]}", *SHORT,
             check=False)
    assert p.returncode != 0 and "one MPI rank: run under mpiexec" in p.stderr
    assert not (tmp_path / "rec.h5").exists()


def test_one_rank_is_refused_before_the_bed_is_made(tmp_path):
    """Without mpiexec and with no bed yet: one line, exit 2, and no bed
    spun up first (it was made, then refused)."""
    p = yade(DRUM_MPI, TINY, tmp_path / "rec.h5", f"bed={tmp_path / 'bed.xml.bz2'}", *SHORT,
             check=False)
    assert p.returncode == 2, p.stderr[-2000:]
    assert "one MPI rank: run under mpiexec" in p.stderr and "Traceback" not in p.stderr
    assert "spin-up" not in p.stdout + p.stderr and os.listdir(tmp_path) == []


def test_the_usage_names_the_mpi_script():
    p = yade(DRUM_MPI, check=False)
    assert p.returncode != 0 and "yade_scripts/drum_mpi.py SCENE.toml OUT.h5" in p.stderr


def test_a_bad_input_is_one_line_under_mpiexec(tmp_path):
    """Every rank reads and refuses the scene alike before mpy starts: the
    refusal is printed once (by rank 0; it was once per rank), exit non-zero,
    nothing written."""
    p = mpiexec(3, TINY, tmp_path / "rec.h5", f"bed={tmp_path / 'bed.xml.bz2'}", *SHORT,
                "time.recorded_periods=0")
    ours = [line for line in p.stderr.splitlines() if line.startswith("[drum")]
    assert p.returncode != 0 and ours == [
        "[drum] error: scene key time.recorded_periods = 0 is out of range: it must be >= 1"]
    assert os.listdir(tmp_path) == []


@pytest.mark.parametrize("how", ["SIGTERM to mpiexec", "Ctrl-C to the job"])
def test_a_stopped_job_says_so_on_every_rank(mpi_recording, tmp_path, wait_for, how):
    """SIGTERM to mpiexec, or Ctrl-C to the whole job (SIGINT to its process
    group), while the DEM steps: every rank says in one line of the
    project's that it stopped and what is left on disk (it printed
    nothing: YADE's step loop kept Python's handlers from running before
    mpiexec killed the ranks); no recording is made."""
    import re
    import signal
    _, bed, _ = mpi_recording
    out = tmp_path / "rec.h5"
    log = tmp_path / "log.txt"
    with open(log, "w") as f:
        p = subprocess.Popen(["mpiexec", "--allow-run-as-root", "--oversubscribe", "-n", "3",
                              "yade", "-n", "-x", DRUM_MPI, TINY, str(out), f"bed={bed}",
                              MECHANICS, "time.reference_periods=0", "time.tau=0.5",
                              "time.recorded_periods=4"],
                             stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            wait_for(lambda: "the split into 2 slabs" in log.read_text(), p, "the split")
            if how.startswith("SIGTERM"):
                p.send_signal(signal.SIGTERM)
            else:
                os.killpg(p.pid, signal.SIGINT)
            p.wait(timeout=120)
        finally:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
    said = log.read_text()
    for rank in range(3):          # mpiexec passes a Ctrl-C on to its ranks as SIGTERM
        assert re.search(rf"\[drum-mpi\] (stopped by SIGTERM|interrupted \(Ctrl-C\)) on rank "
                         rf"{rank}: the complete parts stay on disk", said), said[-2000:]
    assert p.returncode != 0 and not out.exists()
