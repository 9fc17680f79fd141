"""The YADE side, on tiny scenes: physics of the heat engine, exactness of the
recording, engines per effect, refusal of bad input, crash safety, batch runs."""
import json
import os
import shutil
import signal
import subprocess

import h5py
import numpy as np
import pytest

from extrapolate.method.collisions import build_table
from extrapolate.analysis.compare import CompareError
from extrapolate.method.conductance import conductance
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from extrapolate.files.recording import RecordingError, read_recording
from extrapolate.method.replay import replay
from yade_run import DRUM, KILN, TINY, TWO_SPHERES, needs_yade, yade

pytestmark = [needs_yade, pytest.mark.yade]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    out = tmp_path_factory.mktemp("tiny") / "tiny.h5"
    yade(DRUM, TINY, out)
    return out


def test_complete_run_renames_its_partial_file(tiny):
    assert os.listdir(tiny.parent) == ["tiny.h5"] and read_recording(tiny).complete


def test_two_spheres_follow_the_analytic_solution(tmp_path):
    out = tmp_path / "two.json"
    r1, r2, overlap, steps, dt = 0.005, 0.003, 1e-5, 3000, 1e-4
    yade(TWO_SPHERES, out, r1, r2, overlap, steps, dt)
    h = json.load(open(out))
    t, d = np.array(h["time"]), np.array(h["T1"]) - np.array(h["T2"])
    H = conductance(r1, r2, h["k"], h["k"], overlap, "yade")  # the package's law, W/K
    rate = H * (1 / h["C1"] + 1 / h["C2"])                     # 1/s
    assert rate * t[-1] > 0.5                                  # a real decay, not a flat line
    np.testing.assert_allclose(d, 20.0 * np.exp(-rate * t), rtol=1e-3)
    # and exactly the explicit Euler form of it, step by step
    np.testing.assert_allclose(d, 20.0 * (1 - rate * dt) ** np.arange(1, steps + 1), rtol=1e-12)
    E = h["C1"] * np.array(h["T1"]) + h["C2"] * np.array(h["T2"])
    np.testing.assert_allclose(E, h["C1"] * 30.0 + h["C2"] * 10.0, rtol=1e-13)


@pytest.fixture(scope="module")
def tiny_kern(tmp_path_factory):
    out = tmp_path_factory.mktemp("kern") / "kern.h5"
    yade(DRUM, TINY, out, 'thermal.conductance_law="kern"', "time.reference_periods=0")
    return out


def test_runs_from_a_saved_bed_share_it_to_the_bit(tmp_path):
    """bed=FILE: a run makes the spun-up bed, saves it and goes on from it
    reloaded; the bed made alone (no output file) is the same bed: a run
    (here with other after-t0 settings) that loads it has the same t0 and
    the same recorded period, bit for bit, without filling and spinning up
    again, and counts the bed's making in its cost; a scene that would make
    another bed is refused."""
    bed, alone = tmp_path / "bed.xml.bz2", tmp_path / "alone.xml.bz2"
    a, b = tmp_path / "a.h5", tmp_path / "b.h5"
    yade(DRUM, TINY, a, f"bed={bed}", "time.reference_periods=0")
    yade(DRUM, TINY, f"bed={alone}")
    assert alone.exists() and sorted(tmp_path.glob("*.h5")) == [a]     # the bed, no recording
    yade(DRUM, TINY, b, f"bed={alone}", "time.reference_periods=1", "time.position_every=500")
    ra, rb = read_recording(a), read_recording(b)
    for name in ("x0", "x1", "T0", "T1"):
        np.testing.assert_array_equal(getattr(ra, name), getattr(rb, name))
    assert ra.n_contact_rows == rb.n_contact_rows
    with h5py.File(a) as f, h5py.File(b) as g:
        assert not f.attrs["bed_loaded"] and g.attrs["bed_loaded"]
        assert g.attrs["bed"] == str(alone)
        # the loaded run reaches t0 in a fraction of the bed's making
        assert g.attrs["seconds_until_t0"] < 0.5 * g.attrs["seconds_bed"]
        assert f.attrs["seconds_bed"] <= f.attrs["seconds_until_t0"]
    p = subprocess.run(["yade", "-n", "-x", DRUM, TINY, str(tmp_path / "c.h5"), f"bed={bed}",
                        "particles.friction=0.4"], capture_output=True, text=True, timeout=600)
    assert p.returncode == 2 and "bed of another scene" in p.stderr


def test_a_dem_without_heat_engine_records_what_conduction_needs(tiny, tmp_path):
    """The tiny drum without `conduction` (no ThermalEngine, no FlowEngine)
    moves exactly as with it and records the same contacts; extrapolated
    thermally (its T(t1) replayed with YADE's scheme from the halves it
    recorded at t0), it gives the heat engine's own T(t1) to 1e-9 K."""
    out = tmp_path / "mech.h5"
    yade(DRUM, TINY, out, 'scene.effects=["gravity","rotation","rolling_resistance"]')
    a, b = read_recording(tiny), read_recording(out)
    np.testing.assert_array_equal(b.x1, a.x1)
    np.testing.assert_array_equal(b.T0, a.T0)
    assert b.T1 is None and b.n_contact_rows == a.n_contact_rows
    np.testing.assert_array_equal(b.contacts()[3], a.contacts()[3])
    with h5py.File(out) as f:
        assert "ThermalEngine" not in json.loads(f.attrs["engines"])["engines"]
        assert "temperature" not in f["reference"]
    attrs = run(out, tmp_path / "x.h5", Settings(periods=2, scheme="dem"), progress=False)
    assert "recorded_period_max_error" not in attrs
    with h5py.File(tmp_path / "x.h5") as f:
        np.testing.assert_allclose(f["/recorded_period/temperature"][()], a.T1, rtol=0, atol=1e-9)


@pytest.mark.parametrize("law", ["yade", "kern"])
def test_conductances_from_the_recorded_geometry(tiny, tiny_kern, law):
    """The package's law on the recorded overlaps, radii and conductivities
    gives the conductances the recording holds (those the heat engine used,
    as the replay test below shows) to 1e-12 relative."""
    rec = read_recording(tiny if law == "yade" else tiny_kern)
    recorded = rec.contacts()[3]
    rec.conductance_law = law
    np.testing.assert_allclose(rec.contacts()[3], recorded, rtol=1e-12, atol=0)


@pytest.mark.parametrize("case", ["conductivity", "law", "specific_heat"])
def test_another_thermal_case_is_yades_own_run(tiny, tiny_kern, tmp_path, case):
    """One recording (100 W/(m K), YADE's law), re-conducted at extrapolation
    time at another conductivity, law or specific heat, with the hot and
    cold halves set as drum.py sets them: the recorded period replayed with
    YADE's scheme is YADE's own run of that case, to 1e-9 K."""
    from extrapolate.method.thermal_case import ThermalCase
    if case == "law":
        other, given = tiny_kern, ThermalCase(law="kern", initial="halves:x")
    else:
        other = tmp_path / "other.h5"
        key = {"conductivity": "particles.conductivity=37.0",
               "specific_heat": "particles.specific_heat=420.0"}[case]
        yade(DRUM, TINY, other, key, "time.reference_periods=0")
        given = (ThermalCase(conductivity=37.0, initial="halves:x") if case == "conductivity"
                 else ThermalCase(specific_heat=420.0, initial="halves:x"))
    theirs = read_recording(other)
    np.testing.assert_array_equal(theirs.x1, read_recording(tiny).x1)   # the same flow
    run(tiny, tmp_path / "x.h5", Settings(periods=1, scheme="dem", case=given), progress=False)
    with h5py.File(tmp_path / "x.h5") as f:
        T1 = f["/recorded_period/temperature"][()]
    assert np.ptp(theirs.T1 - theirs.T0) > 0.01
    np.testing.assert_allclose(T1, theirs.T1, rtol=0, atol=1e-9)


@pytest.mark.parametrize("law", ["yade", "kern"])
def test_recorded_conductances_are_the_engines(tiny, tiny_kern, law):
    """Replaying [t0, t1] with YADE's own scheme from T(t0) gives YADE's
    T(t1): the package's conductance law (which computed the recorded
    conductances from the overlaps) is the one YADE's engine used."""
    rec = read_recording(tiny if law == "yade" else tiny_kern)
    assert json.loads(rec.scene)["thermal"]["conductance_law"] == law
    assert rec.complete and rec.n_contact_rows > 100 * len(rec.sample_time)
    table = build_table(*rec.contacts(), max_slots=1)
    T, _ = replay(rec.T0, rec.heat_capacity, table, rec.dt, "dem")
    assert np.ptp(rec.T1 - rec.T0) > 0.01          # heat really moved (kern: 0.037 K, yade: > 1 K)
    np.testing.assert_allclose(T, rec.T1, rtol=0, atol=1e-9)


def test_energy_conserved_and_bounded_in_the_drum(tiny):
    rec = read_recording(tiny)
    C = rec.heat_capacity
    with h5py.File(tiny) as f:
        ref = f["/reference/temperature"][()]
    E = np.concatenate([[C @ rec.T0, C @ rec.T1], ref @ C])
    np.testing.assert_allclose(E, E[0], rtol=1e-13)
    assert ref.min() >= 10.0 - 1e-12 and ref.max() <= 30.0 + 1e-12
    assert np.count_nonzero(rec.T0 == 30.0) == rec.n // 2      # hot and cold halves


def test_recording_layout(tiny):
    rec = read_recording(tiny)
    with h5py.File(tiny) as f:
        assert f.attrs["complete"]
        np.testing.assert_allclose(np.diff(f["/record/sample_time"][()]), rec.dt, rtol=1e-6)
        assert f["/reference/time"].shape == (3,)
        np.testing.assert_allclose(np.diff(f["/reference/time"][()]), rec.tau, rtol=1e-6)
        np.testing.assert_allclose(f["/reference/temperature"][0], rec.T1)
        assert len(f["/record/positions/time"]) == 10          # every 200 of 2000 steps
        scene = json.loads(f.attrs["scene"])
        assert scene["scene"]["name"] == "tiny"
    # particles stay in the drum
    assert np.hypot(rec.x1[:, 0], rec.x1[:, 1]).max() < 0.06


def test_extrapolation_of_a_yade_recording(tiny, tmp_path):
    attrs = run(tiny, tmp_path / "x.h5", Settings(periods=3, scheme="dem"), progress=False)
    assert attrs["recorded_period_max_error"] < 1e-9
    assert attrs["energy_relative_drift"] < 1e-12


def test_the_linear_contact_law(tmp_path):
    """particles.contact_law = "linear": YADE runs Cundall-Strack's law (its
    contacts are the overlapping pairs, checked by the recorder at every
    flush), and the recorded period replays YADE's T(t1); rolling
    resistance, a Hertz-Mindlin moment, is refused with it."""
    out = tmp_path / "lin.h5"
    yade(DRUM, TINY, out, "particles.contact_law=\"linear\"",
         'scene.effects=["gravity", "rotation", "conduction"]', "drum.rotation_period=0.2",
         "time.settle=0.02", "time.reference_periods=0")
    with h5py.File(out) as f:
        got = json.loads(f.attrs["engines"])
    assert got["contact_law"] == "Law2_ScGeom_FrictPhys_CundallStrack"
    attrs = run(out, tmp_path / "x.h5", Settings(periods=1, scheme="dem"), progress=False)
    assert attrs["recorded_period_max_error"] < 1e-9
    p = yade(DRUM, TINY, tmp_path / "no.h5", "particles.contact_law=\"linear\"", check=False,
             timeout=60)
    assert p.returncode == 2 and "has none" in p.stderr


def test_a_size_mixture(tmp_path):
    """scenes/mixture.toml at 90 spheres: YADE gets each class's radius and
    count, the contacts found from positions pass the recorder's check
    against YADE's interactions (spheres of two radii), the recorded period
    replays YADE's T(t1), and the pairing keeps every particle's size."""
    out = tmp_path / "mix.h5"
    yade(DRUM, os.path.join(os.path.dirname(TINY), "mixture.toml"), out, "particles.count=90",
         "drum.rotation_period=0.2", "time.settle=0.02", "time.spin_up=1.0", "time.tau=0.1",
         "time.recorded_periods=1", "time.reference_periods=0",
         "time.sample_every=1")                       # every step: the replay is YADE's
    rec = read_recording(out, rows=False)
    radii, counts = np.unique(rec.radius, return_counts=True)
    assert radii.tolist() == [0.0025, 0.005] and counts.tolist() == [80, 10]
    x = tmp_path / "x.h5"
    attrs = run(out, x, Settings(periods=2, scheme="dem"), progress=False)
    assert attrs["recorded_period_max_error"] < 1e-9
    with h5py.File(x) as f:
        f_ext = f["/pairing/f_ext"][()]
    np.testing.assert_array_equal(rec.radius[f_ext], rec.radius)


EFFECT_CASES = {
    "everything": ["gravity", "rotation", "rolling_resistance", "conduction"],
    "no conduction": ["gravity", "rotation", "rolling_resistance"],
    "no rolling resistance": ["gravity", "rotation", "conduction"],
    "no rotation": ["gravity", "conduction"],
    "no gravity": ["rotation", "conduction"],
    "heated shell": ["gravity", "rotation", "conduction", "wall_conduction"],
}
WALL = ("wall.temperature=80.0", "wall.conductivity=50.0")


@pytest.mark.parametrize("case", list(EFFECT_CASES))
def test_each_effect_gets_exactly_its_engines(tmp_path, case):
    effects = EFFECT_CASES[case]
    out = tmp_path / "e.h5"
    yade(DRUM, TINY, out, "scene.effects=" + json.dumps(effects), "drum.rotation_period=0.1",
         "time.settle=0.01", "time.reference_periods=0", "time.position_every=1000",
         *(WALL if "wall_conduction" in effects else ()))
    with h5py.File(out) as f:
        got = json.loads(f.attrs["engines"])
        has_contacts = "/record/contacts/i" in f
        has_T1 = "/record/t1/temperature" in f
    engines = set(got["engines"]) - {"PyRunner"}
    core = {"ForceResetter", "InsertionSortCollider", "InteractionLoop", "NewtonIntegrator"}
    assert core <= engines
    assert ("ThermalEngine" in engines) == ("conduction" in effects) == has_T1
    assert has_contacts                     # recorded with or without the heat engine
    assert "FlowEngine" not in engines                          # present only as a dead stub
    assert ("RotationEngine" in engines) == ("rotation" in effects)
    walled = "wall_conduction" in effects
    assert ({"wall_flux", "wall_apply"} <= set(got["runners"])) == walled
    assert ({"wall_flux", "wall_apply"} & set(got["runners"])) == (
        {"wall_flux", "wall_apply"} if walled else set())
    with h5py.File(out) as f:
        assert ("/record/wall/i" in f) == ("wall_temperature" in f.attrs) == walled
    assert got["gravity"] == ([0, -9.81, 0] if "gravity" in effects else [0, 0, 0])
    assert got["contact_law"] == "Law2_ScGeom_MindlinPhys_Mindlin"
    assert got["rolling_moment"] == ("rolling_resistance" in effects)
    assert got["rolling_eta"] == (0.002 if "rolling_resistance" in effects else 0.0)
    if "conduction" in effects:
        assert got["thermal"] == {"conduction": True, "advection": False, "fluidConduction": False,
                                  "thermoMech": False, "solidThermoMech": False,
                                  "fluidThermoMech": False, "useKernMethod": False,
                                  "useHertzMethod": False, "ompThreads": 1}


@pytest.mark.parametrize("override,match", [
    ("particles.count=100000", "the fill does not fit the drum"),
    ("time.dt=0.01", "above the DEM stability limit"),
    ("particles.specific_heat=0.001", "explicit heat-conduction limit"),
    ("particles.colour=1", "unknown scene key"),
])
def test_bad_input_refused_before_any_step(tmp_path, override, match):
    out = tmp_path / "bad.h5"
    p = yade(DRUM, TINY, out, override, check=False, timeout=60)
    assert p.returncode != 0
    assert match in p.stderr
    assert "[drum] settle" not in p.stdout and not out.exists()


@pytest.mark.parametrize("bad,match", [
    ("binary", "is not text"), ("folder", "is a folder"),
    ("time.dt=1e-300", "a step far too small"), ("drum.segments=100000000", r"in [8, 10000]"),
])
def test_bad_scene_files_are_one_line(tmp_path, bad, match):
    """A binary scene file, a folder, a step that makes 1e300 steps or 1e8
    facets: one line and exit status 2 (were tracebacks, a crash or a run
    that ate the memory)."""
    (tmp_path / "binary").write_bytes(b"\x00\x01\xff\xfe")
    (tmp_path / "folder").mkdir()
    scene, extra = ((tmp_path / bad, []) if bad in ("binary", "folder") else (TINY, [bad]))
    p = yade(DRUM, scene, tmp_path / "rec.h5", *extra, check=False, timeout=60)
    assert p.returncode == 2 and match in p.stderr and "Traceback" not in p.stderr
    assert "[drum] settle" not in p.stdout


@pytest.mark.parametrize("args, match", [
    (["from_t1=", "time.perturbation=1e-7", 'time.perturb_at="t1"'], "from_t1= is empty"),
    (["bed="], "bed= is empty"),
    (["save_t1="], "save_t1= is empty"),
    (["from_t1=FOLDER", "time.perturbation=1e-7", 'time.perturb_at="t1"'], "a folder, not the "
     "state at t1"),
    (["time.recorded_periods"], "bad override 'time.recorded_periods'"),
    (None, "usage: yade -n -x yade_scripts/drum.py SCENE.toml OUT.h5"),
])
def test_bad_arguments_are_one_line_and_status_2(tmp_path, args, match):
    """An empty file argument (an unset shell variable: `from_t1=` ran a
    whole twin from t0 instead of one from the state at t1, `bed=` a fresh
    bed), a folder given as the state at t1 (was called an output), an
    override without a value and a missing output (were exit status 1)."""
    (tmp_path / "FOLDER").mkdir()
    given = [TINY] if args is None else [TINY, tmp_path / "rec.h5", *(
        a.replace("FOLDER", str(tmp_path / "FOLDER")) for a in args)]
    p = yade(DRUM, *given, check=False, timeout=60)
    assert p.returncode == 2 and match in p.stderr and "Traceback" not in p.stderr
    assert "[drum] settle" not in p.stdout and os.listdir(tmp_path) == ["FOLDER"]


def test_a_full_disk_is_one_line_and_gives_the_space_back(tmp_path):
    """The disk fills during the recording: exit 2, one line naming the
    output and the space it needs, the partial file removed (it holds the
    failed writes), an earlier recording as it was; no segfault."""
    from conftest import small_disk_at
    disk = small_disk_at(tmp_path, "400k")
    try:
        (disk / "rec.h5").write_bytes(b"an earlier recording")
        p = yade(DRUM, TINY, disk / "rec.h5", "time.reference_periods=0", check=False)
        assert p.returncode == 2, p.stderr[-3000:]
        lines = [x for x in p.stderr.splitlines() if x.startswith(("[drum]", "Traceback"))]
        assert len(lines) == 1 and "rec.h5: the disk is full" in lines[0], p.stderr[-3000:]
        assert "needs about" in lines[0] and "rec.partial.h5 removed" in lines[0]
        assert os.listdir(disk) == ["rec.h5"]
        assert (disk / "rec.h5").read_bytes() == b"an earlier recording"
    finally:
        subprocess.run(["umount", str(disk)])


def test_output_in_a_missing_folder_refused_before_any_step(tmp_path):
    out = tmp_path / "no" / "such" / "rec.h5"
    p = yade(DRUM, TINY, out, check=False, timeout=60)
    assert p.returncode == 2
    assert f"its folder {out.parent} does not exist" in p.stderr
    assert "[drum] settle" not in p.stdout and not out.parent.exists()


def test_heat_engine_on_several_threads_refused_before_any_step(tmp_path):
    """yade -j2: ThermalEngine's flux loops would race (energy not
    conserved), so a scene with conduction is refused; one without runs."""
    out = tmp_path / "rec.h5"
    p = subprocess.run(["yade", "-j2", "-n", "-x", DRUM, TINY, str(out)], capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 2 and "runs on 2 threads (-j2)" in p.stderr
    assert "[drum] settle" not in p.stdout and not out.exists()
    p = subprocess.run(["yade", "-j2", "-n", "-x", DRUM, TINY, str(out),
                        'scene.effects=["gravity", "rotation"]', "time.settle=0.02",
                        "time.spin_up=1.0", "drum.rotation_period=0.1", "time.tau=0.1",
                        "time.reference_periods=0"], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr[-2000:]
    with h5py.File(out) as f:
        assert f.attrs["threads"] == 2


def test_a_state_at_t1_that_cannot_be_saved_does_not_cost_the_recording(tmp_path, wait_for):
    """save_t1 into a folder removed while the DEM runs: at t1 one line
    says the state was not saved, and the run goes on to a complete
    recording (exit 0) with its reference period."""
    folder = tmp_path / "states"
    folder.mkdir()
    out = tmp_path / "rec.h5"
    # a recorded period of 2,000 steps: the folder goes well before t1
    p = subprocess.Popen(["yade", "-n", "-x", DRUM, TINY, str(out), "time.settle=0.01",
                          "drum.rotation_period=0.2", "time.tau=0.5",
                          "time.reference_periods=1", f"save_t1={folder / 't1.xml.bz2'}"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    wait_for(lambda: (tmp_path / "rec.partial.h5").exists(), p, "the partial recording")
    folder.rmdir()
    _, err = p.communicate(timeout=1200)
    assert p.returncode == 0, err
    assert "warning: the state at t1 was not saved to" in err and "goes on" in err
    rec = read_recording(out)
    assert rec.complete and len(rec.reference_time) == 2 and not folder.exists()


def test_interrupted_run_leaves_readable_file(tmp_path, wait_for):
    """SIGTERM during the recording: the run stops at once, not when its
    period ends (a period of 200,000 steps here, minutes; the wait below
    is far shorter), OUT.partial.h5 keeps every whole sample (complete =
    false), and the earlier OUT.h5 is as it was."""
    out, partial = tmp_path / "int.h5", tmp_path / "int.partial.h5"
    out.write_bytes(b"an earlier recording")
    p = subprocess.Popen(["yade", "-n", "-x", DRUM, TINY, str(out), "time.tau=50",
                          "time.sample_every=10", "time.settle=0.01",
                          "drum.rotation_period=0.2"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    def samples_on_disk():
        try:
            return partial.exists() and len(read_recording(partial).sample_time) > 0
        except Exception:          # being written: read again
            return False
    wait_for(samples_on_disk, p, "samples on disk", poll=1.0)
    p.send_signal(signal.SIGTERM)
    try:
        _, err = p.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("SIGTERM was not acted on within 120 s") from None
    assert p.returncode != 0 and "complete = false" in err and f"{out} is as it was" in err
    assert out.read_bytes() == b"an earlier recording"
    rec = read_recording(partial)
    assert not rec.complete and len(rec.sample_time) > 0
    sample, i, j, h = rec.contacts()
    assert sample.max() == len(rec.sample_time) - 1           # whole samples only
    assert np.all(np.isfinite(h)) and np.all(i < j)


def test_yade_batch_table_overrides_scene(tmp_path):
    table = tmp_path / "runs.table"
    table.write_text("description scene out particles.count time.reference_periods\n"
                     f"a '{TINY}' '{tmp_path / 'a.h5'}' 150 0\n"
                     f"b '{TINY}' '{tmp_path / 'b.h5'}' 120 0\n")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    p = subprocess.run(["yade-batch", "--disable-pynotify", "-j", "2", "--job-threads", "1",
                        str(table), DRUM], capture_output=True, text=True, timeout=300,
                       cwd=tmp_path, env=env)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert read_recording(tmp_path / "a.h5").n == 150
    assert read_recording(tmp_path / "b.h5").n == 120


def test_twin_differs_only_by_the_perturbation(tiny, tmp_path):
    """A twin run (time.perturbation) starts from the same state, moved by
    exactly that much per particle, with the same particles hot."""
    twin = tmp_path / "twin.h5"
    yade(DRUM, TINY, twin, "time.perturbation=1e-7")
    a, b = read_recording(tiny), read_recording(twin)
    moved = np.linalg.norm(b.x0 - a.x0, axis=1)
    np.testing.assert_allclose(moved, 1e-7, rtol=1e-6)
    np.testing.assert_array_equal(a.T0, b.T0)
    assert a.t0 == b.t0
    with h5py.File(twin) as f:
        assert f.attrs["perturbation"] == 1e-7 and f.attrs["seconds_until_t0"] > 0


def test_twins_at_t1_start_where_the_extrapolation_starts(tiny, tmp_path):
    """Twins perturbed at t1 record the same period as the DEM (bit for
    bit) and start their reference periods from its state at t1, every
    particle moved by exactly 1e-7 m, temperatures untouched; two twins get
    independent vectors."""
    a = read_recording(tiny)
    with h5py.File(tiny) as f:
        ref_x = f["/reference/position"][0]
    starts = []
    for k in (1, 2):
        out = tmp_path / f"twin{k}.h5"
        yade(DRUM, TINY, out, "time.perturbation=1e-7", 'time.perturb_at="t1"', f"time.twin={k}",
             "time.reference_periods=1")
        b = read_recording(out)
        np.testing.assert_array_equal(b.x1, a.x1)
        np.testing.assert_array_equal(b.T1, a.T1)
        assert b.n_contact_rows == a.n_contact_rows
        with h5py.File(out) as f:
            x, T = f["/reference/position"][0], f["/reference/temperature"][0]
            assert f.attrs["perturb_at"] == "t1" and f.attrs["twin"] == k
        np.testing.assert_allclose(np.linalg.norm(x - a.x1, axis=1), 1e-7, rtol=1e-6)
        np.testing.assert_array_equal(T, a.T1)
        starts.append(x - a.x1)
    np.testing.assert_array_equal(ref_x, a.x1)          # the DEM's own reference is not moved
    u, v = (d / np.linalg.norm(d, axis=1)[:, None] for d in starts)
    assert np.abs(np.sum(u * v, axis=1)).mean() < 0.8      # independent directions


@pytest.mark.parametrize("scene, effects", [
    (TINY, []),
    (KILN, ['scene.effects=["gravity", "rotation", "rolling_resistance", "conduction", '
            '"wall_conduction"]'])])
def test_twins_from_the_state_at_t1_cost_only_their_reference_periods(tmp_path, scene, effects):
    """save_t1 saves the scene at t1; from_t1 runs a twin of its reference
    periods only.  YADE's heat engine re-applies particleT0 on its first
    step after a load: the twin does that step's conduction itself, so that
    a twin moved by nothing (1e-300 m) gives the DEM's reference
    temperatures to 1e-9 K and positions to 1e-15 m over 40 steps (with the
    heated shell too); it names the DEM's recording (made from its partial
    file while that one still runs) and holds none of its recorded periods,
    which `run` says in one line.  A state of
    another run of the recording is refused."""
    short = ("time.tau=0.001", "time.recorded_periods=1", "time.reference_periods=2", *effects)
    main, state = tmp_path / "main.h5", tmp_path / "t1.xml.bz2"
    yade(DRUM, scene, main, *short, f"save_t1={state}")
    twin = ("time.perturb_at=\"t1\"", "time.twin=1", f"from_t1={state}", *short)
    # as while the DEM still runs its reference periods: only its partial file is there
    os.replace(main, tmp_path / "main.partial.h5")
    p = yade(DRUM, scene, tmp_path / "same.h5", "time.perturbation=1e-300", *twin)
    os.replace(tmp_path / "main.partial.h5", main)
    assert "spin-up" not in p.stdout and "record" not in p.stdout.replace("recording", "")
    with h5py.File(main) as a, h5py.File(tmp_path / "same.h5") as b:
        assert b.attrs["complete"] and b.attrs["recording_id"] != a.attrs["recording_id"]
        assert b.attrs["twin_of"] == a.attrs["recording_id"] and "record" not in b
        np.testing.assert_array_equal(a["/particles/radius"][()], b["/particles/radius"][()])
        T, Tb = a["/reference/temperature"][()], b["/reference/temperature"][()]
        assert np.abs(np.diff(T, axis=0)).max() > 1e-3        # K: a period conducts
        assert np.abs(T - Tb).max() < 1e-9
        assert np.abs(a["/reference/position"][()] - b["/reference/position"][()]).max() < 1e-15
    with pytest.raises(RecordingError, match="holds its reference periods only"):
        read_recording(tmp_path / "same.h5")
    yade(DRUM, scene, tmp_path / "moved.h5", "time.perturbation=1e-7", *twin)
    with h5py.File(main) as a, h5py.File(tmp_path / "moved.h5") as b:
        moved = np.linalg.norm(b["/reference/position"][0] - a["/record/t1/position"][()], axis=1)
        np.testing.assert_allclose(moved, 1e-7, rtol=1e-6)
    yade(DRUM, scene, main, *short)                          # the recording made again
    p = yade(DRUM, scene, tmp_path / "stale.h5", "time.perturbation=1e-7", *twin, check=False)
    assert p.returncode == 2 and "not the state at t1 of" in p.stderr


def test_study_on_the_tiny_drum(tiny, tmp_path):
    """A small sweep on a real recording: every figure of every point is
    finite and positive where it must be; the DEM's own scheme at n = 1
    with one-sample rows replays the recorded period to round-off; coarser
    sampling costs the recorded period accuracy."""
    from extrapolate.analysis import study
    from extrapolate.method.replay import SCHEMES
    grid = {"sample_factor": (1, 5), "max_duration": (1, 10, None), "scheme": tuple(SCHEMES)}
    rows = study.study([tiny], grid, cells=10, csv_path=tmp_path / "s.csv", progress=None)
    assert len(rows) == len(study.points(grid))
    for r in rows:
        for k in ("eps_rel_mean", "eps_rel_worst", "exchange_error_mean", "recorded_eps_rel",
                  "recorded_max_error_K", "seconds_per_period", "seconds_table"):
            assert np.isfinite(r[k]) and r[k] >= 0, (k, r)
        assert r["rows"] > 0 and r["table_bytes"] > 0 and r["peak_memory_bytes"] > 0
        assert r["eps_rel_worst"] >= r["eps_rel_mean"]
    by = {(r["sample_factor"], r["max_duration"], r["scheme"]): r for r in rows}
    assert by[(1, "none", "dem")]["recorded_max_error_K"] < 1e-9
    assert by[(5, 1, "exact")]["recorded_max_error_K"] > 10 * by[(1, 1, "exact")]["recorded_max_error_K"]
    assert (tmp_path / "s.csv").read_text().count("\n") == len(rows) + 1
    # the study's in-process extrapolation is what `extrapolate run` writes
    from extrapolate.analysis.compare import compare, recorded_period
    from extrapolate.files.inputs import open_inputs
    with h5py.File(tiny) as f:
        count = len(f["reference/time"]) - 1
    for n, d, s in ((1, 10, "exact"), (5, "none", "paper"), (5, "none", "dem")):
        out = tmp_path / f"{n}-{d}-{s}.h5"
        run(tiny, out, Settings(periods=count, sample_factor=n, scheme=s,
                                max_duration=None if d == "none" else d), progress=False)
        inputs = open_inputs(tiny, {"e": out})
        later = [b["e"]["eps_rel"] for b in compare(inputs, cells=10).boundaries
                 if b["k"] > 0]
        assert by[(n, d, s)]["eps_rel_mean"] == np.mean(later)
        assert by[(n, d, s)]["recorded_max_error_K"] == recorded_period(
            inputs.recording, inputs.extrapolation, 10)["max_error"]


def test_contacts_from_positions_are_yades_interactions(tmp_path):
    """In the turning tiny drum, the contacts the recorder finds from
    positions are YADE's real sphere-sphere interactions at every one of
    2,000 steps (the recorder's check would raise otherwise), and the check
    refuses a missing contact and an overlap off by 1e-12 m."""
    out = tmp_path / "check.json"
    yade(os.path.join(os.path.dirname(__file__), "yade_check_contacts.py"), TINY, out)
    h = json.load(open(out))
    assert h["steps"] == 2000 and min(h["contacts"]) > 100      # a packed, moving bed
    assert h["rebuilds"] > 1                                    # the Verlet list was renewed
    assert h["refused"] == [True, True]


@pytest.fixture(scope="module")
def tiny_r2(tmp_path_factory):
    """The tiny drum recording two periods, its reference periods and two
    twins perturbed at t1."""
    d = tmp_path_factory.mktemp("r2")
    yade(DRUM, TINY, d / "r2.h5", "time.recorded_periods=2", "time.reference_periods=4")
    for k in (1, 2):
        yade(DRUM, TINY, d / f"twin{k}.h5", "time.recorded_periods=2", "time.reference_periods=4",
             "time.perturbation=1e-7", 'time.perturb_at="t1"', f"time.twin={k}")
    return d / "r2.h5", [d / "twin1.h5", d / "twin2.h5"]


def test_the_dems_scheme_conducts_by_any_law_as_the_dem_would(tiny, tmp_path):
    """Heat does not act on the mechanics here, so the DEM's conduction by a
    law is the explicit step of every step's contacts by that law: the dem
    scheme at sample_every = 1.  With YADE's own law it gives the heat
    engine's T(t1) to round-off (the next test); with the paper's law, which
    YADE's engine does not have, it gives that step, computed here from the
    raw rows and overlaps of every sample, to round-off: the DEM with the
    paper's law, from the same recording."""
    from extrapolate.method.thermal_case import ThermalCase
    rec = read_recording(tiny)
    assert rec.sample_every == 1
    run(tiny, tmp_path / "p.h5", Settings(periods=1, scheme="dem",
                                          case=ThermalCase(law="paper")), progress=False)
    with h5py.File(tmp_path / "p.h5") as f:
        replayed = f["/recorded_period/temperature"][()]
    sample, i, j, _ = rec.contacts()
    overlap = rec.overlaps()
    H = conductance(rec.radius[i], rec.radius[j], rec.conductivity[i], rec.conductivity[j],
                    overlap, "paper")
    T, C, n = rec.T0.copy(), rec.heat_capacity, rec.n
    edges = np.searchsorted(sample, np.arange(len(rec.sample_time) + 1))
    for a, b in zip(edges[:-1], edges[1:]):        # one DEM step a sample
        q = H[a:b] * (T[j[a:b]] - T[i[a:b]])
        T = T + rec.dt * (np.bincount(i[a:b], q, n) - np.bincount(j[a:b], q, n)) / C
    np.testing.assert_allclose(replayed, T, rtol=0, atol=1e-10)
    assert np.abs(replayed - rec.T1).max() > 0.1      # another law: another T(t1)


def test_recorded_periods_are_the_dems_consecutive_periods(tiny, tiny_r2, tmp_path):
    """time.recorded_periods = 2 records the same trajectory (bit for bit)
    over two periods: its inner boundary is the single recording's t1, its
    t1 the single recording's first reference period; its two tables
    replayed in order with the DEM's scheme give its T(t1) to round-off."""
    out = tiny_r2[0]
    a, b = read_recording(tiny), read_recording(out)
    assert b.recorded_periods == 2 and np.isclose(b.tau, a.tau) and np.isclose(b.t1, a.t1 + a.tau)
    np.testing.assert_array_equal(b.boundary_position(1), a.x1)
    np.testing.assert_array_equal(b.boundary_temperature(1), a.T1)
    with h5py.File(tiny) as f:
        np.testing.assert_array_equal(b.x1, f["/reference/position"][1])
        np.testing.assert_array_equal(b.T1, f["/reference/temperature"][1])
    assert b.period_samples(0) == (0, len(a.sample_time))
    attrs = run(out, tmp_path / "x.h5", Settings(periods=2, scheme="dem"), progress=False)
    assert attrs["chain"] == "cycle" and attrs["recorded_period_max_error"] < 1e-9


def test_study_with_twins_and_chains(tiny, tiny_r2, tmp_path):
    """The study on a two-period recording with twins: the points it can
    give (group 2 only unchained); each row what `extrapolate run` and
    `compare` give for its setting; the DEM's fall times those of compare;
    the user's DEM seconds from the recording's own timings."""
    from extrapolate.analysis import study
    from extrapolate.analysis.compare import compare
    from extrapolate.files.inputs import open_inputs
    rec, twins = tiny_r2
    grid = {"sample_factor": (1,), "max_duration": (10,), "scheme": ("exact",),
            "group": (1, 2), "chain": ("none", "random")}
    rows = study.study([rec], grid, cells=10, twins=twins, progress=None)
    by = {(r["group"], r["chain"]): r for r in rows}
    assert set(by) == {(1, "none"), (1, "random"), (2, "none")}
    with h5py.File(rec) as f:
        until, record = f.attrs["seconds_until_t0"], f.attrs["seconds_record"] / 2
        plain = np.median(f.attrs["seconds_reference_periods"])
    for (g, c), r in by.items():
        out = tmp_path / f"{g}-{c}.h5"
        run(rec, out, Settings(periods=4 // g, group=g, chain=c), progress=False)
        rep = compare(open_inputs(rec, {"e": out}, twins), cells=10)
        later = [b["e"]["eps_rel"] for b in rep.boundaries if "e" in b and b["k"] > 0]
        assert np.isclose(r["eps_rel_mean"], np.mean(later), rtol=1e-12)
        first = 2 - g if c == "none" else 0
        assert np.isclose(r["dem_seconds_recording"], until + first * plain + (2 - first) * record)
        assert np.isclose(r["seconds_full_dem"], until + 2 * plain + 4 * plain)
        assert r["within_spread"] in (True, False)
        if g == 1:
            dem = rep.fall_times["full_dem"]["gap"]["0.5"]
            assert (np.isnan(r["gap_t50_dem_s"]) if dem is None else
                    np.isclose(r["gap_t50_dem_s"], dem))
    # a twin of another scene (one recorded period, not two), and one of
    # the same scene whose reference boundaries are not the recording's
    with pytest.raises(CompareError, match="another scene .*time.recorded_periods = 1, not 2"):
        study.study([rec], grid, cells=10, twins=[tiny], progress=None)
    short = tmp_path / "short.h5"
    shutil.copy(twins[0], short)
    with h5py.File(short, "r+") as f:
        f["reference/time"].resize(len(f["reference/time"]) - 1, axis=0)
    with pytest.raises(RecordingError, match="reference boundaries"):
        study.study([rec], grid, cells=10, twins=[short], progress=None)


def test_a_chain_that_does_not_fit_is_refused_not_dropped(tiny_r2, tmp_path):
    """study --chains blocks none --tables 7 on two recorded periods: no
    blocks chain of 7 tables fits; refused by name before any table is
    built (it was left out without a word)."""
    from extrapolate.analysis import study
    grid = {"sample_factor": (1,), "max_duration": (10,), "scheme": ("exact",),
            "chain": ("blocks", "none"), "tables": (7,)}
    with pytest.raises(ValueError, match="no chain blocks of 7 tables fits"):
        study.study([tiny_r2[0]], grid, cells=10, csv_path=tmp_path / "s.csv", progress=None)
    assert not (tmp_path / "s.csv").exists()
