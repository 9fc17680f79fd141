"""Faults: bad files, careless commands and interruptions.

Each case asserts the exit status (or the exception), that the message
names the culprit, and that every input and earlier output is
byte-identical afterwards.
"""
import os
import signal
import subprocess
import sys

import h5py
import numpy as np
import pytest

from extrapolate.analysis import compare
from extrapolate.files import synthetic
from extrapolate.dem import scene
from extrapolate.cli import main
from extrapolate.files.inputs import open_inputs
from extrapolate.files.recording import RecordingError, read_recording
from extrapolate.files.series import load_series

from conftest import ROOT, digest

CHUNK = 64          # rows per validation chunk here: the faults sit past the first ones


def leftovers(folder):
    """Temporary files of unfinished outputs."""
    return [f for f in os.listdir(folder) if f.endswith(".part")]


@pytest.fixture(scope="module")
def pristine(tmp_path_factory):
    path = tmp_path_factory.mktemp("pristine") / "rec.h5"
    synthetic.recording(path, n=60, samples=40, rng=1)
    return path


@pytest.fixture
def rec(pristine, tmp_path):
    path = tmp_path / "rec.h5"
    path.write_bytes(pristine.read_bytes())
    return path


def late(f):
    """A row well past the first validation chunks."""
    return len(f["/record/contacts/i"]) - 7


def put(f, name, index, value):
    d = f[name]
    a = d[()]
    a[index] = value
    d[...] = a


def replace(f, name, data):
    units = f[name].attrs.get("units", "1")
    del f[name]
    f[name] = data
    f[name].attrs["units"] = units


def set_attr(name, value):
    def mutate(f):
        f.attrs[name] = value
    return mutate


def put_row(column, value):
    return lambda f: put(f, f"/record/contacts/{column}", late(f), value)


def swap_late(f):
    k = late(f)
    i, j = f["/record/contacts/i"][k], f["/record/contacts/j"][k]
    put(f, "/record/contacts/i", k, j)
    put(f, "/record/contacts/j", k, i)


def equal_late(f):
    put(f, "/record/contacts/j", late(f), f["/record/contacts/i"][late(f)])


def unsorted_late(f):
    put(f, "/record/contacts/sample", late(f), 0)


def float_indices(f):
    replace(f, "/record/contacts/i", f["/record/contacts/i"][()] + 0.5)


def shorter_column(f):
    d = f["/record/contacts/j"]
    d.resize(len(d) - 1, axis=0)


def rows_past_samples(f):
    d = f["/record/sample_time"]
    d.resize(len(d) - 1, axis=0)


def drop(*names):
    def mutate(f):
        for n in names:
            del f[n]
    return mutate


def per_particle(name, fn):
    return lambda f: replace(f, name, fn(f[name][()]))


def uneven_samples(f):
    put(f, "/record/sample_time", 5, f["/record/sample_time"][5] + 0.5 * f.attrs["dt"])


BAD_FILES = {
    # contact rows, the faults past the first chunks
    "j out of range": (put_row("j", 60), "/record/contacts/i, j"),
    "i = -1": (put_row("i", -1), "/record/contacts/i, j"),
    "i == j": (equal_late, "/record/contacts/i, j"),
    "i > j": (swap_late, "/record/contacts/i, j"),
    "unsorted rows": (unsorted_late, "ordered by sample"),
    "negative sample": (put_row("sample", -3), "negative sample index"),
    "fractional indices": (float_indices, "/record/contacts/i: must hold integers"),
    "NaN conductance": (put_row("conductance", np.nan), "/record/contacts/conductance"),
    "negative conductance": (put_row("conductance", -1.0), "/record/contacts/conductance"),
    "unequal columns": (shorter_column, "unequal length"),
    "rows past sample_time": (rows_past_samples, "/record/contacts/sample"),
    # timing
    "t1 against the samples": (lambda f: f.attrs.__setitem__("t1", 2 * f.attrs["t1"] - f.attrs["t0"]
                                                             + 1.0), "'t1'"),
    "dt infinite": (set_attr("dt", np.inf), "'dt': must be finite"),
    "t1 infinite": (set_attr("t1", np.inf), "'t1': must be finite"),
    "dt a string": (set_attr("dt", "1e-4"), "'dt': must be a number"),
    "dt negative": (set_attr("dt", -1e-4), "'dt'"),
    "sample_every fractional": (set_attr("sample_every", 1.5), "'sample_every'"),
    "sample_every against sample_time": (set_attr("sample_every", 2), "/record/sample_time"),
    "uneven sample times": (uneven_samples, "/record/sample_time"),
    "complete a string": (set_attr("complete", "yes"), "'complete'"),
    # physical values and shapes
    "radius zero": (per_particle("/particles/radius", lambda a: a * 0), "/particles/radius"),
    "radius negative": (per_particle("/particles/radius", lambda a: -a), "/particles/radius"),
    "radius too short": (per_particle("/particles/radius", lambda a: a[:-1]), "/particles/radius"),
    "mass negative": (per_particle("/particles/mass", lambda a: -a), "/particles/mass"),
    "conductivity negative": (per_particle("/particles/conductivity", lambda a: -a),
                              "/particles/conductivity"),
    "heat capacity zero": (per_particle("/particles/heat_capacity", lambda a: 0 * a),
                           "/particles/heat_capacity"),
    "material too long": (per_particle("/particles/body_id", lambda a: np.r_[a, 0]),
                          "/particles/body_id"),
    "T0 NaN": (per_particle("/record/t0/temperature", lambda a: np.r_[a[:-1], np.nan]),
               "/record/t0/temperature"),
    "positions 2-D": (per_particle("/record/t0/position", lambda a: a[:, :2]),
                      "/record/t0/position"),
    "some thermal datasets only": (drop("/record/t0/temperature", "/record/contacts/i"),
                                   "/record/t0/temperature"),
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_recording_refused(case, rec, tmp_path, capsys):
    mutate, culprit = BAD_FILES[case]
    with h5py.File(rec, "r+") as f:
        mutate(f)
    before = digest(rec)
    with pytest.raises(RecordingError, match=culprit.replace("(", r"\(")) as e:
        read_recording(rec, chunk_rows=CHUNK).check_rows(CHUNK)
    assert str(rec) in str(e.value)
    out = tmp_path / "x.h5"
    assert main(["run", str(rec), "-o", str(out), "--periods", "1", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert culprit in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert digest(rec) == before and not out.exists() and not leftovers(tmp_path)


def test_pristine_file_passes_with_small_chunks(pristine):
    rec = read_recording(pristine, chunk_rows=CHUNK)
    rec.check_rows(CHUNK)
    whole = read_recording(pristine)
    assert rec.n_contact_rows == whole.n_contact_rows > 10 * CHUNK
    np.testing.assert_array_equal(rec.offsets, whole.offsets)
    sample = rec.contacts()[0]
    np.testing.assert_array_equal(np.diff(rec.offsets), np.bincount(sample, minlength=40))


# ------------------------------------------------------------ outputs and inputs

def _outputs_over_inputs(rec, tmp_path):
    link = tmp_path / "link.h5"
    link.symlink_to(rec)
    hard = tmp_path / "hard.h5"
    os.link(rec, hard)
    return {
        "run -o the recording": ["run", str(rec), "-o", str(rec)],
        "run -o a symlink to it": ["run", str(rec), "-o", str(link)],
        "run -o a hard link to it": ["run", str(rec), "-o", str(hard)],
        "run -o through ..": ["run", str(rec), "-o", str(tmp_path / ".." / tmp_path.name / "rec.h5")],
        "compare --report the recording": ["compare", str(rec), str(rec), "--report", str(link)],
        "study --csv the recording": ["study", str(rec), "--csv", str(rec)],
    }


def test_no_command_writes_over_its_input(rec, tmp_path, capsys):
    before = digest(rec)
    for what, argv in _outputs_over_inputs(rec, tmp_path).items():
        assert main(argv) == 2, what
        err = capsys.readouterr().err
        assert "refusing to write over it" in err, what
        assert digest(rec) == before, what
    assert not leftovers(tmp_path)


def test_vtk_refuses_to_write_over_its_input(rec, tmp_path, capsys):
    ext = tmp_path / "ext.h5"
    assert main(["run", str(rec), "-o", str(ext), "--periods", "1", "--quiet"]) == 0
    (tmp_path / "vtk").mkdir()
    (tmp_path / "vtk" / "e_0001.vtp").symlink_to(ext)
    before = digest(ext)
    assert main(["vtk", str(ext), str(tmp_path / "vtk"), "--name", "e"]) == 2
    assert "refusing to write over it" in capsys.readouterr().err
    assert digest(ext) == before and not leftovers(tmp_path / "vtk")
    assert sorted(os.listdir(tmp_path / "vtk")) == ["e_0001.vtp"]


def test_outputs_that_cannot_be_written_are_refused_before_any_work(rec, tmp_path, capsys,
                                                                   monkeypatch):
    """An output that is a folder, or in a folder that does not exist: exit
    2 with one line naming it, before the pairing (or the comparison) starts."""
    def no_work(*args, **kwargs):
        raise AssertionError("work started before the outputs were checked")
    monkeypatch.setattr("extrapolate.method.chain.build", no_work)
    monkeypatch.setattr("extrapolate.analysis.compare.compare", no_work)
    missing = tmp_path / "no" / "such"
    for argv, said in (
            (["run", str(rec), "-o", str(tmp_path), "--quiet"], "is a folder"),
            (["run", str(rec), "-o", str(missing / "x.h5"), "--quiet"], "does not exist"),
            (["compare", str(rec), str(rec), "--report", str(tmp_path)], "is a folder"),
            (["study", str(rec), "--csv", str(missing / "s.csv")], "does not exist")):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert said in err and len(err.strip().splitlines()) == 1, err
    assert not missing.parent.exists() and not leftovers(tmp_path)


def test_run_that_would_fill_the_disk_refused_before_any_work(rec, tmp_path, capsys,
                                                             monkeypatch):
    """The stored boundaries need K / save_every x N x 32 bytes: more than
    the disk's free space is refused at once; storing fewer passes."""
    import shutil
    n = read_recording(rec, rows=False).n
    free = 50 * n * 32                      # room for 50 boundaries, tables aside
    monkeypatch.setattr(shutil, "disk_usage",
                        lambda path: shutil._ntuple_diskusage(10 * free, 9 * free, free))
    out = tmp_path / "x.h5"
    assert main(["run", str(rec), "-o", str(out), "--periods", "1000", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "1 x 1001 stored period boundaries" in err and "--save-every" in err
    assert not out.exists() and not leftovers(tmp_path)
    assert main(["run", str(rec), "-o", str(out), "--periods", "1000", "--save-every", "25",
                 "--quiet"]) == 0
    with h5py.File(out) as f:
        assert len(f["/periods/k"]) == 41


def test_a_recording_not_yet_renamed_is_named(rec, tmp_path, capsys):
    """OUT.h5 asked for while only OUT.partial.h5 exists (its DEM running,
    or dead): the message says so, and where the partial file is."""
    (tmp_path / "dem.partial.h5").write_bytes(rec.read_bytes())
    assert main(["run", str(tmp_path / "dem.h5"), "-o", str(tmp_path / "x.h5"), "--quiet"]) == 2
    assert "still running, or died" in capsys.readouterr().err


def test_an_extrapolation_is_not_taken_for_a_recording(rec, tmp_path, capsys):
    ext = tmp_path / "ext.h5"
    assert main(["run", str(rec), "-o", str(ext), "--periods", "1", "--quiet"]) == 0
    assert main(["run", str(ext), "-o", str(tmp_path / "again.h5"), "--quiet"]) == 2
    assert "an extrapolation (written by `extrapolate run`), not a recording" in \
        capsys.readouterr().err


def _earlier(rec, tmp_path):
    out = tmp_path / "ext.h5"
    assert main(["run", str(rec), "-o", str(out), "--periods", "2", "--quiet"]) == 0
    return out, digest(out)


@pytest.mark.parametrize("fault, status", [(KeyboardInterrupt, 130), (RuntimeError, None),
                                           (ValueError, 2), (OSError, 2)])
def test_failed_run_leaves_earlier_output(rec, tmp_path, monkeypatch, capsys, fault, status):
    """A failure after the input is read (here, in the replay) removes the
    temporary file and leaves the earlier output as it was."""
    out, before = _earlier(rec, tmp_path)
    capsys.readouterr()

    def broken(self, T, chunk):
        raise fault("injected")
    monkeypatch.setattr("extrapolate.method.replay._Pairwise.apply", broken)
    argv = ["run", str(rec), "-o", str(out), "--periods", "5", "--quiet"]
    if status is None:                      # not ours: a traceback is right
        with pytest.raises(RuntimeError):
            main(argv)
    else:
        assert main(argv) == status
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert digest(out) == before and not leftovers(tmp_path)


def test_bad_options_refused_before_any_output(rec, tmp_path, capsys):
    out = tmp_path / "x.h5"
    assert main(["run", str(rec), "-o", str(out), "--sample-factor", "41", "--quiet"]) == 2
    assert "larger than the 40 contact samples" in capsys.readouterr().err
    assert main(["run", str(rec), "-o", str(out), "--sample-factor", "40", "--quiet"]) == 0
    assert not leftovers(tmp_path)


def test_incomplete_extrapolation_refused(rec, tmp_path, capsys):
    ext = tmp_path / "ext.h5"
    assert main(["run", str(rec), "-o", str(ext), "--periods", "2", "--quiet"]) == 0
    with h5py.File(ext, "r+") as f:
        f.attrs["complete"] = False
    before = digest(ext)
    assert main(["vtk", str(ext), str(tmp_path / "vtk")]) == 2
    assert "incomplete" in capsys.readouterr().err
    with pytest.raises(compare.CompareError, match="incomplete"):
        load_series(ext)
    assert digest(ext) == before
    assert not (tmp_path / "vtk").exists() or not os.listdir(tmp_path / "vtk")


@pytest.mark.parametrize("with_id", [True, False])
def test_extrapolation_of_another_recording_refused(tmp_path, with_id):
    """Same particle count, another bed: refused, by the recording id or,
    for files written without one, by their content fingerprint."""
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    synthetic.recording(a, n=60, samples=40, rng=1)
    synthetic.recording(b, n=60, samples=40, rng=2)
    if not with_id:
        for p in (a, b):
            with h5py.File(p, "r+") as f:
                del f.attrs["recording_id"]
    ext = tmp_path / "ext.h5"
    assert main(["run", str(a), "-o", str(ext), "--periods", "1", "--quiet"]) == 0
    ra, rb = read_recording(a), read_recording(b)
    assert ra.identity.startswith("sha256:") != with_id
    assert load_series(ext, made_from=ra).temperature.shape == (2, 60)
    with pytest.raises(compare.CompareError, match="made from another recording"):
        load_series(ext, made_from=rb)
    with pytest.raises(compare.CompareError, match="made from another recording"):
        open_inputs(b, [ext], reference=False)


def test_study_needs_reference_periods(rec, tmp_path, capsys):
    assert main(["study", str(rec), "--csv", str(tmp_path / "s.csv"), "--grid", "small"]) == 2
    err = capsys.readouterr().err
    assert "reference" in err and str(rec) in err and "Traceback" not in err
    assert not (tmp_path / "s.csv").exists() and not leftovers(tmp_path)


# ------------------------------------------------------------------ scenes

def _tiny():
    import tomllib
    with open(os.path.join(ROOT, "scenes", "tiny.toml"), "rb") as f:
        return tomllib.load(f)


@pytest.mark.parametrize("key, value", [("particles.radius", float("inf")),
                                        ("drum.rotation_period", float("nan")),
                                        ("time.dt", float("inf")),
                                        ("thermal.hot_temperature", float("inf")),
                                        ("time.perturbation", float("nan"))])
def test_scene_refuses_non_finite(key, value):
    with pytest.raises(scene.SceneError, match=f"{key} must be finite"):
        scene.validate(scene.apply_overrides(_tiny(), {key: value}))


def test_scene_refuses_periods_without_samples():
    s = _tiny()
    steps = scene.validate(scene.apply_overrides(s, {}))["derived"]["tau_steps"]
    with pytest.raises(scene.SceneError, match="time.sample_every"):
        scene.validate(scene.apply_overrides(s, {"time.sample_every": steps + 1}))
    with pytest.raises(scene.SceneError, match="time.tau"):
        scene.validate(scene.apply_overrides(s, {"time.tau": 1e-9}))


# ------------------------------------------------------------------ numba

def test_kernels_compile_without_a_cache_folder():
    """numba refuses cache=True where it can write no cache; the package's
    njit then compiles without one (here: a function whose file does not
    exist, so no cache folder can be found for it)."""
    import numba
    from extrapolate.method.jit import njit
    ns = {}
    exec(compile("def f(x):\n    return 2 * x + 1\n", "/nonexistent/kernel.py", "exec"), ns)
    with pytest.raises(RuntimeError, match="cannot cache"):
        numba.njit(cache=True)(ns["f"])
    assert njit()(ns["f"])(20) == 41


# ------------------------------------------------------------------ kills

@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143),
                                         (signal.SIGKILL, -9)])
def test_killed_run_leaves_earlier_output(pristine, tmp_path, sig, status, wait_for):
    rec = tmp_path / "rec.h5"
    rec.write_bytes(pristine.read_bytes())
    out, before = _earlier(rec, tmp_path)
    p = subprocess.Popen([sys.executable, "-m", "extrapolate", "run", str(rec), "-o", str(out),
                          "--periods", "100000000", "--save-every", "10000000"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT,
                         # a shell's background job ignores SIGINT, and Python then
                         # leaves it ignored: give the child the default disposition
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    os.set_blocking(p.stderr.fileno(), False)
    seen = [b""]

    def replaying():                        # the replay has started: its progress line
        seen[0] += p.stderr.read() or b""
        return b"periods" in seen[0]
    wait_for(replaying, p, "the first progress line")
    seen = seen[0]
    p.send_signal(sig)
    p.wait(timeout=600)
    os.set_blocking(p.stderr.fileno(), True)
    err = (seen + p.stderr.read()).decode()
    assert p.returncode == status, err
    assert digest(out) == before and digest(rec) == digest(pristine)
    if sig != signal.SIGKILL:                  # nothing can clean up after SIGKILL
        assert not leftovers(tmp_path)
        assert "Traceback" not in err and "earlier outputs are untouched" in err
