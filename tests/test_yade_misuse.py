"""Careless use of the YADE library and of drum.py's saved states: every
mistake that can be seen before the DEM runs is refused then, in one line
naming the remedy, and nothing a user keeps is replaced."""
import json
import os
import shutil
import subprocess

import h5py
import pytest

from extrapolate.files.recording import read_recording
from conftest import digest
from yade_run import DRUM, ROOT, TINY, needs_yade, yade

pytestmark = [needs_yade, pytest.mark.yade]

MISUSE = os.path.join(ROOT, "tests", "yade_misuse.py")


def misuse(case, out, *flags):
    return subprocess.run(["yade", *flags, "-n", "-x", MISUSE, case, str(out)],
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("case, flags, status, words", [
    ("heat_first", (), 3, "before the InteractionLoop"),
    ("stepper", (), 3, "GlobalStiffnessTimeStepper"),
    ("facet", (), 3, "is a Facet"),
    ("short_period", (), 3, "longer than the period of 5 steps"),
    ("threads", ("-j2",), 1, "run without -j"),
    ("never_erase", (), 3, "record with contacts='interactions'"),
    ("uncaught", (), 1, "refused: sample_every = 10 DEM steps is longer than the period"),
    ("background", (), 3, "O.run() was running in the background (it is paused now)"),
    ("no_start_heat", (), 2, "call start_heat"),
    ("negative_T0", (), 2, "T0 must be"),
    ("save_t1_is_output", (), 2, "save_t1"),
    ("thermal_state_without_engine", (), 3, "O.engines has no heat engine: give conductivity="),
    ("no_engine_no_T0", (), 2, "no T0 was given: give run(T0=...)"),
    ("uniform_T0", (), 2, "T(t0) is one temperature (300 K) and no HeatedWall"),
])
def test_mistakes_refused_before_the_dem_records(tmp_path, case, flags, status, words):
    """A heat engine before the InteractionLoop, a variable time step, a
    facet among the spheres, a period shorter than the sample spacing, the
    DEM running in the background, a law that keeps parted contacts with
    contacts from positions, no heat engine and no conductivity and
    specific heat: refused when the Recorder is made; a heat engine on two
    threads when the heat engines are made; a refusal the script does not
    catch ends it in its one line (status 1).  No start_heat, a negative
    T0, save_t1 named as the recording, no heat engine and no T0, one
    temperature at t0 with no wall: refused by run() before its first
    recorded step.  Nothing is written."""
    out = tmp_path / "rec.h5"
    p = misuse(case, out, *flags)
    assert p.returncode == status, p.stderr[-2000:]
    assert words in p.stderr and "Traceback" not in p.stderr
    assert "record [t0, t1]" not in p.stdout
    assert not out.exists() and not (tmp_path / "rec.partial.h5").exists()


def test_a_heated_walls_pace_is_its_recorders(tmp_path):
    """A HeatedWall made without `every` exchanges at the pace of the
    Recorder it is given to, and every step when attached by itself."""
    p = misuse("wall_pace", tmp_path / "rec.h5")
    assert p.returncode == 0, p.stderr[-2000:]
    assert "wall paces 5 1" in p.stdout


def test_the_running_script_is_not_an_output(tmp_path):
    """A Recorder whose output is the script YADE runs is refused, and the
    script is kept byte for byte."""
    script = tmp_path / "mine.py"
    shutil.copy(MISUSE, script)
    before = digest(script)
    p = subprocess.run(["yade", "-n", "-x", str(script), "script_output", str(tmp_path / "x.h5")],
                       capture_output=True, text=True, timeout=300,
                       env=dict(os.environ, MISUSE_ROOT=ROOT))
    assert p.returncode == 3 and "refusing to write over it" in p.stderr
    assert digest(script) == before


def test_a_recorder_records_once(tmp_path):
    """A second run() of the same Recorder is refused: the first, complete
    recording stays as it was."""
    out = tmp_path / "rec.h5"
    p = misuse("run_twice", out)
    assert "first run complete" in p.stdout
    assert p.returncode == 2 and "records once" in p.stderr
    assert read_recording(out).complete and not (tmp_path / "rec.partial.h5").exists()


def test_a_stop_is_raised_for_the_script_to_decide(tmp_path):
    """The same refusal (no start_heat) caught by the script: run() raised
    Stopped with its line and status, the line printed once on stderr where
    the run stopped, and the script decides (it ends 0 here); uncaught, it
    ends the script with its status (test above, status 2): no library
    code ends the process."""
    p = misuse("record_raises", tmp_path / "rec.h5")
    assert p.returncode == 0, p.stderr[-2000:]
    assert "raised Stopped, status 2, hard False: [misuse] error: " in p.stdout
    assert p.stderr.count("[misuse] error: ") == 1
    assert "call start_heat" in p.stdout and "Traceback" not in p.stderr
    assert os.listdir(tmp_path) == []


def test_start_heat_takes_one_temperature_for_all(tmp_path):
    p = misuse("start_heat_scalar", tmp_path / "x.h5")
    assert p.returncode == 0, p.stderr[-2000:]
    assert "temperatures 300.0 300.0 200" in p.stdout


@pytest.fixture(scope="module")
def saved_t1(tmp_path_factory):
    d = tmp_path_factory.mktemp("t1")
    yade(DRUM, TINY, d / "rec.h5", f"save_t1={d / 't1.xml.bz2'}", "time.reference_periods=1")
    return d


@pytest.mark.parametrize("name", ["rec.h5", "rec.partial.h5"])
def test_save_t1_named_as_the_recording_is_refused(saved_t1, tmp_path, name):
    """save_t1= the recording (or its partial file): refused before any
    step; the earlier recording is kept byte for byte."""
    shutil.copy(saved_t1 / "rec.h5", tmp_path / "rec.h5")
    before = digest(tmp_path / "rec.h5")
    p = yade(DRUM, TINY, tmp_path / "rec.h5", f"save_t1={tmp_path / name}", check=False)
    assert p.returncode == 2 and "same file" in p.stderr and "settle" not in p.stdout
    assert digest(tmp_path / "rec.h5") == before


TWIN = ("time.perturbation=1e-7", 'time.perturb_at="t1"', "time.twin=1")


@pytest.mark.parametrize("make, words", [
    (None, "no such file"),
    (lambda p: p.write_text("not a scene"), "not the state at t1 YADE can load"),
    (lambda p: h5py.File(p, "w").close(), "not the state at t1 YADE can load"),
    ("truncated", "not the state at t1 YADE can load"),
    ("bed", "not a state at t1"),
])
def test_from_t1_of_a_bad_file_is_one_line(saved_t1, tmp_path, make, words):
    state = tmp_path / "t1.xml.bz2"
    if make == "truncated":
        data = (saved_t1 / "t1.xml.bz2").read_bytes()
        state.write_bytes(data[:len(data) // 2])
    elif make == "bed":
        yade(DRUM, TINY, f"bed={state}")
    elif make is not None:
        make(state)
    p = yade(DRUM, TINY, tmp_path / "twin.h5", f"from_t1={state}", *TWIN, check=False)
    assert p.returncode == 2, p.stderr[-2000:]
    assert words in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "twin.h5").exists()


@pytest.mark.parametrize("setting, key", [
    ("particles.conductivity=50.0", "particles.conductivity"),
    ("time.dt=4e-05", "time.dt"),
    ('thermal.conductance_law="kern"', "thermal.conductance_law"),
])
def test_a_twin_with_another_scene_is_refused(saved_t1, tmp_path, setting, key):
    """A twin runs the saved state's scene: a scene given with another
    value is refused, naming the key, before any step."""
    p = yade(DRUM, TINY, tmp_path / "twin.h5", f"from_t1={saved_t1 / 't1.xml.bz2'}", *TWIN,
             setting, check=False)
    assert p.returncode == 2 and key in p.stderr and "reference period" not in p.stdout
    assert not (tmp_path / "twin.h5").exists()


def test_the_recording_says_its_size_before_it_runs(tmp_path):
    """Before the first recorded step the recorder prints what the file
    will take, from the contacts at t0: within 30 % of the file written."""
    out = tmp_path / "rec.h5"
    p = yade(DRUM, TINY, out, "time.reference_periods=1")
    line = next(x for x in p.stdout.splitlines() if "the recording will take about" in x)
    assert p.stdout.index(line) < p.stdout.index("record [t0, t1]")
    said = float(line.split("about ")[1].split(" MiB")[0]) * 2**20
    assert abs(said / os.path.getsize(out) - 1) < 0.3
    # sampled every step, the first period's contacts conduct as YADE's engine did
    pace = next(x for x in p.stdout.splitlines() if "the first period's contacts" in x)
    assert float(pace.split("within ")[1].split(" K")[0]) < 1e-9


def test_a_pace_too_coarse_for_the_collisions_stops_after_the_first_period(tmp_path):
    """Contacts sampled every 1,000 steps of a 2,000-step period: their
    replay of the first period parts from YADE's temperatures by 9 % of the
    bed's range; the recorder stops there in one line naming the remedy,
    keeping the partial file."""
    out = tmp_path / "rec.h5"
    p = yade(DRUM, TINY, out, "time.reference_periods=0", "time.recorded_periods=2",
             "time.sample_every=1000", check=False)
    assert p.returncode == 1 and "record period 2/2" not in p.stdout
    assert "collisions are shorter than the pace; record with a smaller sample_every" in p.stdout \
        + p.stderr
    assert not out.exists() and (tmp_path / "rec.partial.h5").exists()


LIBRARY = os.path.join(ROOT, "tests", "yade_library_inputs.py")
#: probe of tests/yade_library_inputs.py -> what its refusal says (each was
#: accepted, or raised from deep inside YADE, numpy or h5py, before)
REFUSALS = {
    "float ids": "whole body ids", "text ids": "whole body ids",
    "NaN period": "period_steps must be a whole number", "bool period": "period_steps must be",
    "None sample_every": "sample_every must be a whole number",
    "text wall": "wall must be a HeatedWall", "negative conductivity": "conductivity must be",
    "NaN specific heat": "specific_heat must be finite and > 0",
    "three conductivities": "one value or one per sphere", "attrs a list": "attrs must be a dict",
    "attrs an object": "an HDF5 attribute is text or numbers",
    "attrs its own dt": "dt the Recorder writes itself", "empty path": "path must name",
    "check not callable": "check must be a function", "NaN perturbation": "a length >= 0 m",
    "negative perturbation": "a length >= 0 m", "bed into a folder": "is a folder",
    "text T0": "T0 must be one number > 0 K", "zero conductivity": "conductivity must be one",
    "half a step": "steps must be a whole number", "text steps": "steps must be a whole",
    "ids past the bodies": "this scene's bodies are",
    "NaN wall temperature": "the wall temperature (absolute) must be one number > 0 K",
    "text wall temperature": "the wall temperature (absolute) must be one number > 0 K",
}


@pytest.fixture(scope="module")
def library_probes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("library")
    p = subprocess.run(["yade", "-n", "-x", LIBRARY, str(folder)], capture_output=True,
                       text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    lines = [json.loads(x) for x in p.stdout.splitlines() if x.startswith("{")]
    return {d["probe"]: d for d in lines}, folder


@pytest.mark.parametrize("probe", sorted(REFUSALS))
def test_the_library_refuses_a_bad_input_in_its_own_words(library_probes, probe):
    """Each public name given a bad input: refused when called, as a
    ValueError or TypeError (OSError for a file; Refused, a ValueError, from
    the Recorder, HeatedWall and heat_engines) that names the input, and
    nothing written."""
    got, folder = library_probes
    d = got[probe]
    assert d["error"] in ("ValueError", "TypeError", "OutputError", "IsADirectoryError",
                          "Refused"), d
    assert REFUSALS[probe] in d["message"], d
    assert "\n" not in d["message"] and os.listdir(folder) == []


def test_a_refused_perturbation_moves_no_sphere(library_probes):
    """perturb(ids, NaN) moved every sphere to NaN, silently."""
    assert library_probes[0]["positions moved"]["message"] == "0.0"


def test_the_library_reads_outside_the_yade_launcher(tmp_path):
    """help(Recorder) from Debian's python3, not `yade`: the library finds
    YADE where Debian installs it and its documentation reads."""
    p = subprocess.run(["/usr/bin/python3", "-c", "import pydoc; from extrapolate.dem import "
                        "Recorder, HeatedWall; print(pydoc.render_doc(Recorder, "
                        "renderer=pydoc.plaintext)); print(HeatedWall.__doc__)"],
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "class Recorder" in p.stdout and "uniform_t0" in p.stdout
    assert "held at `temperature` (K)" in p.stdout
