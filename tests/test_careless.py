"""Careless use of sweep, compare, heating, chains, thermal cases and walls.

Each case is one a careless user hits: what an earlier run wrote stays
byte for byte unless the new run succeeds whole; answers that would look
right and are not are refused; a bad value or a full disk is one line and
exit status 2, never a traceback.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from extrapolate.files.inputs import open_inputs
from extrapolate.files.series import load_series
from extrapolate.analysis import compare, estimators, sweep, verdicts
from extrapolate.files import series, synthetic
from extrapolate.dem import scene
from extrapolate.cli import main
from extrapolate.method.extrapolation import Settings
from extrapolate.files.recording import RecordingError, read_recording
from conftest import ROOT, cli, small_disk_at, tree
N = 120


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    folder = tmp_path_factory.mktemp("careless")
    synthetic.recording(folder / "rec.h5", n=N, samples=40, rng=1)
    synthetic.recording(folder / "rec2.h5", n=N, samples=40, rng=2, periods=2)
    synthetic.recording(folder / "wall.h5", n=N, samples=40, rng=1, wall_temperature=80.0)
    return folder


@pytest.fixture
def files(pristine, tmp_path):
    for p in pristine.iterdir():
        shutil.copy(p, tmp_path / p.name)
    return tmp_path


# ------------------------------------------------------------------ sweeps

def test_a_failing_sweep_leaves_the_earlier_one_whole(files, capsys):
    """A later case that cannot run (299 temperatures for 120 particles) is
    found before the first case runs: the earlier sweep's files and CSV
    stay byte for byte, and nothing new (no hidden folder) is left."""
    np.save(files / "ok.npy", np.full(N, 20.0))
    np.save(files / "short.npy", np.full(N - 1, 20.0))
    out = files / "sweep"
    assert main(["sweep", str(files / "rec.h5"), "-o", str(out), "--periods", "5",
                 "--initial", str(files / "ok.npy")]) == 0
    before = tree(out)
    assert main(["sweep", str(files / "rec.h5"), "-o", str(out), "--periods", "3",
                 "--initial", str(files / "ok.npy"), str(files / "short.npy")]) == 2
    assert "short.npy" in capsys.readouterr().err
    assert tree(out) == before and sorted(os.listdir(out)) == sorted(before)


def test_a_sweep_that_fails_while_running_replaces_nothing(files, monkeypatch):
    """A case that fails in the middle of the sweep (here: the second run
    raises) leaves the earlier files and CSV as they were, and no file of
    the new sweep."""
    out = files / "sweep"
    assert main(["sweep", str(files / "rec.h5"), "-o", str(out), "--periods", "4",
                 "--conductivity", "20", "50"]) == 0
    before = tree(out)
    calls = []
    real = sweep.run

    def failing(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise OSError("the second case failed")
        return real(*args, **kwargs)
    monkeypatch.setattr(sweep, "run", failing)
    assert main(["sweep", str(files / "rec.h5"), "-o", str(out), "--periods", "2",
                 "--conductivity", "20", "50"]) == 2
    assert len(calls) == 2 and tree(out) == before and sorted(os.listdir(out)) == sorted(before)


def test_initial_fields_of_one_name_in_two_folders_get_two_files(files):
    for d, T in (("a", 20.0), ("b", 30.0)):
        os.makedirs(files / d)
        np.save(files / d / "T.npy", np.full(N, T))
    out = files / "sweep"
    rows = sweep.sweep(files / "rec.h5", out, Settings(periods=2),
                       sweep.cases(initial=[str(files / "a" / "T.npy"),
                                            str(files / "b" / "T.npy")]), progress=None)
    names = [r["file"] for r in rows]
    assert len(set(names)) == 2
    for name, T in zip(names, (20.0, 30.0)):
        with h5py.File(out / name) as f:        # a uniform start stays uniform
            np.testing.assert_allclose(f["/periods/temperature"][()], T, rtol=1e-12)
    with pytest.raises(ValueError, match="given twice"):
        sweep.sweep(files / "rec.h5", out, Settings(periods=2),
                    sweep.cases(conductivity=[2.0, 2.0]), progress=None)


def test_an_interrupted_parallel_sweep_leaves_no_partial_file(tmp_path, wait_for):
    """SIGTERM while two workers each write a case: no .part file, no
    hidden folder, and the earlier sweep's files as they were."""
    synthetic.recording(tmp_path / "big.h5", n=2000, samples=200, rng=3)
    out = tmp_path / "sweep"
    assert cli("sweep", tmp_path / "big.h5", "-o", out, "--periods", "1",
               "--conductivity", "20", "50").returncode == 0
    before = tree(out)
    p = subprocess.Popen([sys.executable, "-m", "extrapolate", "sweep", str(tmp_path / "big.h5"),
                          "-o", str(out), "--periods", "3000", "--conductivity", "20", "50",
                          "--workers", "2"], cwd=ROOT, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: len([f for _, _, fs in os.walk(out) for f in fs if f.endswith(".part")])
             >= 2, p, "both workers writing their files")
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=600)
    assert p.returncode == 143 and "Traceback" not in err
    assert tree(out) == before and sorted(os.listdir(out)) == sorted(before)


def test_the_recorded_case_needs_no_overlaps(files):
    """A sweep of the recording's own case replays its conductances: it
    does not need the overlaps, and says so when asked for another case."""
    with h5py.File(files / "rec.h5", "r+") as f:
        del f["/record/contacts/overlap"]
    rows = sweep.sweep(files / "rec.h5", files / "s", Settings(periods=2), sweep.cases(),
                       progress=None)
    assert [r["file"] for r in rows] == ["recorded.h5"]
    with pytest.raises(RecordingError, match="thermal case other than the recording's"):
        sweep.sweep(files / "rec.h5", files / "s", Settings(periods=2),
                    sweep.cases(conductivity=[3.0]), progress=None)


def test_an_output_folder_that_is_a_file_is_named(files, capsys):
    assert main(["sweep", str(files / "rec.h5"), "-o", str(files / "rec2.h5"),
                 "--conductivity", "1"]) == 2
    assert "is a file: give a folder" in capsys.readouterr().err


# ------------------------------------------------- answers that look right

def test_a_recording_is_not_an_extrapolation(files, capsys):
    """compare REC REC reported 0 % error: the second file must be an
    extrapolation."""
    x = read_recording(files / "rec.h5").x0
    with h5py.File(files / "rec.h5", "r+") as f:     # give it a DEM reference
        f["/reference/time"] = [f.attrs["t1"]]
        f["/reference/temperature"] = f["/record/t1/temperature"][()][None]
        f["/reference/position"] = x[None]
    shutil.copy(files / "rec.h5", files / "copy.h5")
    for other in ("rec.h5", "copy.h5"):
        assert main(["compare", str(files / "rec.h5"), str(files / other), "--cells", "5"]) == 2
        assert "not an extrapolation" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["/record/t0/temperature", "/record/t1/temperature"])
def test_temperatures_are_absolute(files, name):
    with h5py.File(files / "rec.h5", "r+") as f:
        T = f[name][()]
        T[7] = -990.0
        f[name][...] = T
    with pytest.raises(RecordingError, match=f"{name}: must be > 0 K, got -990.0 at index 7"):
        read_recording(files / "rec.h5")


def test_wall_and_initial_temperatures_are_absolute(files, capsys):
    with h5py.File(files / "wall.h5", "r+") as f:
        f.attrs["wall_temperature"] = -50.0
    with pytest.raises(RecordingError, match="wall_temperature.*must be > 0 K"):
        read_recording(files / "wall.h5")
    np.save(files / "neg.npy", np.full(N, -500.0))
    assert main(["run", str(files / "rec.h5"), "-o", str(files / "e.h5"), "--initial",
                 str(files / "neg.npy"), "--quiet"]) == 2
    assert "absolute, > 0 K; got -500.0 at index 0" in capsys.readouterr().err
    assert not (files / "e.h5").exists()


def _double_row(f, group, columns, k):
    """Row k of `group` written twice (its copy right after it)."""
    for c in columns:
        d = f[f"{group}/{c}"]
        a = d[()]
        d.resize(len(a) + 1, axis=0)
        d[...] = np.insert(a, k + 1, a[k])


def test_a_pair_twice_in_one_sample_is_refused(files, capsys):
    """The same pair twice at one sample doubled its conductance."""
    with h5py.File(files / "rec.h5", "r+") as f:
        k = len(f["/record/contacts/i"]) - 9
        _double_row(f, "/record/contacts", ("sample", "i", "j", "conductance", "overlap"), k)
    assert main(["run", str(files / "rec.h5"), "-o", str(files / "e.h5"), "--quiet"]) == 2
    assert f"row {k + 1}: the pair" in capsys.readouterr().err
    with h5py.File(files / "wall.h5", "r+") as f:
        _double_row(f, "/record/wall", ("sample", "i", "conductance", "overlap"), 5)
    with pytest.raises(RecordingError, match="/record/wall: row 6: particle .* twice"):
        read_recording(files / "wall.h5").check_rows(chunk_rows=7)


def test_unsorted_pairs_are_unique_too(files):
    """Rows of a sample in any order: a repeat is found all the same, and
    none is reported where there is none."""
    from extrapolate.method.collisions import first_repeat
    rng = np.random.default_rng(0)
    sample = np.repeat(np.arange(50), 30)
    i = rng.integers(0, 40, len(sample))
    j = i + 1 + rng.integers(0, 40, len(sample))
    key = sample * 10**6 + i * 1000 + j
    _, first = np.unique(key, return_index=True)
    keep = np.sort(first)                      # unique pairs per sample, shuffled order
    assert first_repeat(sample[keep], i[keep], j[keep], 100) == -1
    dup = np.insert(keep, 17, keep[3])         # row 17 repeats row 3 (same sample)
    got = first_repeat(sample[dup], i[dup], j[dup], 100)
    brute = next(k for k in range(len(dup)) if any(
        (sample[dup[m]], i[dup[m]], j[dup[m]]) == (sample[dup[k]], i[dup[k]], j[dup[k]])
        for m in range(k)))
    assert got == brute


def test_a_twin_of_another_system_is_refused_without_scenes(files):
    """Neither file names a scene: a heated-wall twin, or one of other
    particles, is still no yardstick of an adiabatic DEM."""
    rec = read_recording(files / "rec.h5", rows=False)
    for mutate, said in ((lambda f: f.attrs.update(wall_temperature=80.0), "wall_temperature"),
                         (lambda f: f["/particles/radius"].__setitem__(0, 0.004),
                          "/particles/radius"),
                         (lambda f: f.attrs.update(dt=2e-4), "attribute dt")):
        shutil.copy(files / "rec.h5", files / "twin.h5")
        with h5py.File(files / "twin.h5", "r+") as f:
            f.attrs["recording_id"] = "another run"
            mutate(f)
        with pytest.raises(compare.CompareError, match=f"not a twin.*{said}"):
            series.check_twin(files / "twin.h5", rec)
    # the same system, another run: accepted, with its reference boundaries
    theirs = read_recording(files / "rec2.h5", rows=False).reference_time
    assert np.array_equal(series.check_twin(files / "rec2.h5", rec),
                          np.zeros(0) if theirs is None else theirs)


def test_tables_with_the_chain_none_are_refused(files, capsys):
    assert main(["run", str(files / "rec2.h5"), "-o", str(files / "e.h5"), "--tables", "2",
                 "--chain", "none", "--quiet"]) == 2
    assert "chain none" in capsys.readouterr().err and not (files / "e.h5").exists()


def test_scenes_with_absurd_steps_or_facets_are_refused(tmp_path):
    path = os.path.join(ROOT, "scenes", "tiny.toml")
    with pytest.raises(scene.SceneError, match="time.dt = 1e-300 s makes the run"):
        scene.load(path, {"time.dt": 1e-300})
    with pytest.raises(scene.SceneError, match=r"drum.segments = 100000000 .* in \[8, 10000\]"):
        scene.load(path, {"drum.segments": 10**8})
    (tmp_path / "bin.toml").write_bytes(b"\x00\x01\xff\xfe")
    with pytest.raises(scene.SceneError, match="is not text"):
        scene.load(tmp_path / "bin.toml")
    with pytest.raises(scene.SceneError, match="is a folder"):
        scene.load(tmp_path)


# ---------------------------------------------------------------- crashes

@pytest.mark.parametrize("option,value,said", [
    ("--cache", "inf", "--cache: must be a finite size"),
    ("--chain-seed", str(2**70), "--chain-seed: must be a whole number from 0"),
    ("--chain-seed", "-1", "--chain-seed: must be a whole number from 0"),
    ("--periods", "-3", "--periods: must be a whole number from 0 to"),
    ("--max-duration", str(10**23), "--max-duration: must be a whole number from 1 to"),
    ("--periods", "1.5", "--periods: must be a whole number, got '1.5'"),
])
def test_bad_numbers_are_one_line(files, capsys, option, value, said):
    with pytest.raises(SystemExit) as e:
        main(["run", str(files / "rec.h5"), "-o", str(files / "e.h5"), option, value])
    assert e.value.code == 2 and said in capsys.readouterr().err


def test_a_twin_that_shares_no_boundary_is_named(tmp_path):
    """A twin whose reference times match none of the recording's (it
    raised IndexError)."""
    from test_compare import _other, _reference
    x, T, _, _ = _reference(tmp_path / "rec.h5")
    _reference(tmp_path / "twin.h5", rng=1)
    _other(tmp_path / "ext.h5", x, T)
    with h5py.File(tmp_path / "twin.h5", "r+") as f:
        f["/reference/time"][...] = f["/reference/time"][()] + 0.123
    with pytest.raises(compare.CompareError, match="none of its 5 boundaries"):
        compare.compare(open_inputs(tmp_path / "rec.h5", [tmp_path / "ext.h5"],
                                    [tmp_path / "twin.h5"]), cells=10)


#: `python3 -m extrapolate ARGS`, once the interpreter has started and found
#: the package (a Ctrl-C before that is Python's own start-up, no program's)
AFTER_START = ("import sys, runpy, extrapolate; print('started', file=sys.stderr, flush=True); "
               "runpy.run_module('extrapolate', run_name='__main__', alter_sys=True)")


def test_ctrl_c_while_loading_is_one_line():
    """Ctrl-C in the first moments of a command (numpy, h5py and numba
    still loading): exit status 130, no traceback."""
    for delay in (0.05, 0.1, 0.15, 0.2, 0.3):
        p = subprocess.Popen([sys.executable, "-c", AFTER_START, "run", "x.h5", "-o", "y.h5"],
                             cwd=ROOT, stderr=subprocess.PIPE, text=True)
        assert p.stderr.readline() == "started\n"
        time.sleep(delay)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=60)
        assert p.returncode in (130, 2) and "Traceback" not in err, err


@pytest.fixture
def small_disk(tmp_path):
    disk = small_disk_at(tmp_path, "600k")
    yield disk
    subprocess.run(["umount", str(disk)])


def test_a_full_disk_is_one_line(files, small_disk):
    """extrapolate run onto a disk that fills while it writes: exit 2, one
    line naming the file (no traceback, no segfault), the earlier output
    kept, no temporary file left."""
    # tables large enough to fill 600 kB through the filters (40 samples did not)
    synthetic.recording(files / "big.h5", n=1500, samples=400, rng=4)
    (small_disk / "e.h5").write_bytes(b"earlier")
    r = cli("run", files / "big.h5", "-o", small_disk / "e.h5", "--periods", "3", "--quiet")
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "e.h5: the disk is full" in lines[0], r.stderr
    assert "collision tables" in lines[0]
    assert os.listdir(small_disk) == ["e.h5"] and (small_disk / "e.h5").read_bytes() == b"earlier"
    r = cli("compare", files / "rec.h5", files / "rec2.h5", "--report", small_disk / "r.json")
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize("workers", ["1", "2"])
def test_a_sweep_that_fills_the_disk_names_its_output_not_its_hidden_folder(files, small_disk,
                                                                            workers):
    """One line naming OUTDIR/NAME.h5 and OUTDIR (not the hidden staging
    folder), no h5py traceback from a pool's process, nothing left in
    OUTDIR."""
    synthetic.recording(files / "big.h5", n=1500, samples=40, rng=4)
    out = small_disk / "out"
    r = subprocess.run([sys.executable, "-X", "faulthandler", "-m", "extrapolate", "sweep",
                        files / "big.h5", "-o", out, "--conductivity", "1", "2", "3",
                        "--periods", "3", "--workers", workers],
                       cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    # a worker's crash would print here too; a case may end before the disk fills
    lines = [s for s in r.stderr.strip().splitlines() if not s.startswith("[sweep] 1/3")]
    assert len(lines) == 1, r.stderr
    # which case meets the full disk first is the workers' race; a case that
    # starts after another filled the disk may be refused for its room
    assert (re.search(f"{out}/conductivity=[123].0.h5: the disk is full", lines[0])
            and f"{out} has" in lines[0]) or f"the disk of {out} has" in lines[0], lines[0]
    assert ".sweep." not in lines[0]
    assert os.listdir(out) == []


# --------------------------------------------------------------- messages

DIES_AFTER_T1 = """
import os, sys, numpy as np
from extrapolate.files.recording_writer import RecordingWriter
n = 50
x = np.random.default_rng(0).uniform(0, 0.1, (n, 3))
w = RecordingWriter(sys.argv[1], {"radius": np.full(n, 0.005), "mass": np.full(n, 1e-3),
                                  "heat_capacity": np.full(n, 0.84),
                                  "conductivity": np.full(n, 2.0)},
                    {"dt": 1e-4, "t0": 1.0, "t1": 1.0001, "sample_every": 1}, x,
                    np.full(n, 20.0), reference=True)
w.add_samples(np.array([1.0]), np.array([0]), np.array([0]), np.array([1]), np.array([0.1]),
              np.array([0.0]))
w.set_t1(x, np.full(n, 20.0))
for k in range(3):
    w.add_reference(1.0001 * (k + 1), x, np.full(n, 20.0 - k))
os._exit(0)                      # dies like a killed DEM: the file is never closed
"""


def test_a_partial_recording_is_readable_by_every_command(tmp_path):
    """A DEM killed after t1 leaves OUT.partial.h5 with HDF5's write flag
    set: vtk and compare --twin read it (they failed with "file is already
    open for write"), and run says it died after t1."""
    part = tmp_path / "rec.partial.h5"
    subprocess.run([sys.executable, "-c", DIES_AFTER_T1, str(part)], cwd=ROOT, check=True)
    r = cli("vtk", part, tmp_path / "vtk", "--quiet")
    assert r.returncode == 0, r.stderr
    assert len([f for f in os.listdir(tmp_path / "vtk") if f.endswith(".vtp")]) == 3
    r = cli("run", part, "-o", tmp_path / "e.h5", "--quiet")
    assert r.returncode == 2 and "stopped after t1, during its reference periods" in r.stderr
    assert len(load_series(part).time) == 3          # what compare --twin reads


def test_messages_name_what_to_change(files, capsys):
    assert main(["run", str(files / "wall.h5"), "-o", str(files / "e.h5"), "--law", "kern",
                 "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "conductance law 'kern': it has no limit against a wall" in err
    assert "/record/wall/the" not in err
    with h5py.File(files / "wall.h5", "r+") as f:
        del f["/record/wall/overlap"]
    assert main(["run", str(files / "wall.h5"), "-o", str(files / "e.h5"), "--conductivity",
                 "3", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "no /record/wall/overlap" in err and "/record/contacts/overlap" not in err
    with h5py.File(files / "rec.h5", "r+") as f:
        d = f["/particles/conductivity"]
        d[3] = -1.0
    with pytest.raises(RecordingError, match=r"must be >= 0 W/\(m K\), got -1.0 at index 3"):
        read_recording(files / "rec.h5")
    assert main(["run", str(files), "-o", str(files / "e.h5")]) == 2
    assert "a folder, not an HDF5 file" in capsys.readouterr().err


# ------------------------------------------------------- last turn's pieces

def test_sweep_of_a_motion_only_recording_is_one_line(tmp_path, capsys):
    """A recording of the motion only (no contacts, no temperatures): the
    sweep is refused in one line (it was a TypeError after the run)."""
    synthetic.recording(tmp_path / "m.h5", n=60, samples=20, thermal=False)
    assert main(["sweep", str(tmp_path / "m.h5"), "-o", str(tmp_path / "s"), "--periods", "2"]) == 2
    assert "motion only" in capsys.readouterr().err
    assert not (tmp_path / "s" / "sweep.csv").exists()


def _with_reference(path, T_ref, drop=()):
    """A synthetic recording at `path` given /reference boundaries (at t1
    + k tau, positions of t1) with the temperatures T_ref (P+1, N) K,
    without the datasets named in `drop`."""
    synthetic.recording(path, n=N, samples=40, rng=1)
    with h5py.File(path, "a") as f:
        t1, tau = f.attrs["t1"], f.attrs["t1"] - f.attrs["t0"]
        x1 = f["/record/t1/position"][()]
        g = f.create_group("reference")
        data = {"time": t1 + tau * np.arange(len(T_ref)), "temperature": T_ref,
                "position": np.repeat(x1[None], len(T_ref), 0)}
        for k, v in data.items():
            if k not in drop:
                g[k] = v


def test_check_of_a_bed_at_one_temperature_is_one_line(tmp_path, capsys):
    """A bed at one temperature has no spread to decay: refused, not
    `+nan% +- nan%`."""
    _with_reference(tmp_path / "r.h5", np.full((12, N), 20.0))
    assert main(["check", str(tmp_path / "r.h5")]) == 2
    err = capsys.readouterr().err
    assert "at one temperature" in err and "nan" not in err


def test_a_reference_without_positions_is_one_line(tmp_path, capsys):
    rng = np.random.default_rng(0)
    _with_reference(tmp_path / "r.h5", 20 + rng.random((12, N)), drop=("position",))
    assert main(["check", str(tmp_path / "r.h5")]) == 2
    assert "no position" in capsys.readouterr().err


def test_compare_of_a_small_bed_takes_fewer_cells(tmp_path, capsys):
    """compare's default cells fit the bed (one per 10 particles below
    2,000); too many cells asked is named by its option, --cells."""
    rng = np.random.default_rng(0)
    rec = tmp_path / "r.h5"
    _with_reference(rec, 20 + rng.random((3, N)))
    assert main(["run", str(rec), "-o", str(tmp_path / "e.h5"), "--periods", "2", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["compare", str(rec), str(tmp_path / "e.h5"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["cells"] == N // 10
    assert main(["compare", str(rec), str(tmp_path / "e.h5"), "--cells", str(N + 1)]) == 2
    assert "--cells must be between 1 and the number of particles" in capsys.readouterr().err


def test_too_many_reference_periods_are_named(capsys):
    """time.reference_periods = 1e9 is blamed on itself, not on time.dt."""
    with pytest.raises(scene.SceneError, match="time.reference_periods = 1000000000 makes"):
        scene.load(os.path.join(ROOT, "scenes", "tiny.toml"), {"time.reference_periods": 10**9})


def test_vtk_into_a_file_is_one_line(tmp_path, capsys):
    rng = np.random.default_rng(0)
    _with_reference(tmp_path / "r.h5", 20 + rng.random((3, N)))
    (tmp_path / "afile").write_text("mine")
    assert main(["vtk", str(tmp_path / "r.h5"), str(tmp_path / "afile"), "--quiet"]) == 2
    assert "a file, not a folder" in capsys.readouterr().err
    assert (tmp_path / "afile").read_text() == "mine"


def test_study_of_a_dem_killed_after_t1_says_so(tmp_path, capsys):
    """A recording whose DEM died in its reference periods (t1 written,
    complete false): the study says it stopped after t1, not before."""
    rng = np.random.default_rng(0)
    _with_reference(tmp_path / "r.h5", 20 + rng.random((3, N)))
    with h5py.File(tmp_path / "r.h5", "a") as f:
        f.attrs["complete"] = False
    assert main(["study", str(tmp_path / "r.h5"), "--csv", str(tmp_path / "s.csv")]) == 2
    assert "stopped after t1, during its reference periods" in capsys.readouterr().err


# ------------------------------------------------------------ round five

def test_a_sample_factor_longer_than_a_period_is_refused(tmp_path, capsys):
    """On a recording of several periods, a sample factor beyond one
    period's samples (but within the whole recording's) would let a kept
    contact act longer than its period: refused, naming the table's
    samples; the largest that fits runs, and with --group 2 twice that."""
    synthetic.recording(tmp_path / "r.h5", n=N, samples=400, rng=1, periods=4)
    out = tmp_path / "e.h5"
    for factor in (400, 200, 101):
        assert main(["run", str(tmp_path / "r.h5"), "-o", str(out), "--sample-factor",
                     str(factor), "--quiet", "--no-interval"]) == 2
        err = capsys.readouterr().err
        assert f"--sample-factor {factor} is larger than the 100 contact samples" in err
        assert not out.exists()
    assert main(["run", str(tmp_path / "r.h5"), "-o", str(out), "--sample-factor", "100",
                 "--periods", "2", "--quiet", "--no-interval"]) == 0
    assert main(["run", str(tmp_path / "r.h5"), "-o", str(tmp_path / "g.h5"), "--sample-factor",
                 "200", "--group", "2", "--periods", "2", "--quiet", "--no-interval"]) == 0


def test_the_same_twin_twice_is_refused(tmp_path, capsys):
    """A twin given twice (or a copy of it: the same recording_id) would
    count as two DEMs of the ensemble: refused in one line."""
    from test_compare import _other, _reference
    x, T, _, _ = _reference(tmp_path / "rec.h5")
    _reference(tmp_path / "twin.h5", rng=1)
    _other(tmp_path / "ext.h5", x, T)
    shutil.copy(tmp_path / "twin.h5", tmp_path / "copy.h5")
    for again in ("twin.h5", "copy.h5"):
        with pytest.raises(compare.CompareError, match="the same DEM run as the twin"):
            open_inputs(tmp_path / "rec.h5", [tmp_path / "ext.h5"],
                        [tmp_path / "twin.h5", tmp_path / again])
    one = open_inputs(tmp_path / "rec.h5", [tmp_path / "ext.h5"], [tmp_path / "twin.h5"])
    assert len(compare.compare(one, cells=10).others) == 2


def test_run_of_a_motion_only_recording_says_it_has_no_interval(tmp_path, capsys):
    """run of a recording without a heat engine writes its extrapolation
    and says there is no interval, exit 0 (it was a KeyError, exit 1)."""
    synthetic.recording(tmp_path / "m.h5", n=60, samples=20, thermal=False)
    assert main(["run", str(tmp_path / "m.h5"), "-o", str(tmp_path / "e.h5"), "--periods", "2",
                 "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "motion only" in out["interval_relative"] and out["heating_times_after_t1"] == {}
    with h5py.File(tmp_path / "e.h5") as f:
        assert f.attrs["complete"]


@pytest.mark.parametrize("periods, samples, recorded, words", [
    (1, 40, 1, "an interval needs 4 recorded periods or more (time.recorded_periods): "),
    (2, 80, 8, "no heating time is reached within the 11 periods"),
])
def test_why_there_is_no_interval_is_the_reason(tmp_path, capsys, periods, samples, recorded,
                                                words):
    """A one-period recording lacks recorded periods (it was blamed on the
    chain); an extrapolation too short to reach a heating time of a
    recording of 8 is too short (it was told to record 4 or more)."""
    synthetic.recording(tmp_path / "r.h5", n=N, samples=samples, rng=1, periods=recorded)
    assert main(["run", str(tmp_path / "r.h5"), "-o", str(tmp_path / "e.h5"), "--periods",
                 str(periods), "--quiet"]) == 0
    assert words in json.loads(capsys.readouterr().out)["interval_relative"]


def test_a_uniform_start_gives_no_heating_times_and_no_warning(tmp_path, capsys):
    """A recording whose bed is at one temperature from t0: no gap (no
    particle is hot), no spread to fall: no heating times, and no numpy
    warning on the way."""
    synthetic.recording(tmp_path / "r.h5", n=N, samples=80, rng=1, periods=8)
    with h5py.File(tmp_path / "r.h5", "a") as f:
        for name in ("record/t0/temperature", "record/t1/temperature",
                     "record/boundaries/temperature"):
            f[name][...] = 300.0
    assert main(["run", str(tmp_path / "r.h5"), "-o", str(tmp_path / "e.h5"), "--periods", "3",
                 "--quiet"]) == 0
    got = capsys.readouterr()
    assert "warning" not in got.err and json.loads(got.out)["heating_times_after_t1"] == {}


def test_check_of_a_damaged_inner_boundary_is_one_line(tmp_path, capsys):
    """A recorded boundary whose every particle is at 20 K, between
    boundaries with a spread, is damage (conduction evens a bed out only
    in infinite time): refused naming the dataset and its index, not a
    bias of +- 35741 % and a numpy warning."""
    from test_trust import rigid
    rigid(tmp_path / "r.h5", recorded=8, P=2)
    with h5py.File(tmp_path / "r.h5", "a") as f:
        f["record/boundaries/temperature"][3] = 20.0
    assert main(["check", str(tmp_path / "r.h5")]) == 2
    err = capsys.readouterr().err
    assert "/record/boundaries/temperature[3]: the bed at one temperature (20 K)" in err
    assert len(err.strip().splitlines()) == 1


def test_an_undecided_recorded_check_asks_for_recorded_periods():
    """The cross-validation over recorded periods that cannot decide asks
    for more recorded periods, not for reference periods the recording
    may not have."""
    b = estimators.Bias(-0.1, -0.1, 0.01, 0.5, 8)
    assert "more recorded periods would tell" in verdicts.verdict(b, "recorded")
    assert "more reference periods would tell" in verdicts.verdict(b)


@pytest.mark.parametrize("options, words", [
    (["--chains", "blocks", "--groups", "2"],
     "no chain blocks of 2, 4, 8 tables fits it: a pairing period of M recorded periods gives "
     "R // M tables (1 with M = 2; --tables"),
    (["--tables", "3"], "no chain cycle of 3 tables fits it"),
    (["--groups", "3"], "no pairing period of 3 recorded periods fits it (--groups: choose M <= 2)"),
])
def test_study_refusals_name_the_option_that_does_not_fit(tmp_path, capsys, options, words):
    from test_trust import rigid
    rigid(tmp_path / "r.h5", recorded=2, P=4)
    assert main(["study", str(tmp_path / "r.h5"), "--csv", str(tmp_path / "s.csv"), "--grid",
                 "small", *options]) == 2
    assert words in capsys.readouterr().err and not (tmp_path / "s.csv").exists()
