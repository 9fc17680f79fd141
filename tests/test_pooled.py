"""Recordings side by side, pooled (extrapolate/files/pooled.py): the rows
and boundaries of the parts, exactly; the seams paired as any two tables;
what a pooled recording's own periods replay, bit for bit as alone; what is
refused."""
import json
import shutil

import h5py
import numpy as np
import pytest

from extrapolate.analysis.cross_validation import PeriodTables
from extrapolate.analysis.jackknife import cycle_of
from extrapolate.errors import FileError, RecordingError, SettingError
from extrapolate.files import synthetic
from extrapolate.files.inputs import open_inputs
from extrapolate.files.pooled import pool, read_pooled
from extrapolate.files.recording import read_recording
from extrapolate.files.table_store import scratch
from extrapolate.method import chain as chains
from extrapolate.method.extrapolation import Settings
from extrapolate.method.pairing import groups_of, pair
from extrapolate.method.thermal_case import ThermalCase
from extrapolate.pipeline.run import run
from conftest import ROOT, cli

N = 150


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Three replicates (beds of their own) of 2, 2 and 3 periods, and a
    recording of other particles."""
    d = tmp_path_factory.mktemp("pooled")
    synthetic.recording(d / "a.h5", n=N, samples=60, periods=2, rng=1)
    synthetic.recording(d / "b.h5", n=N, samples=60, periods=2, rng=2)
    synthetic.recording(d / "c.h5", n=N, samples=90, periods=3, rng=3)
    synthetic.recording(d / "other.h5", n=N + 1, samples=60, periods=2, rng=4)
    return d


def test_a_pooled_recording_is_its_parts_rows_and_boundaries_in_order(files):
    a, b, c = (read_recording(files / f"{k}.h5") for k in "abc")
    p = pool([a, b, c])
    assert p.recorded_periods == 7 and p.parts == (b, c, a)
    assert np.isclose(p.tau, a.tau) and p.t1 == a.t1
    S = [len(r.sample_time) for r in (b, c, a)]
    rows = p.sample_rows(0, sum(S))
    want = [r.sample_rows(0, s) for r, s in zip((b, c, a), S)]
    want[1] = (want[1][0] + S[0],) + want[1][1:]
    want[2] = (want[2][0] + S[0] + S[1],) + want[2][1:]
    for got, parts in zip(rows, zip(*want)):
        assert np.array_equal(got, np.concatenate(parts))
    # rows across a part's end, read from both files
    mid = p.offsets[S[0]]
    got = p.contacts(int(mid) - 5, int(mid) + 5)
    assert np.array_equal(got[0][:5], b.contacts(b.n_contact_rows - 5)[0])
    assert np.array_equal(got[0][5:], c.contacts(0, 5)[0] + S[0])
    periods = ([b.period_samples(r) for r in range(2)]
               + [tuple(v + S[0] for v in c.period_samples(r)) for r in range(3)]
               + [tuple(v + S[0] + S[1] for v in a.period_samples(r)) for r in range(2)])
    assert [p.period_samples(r) for r in range(7)] == periods
    starts = [b.x0, b.inner_x[0], c.x0, c.inner_x[0], c.inner_x[1], a.x0, a.inner_x[0], a.x1]
    assert all(np.array_equal(p.boundary_position(r), x) for r, x in enumerate(starts))
    assert sorted(p.seams) == [2, 5]
    assert np.array_equal(p.end_position(2), b.x1) and np.array_equal(p.end_position(5), c.x1)
    assert np.array_equal(p.end_temperature(5), c.T1)
    assert np.array_equal(p.end_position(4), c.inner_x[1])
    assert np.array_equal(p.own_T0, a.T0) and np.array_equal(p.T1, a.T1)
    assert p.identity == a.identity and p.pooled_ids == (b.identity, c.identity)


def test_the_chain_pairs_at_a_seam_and_goes_on_by_the_identity_within_a_replicate(files):
    a, b = (read_recording(files / f"{k}.h5") for k in "ab")
    p = pool([a, b])
    chain = chains.build(p, "cycle", 8)
    groups = groups_of(p.radius, p.material)
    assert np.array_equal(chain.pairing[0, 1], np.arange(N))
    assert np.array_equal(chain.pairing[2, 3], np.arange(N))
    assert np.array_equal(chain.pairing[1, 2], pair(b.x1, a.x0, groups))   # the seam
    assert np.array_equal(chain.pairing[3, 0], pair(a.x1, b.x0, groups))   # the wrap
    assert not np.array_equal(chain.pairing[1, 2], np.arange(N))


def test_a_pooled_recordings_own_periods_replay_as_the_recording_alone(files, tmp_path):
    """The last table alone (chain none) is the first recording's own last
    period: the extrapolation is the one of that recording alone, bit for
    bit; the recorded periods' replay restarts at the seam from the DEM's
    own start, so it matches T(t1) as the recording alone does."""
    paths = [files / "a.h5", files / "b.h5"]
    for chain in ("none", "cycle"):
        s = Settings(periods=6, chain=chain)
        run(paths, tmp_path / f"p_{chain}.h5", s, progress=False)
        run(paths[0], tmp_path / f"a_{chain}.h5", s, progress=False)
    with h5py.File(tmp_path / "p_none.h5") as p, h5py.File(tmp_path / "a_none.h5") as a:
        assert np.array_equal(p["periods/temperature"][()], a["periods/temperature"][()])
        assert np.array_equal(p["periods/position"][()], a["periods/position"][()])
    with h5py.File(tmp_path / "p_cycle.h5") as p, h5py.File(tmp_path / "a_cycle.h5") as a:
        assert p.attrs["recorded_period_max_error"] == a.attrs["recorded_period_max_error"]
        assert p.attrs["energy_relative_drift"] < 1e-13          # heat conserved
        assert p.attrs["recorded_periods"] == 4
        assert not np.array_equal(p["periods/temperature"][-1], a["periods/temperature"][-1])


def test_the_jackknifes_cycle_is_the_pooled_extrapolations_cycle(files, tmp_path):
    """cycle_of (the interval's cycle) and the default extrapolation's
    cycle pair the seams alike: the same temperatures, period by period."""
    p = read_pooled([files / "a.h5", files / "c.h5"])
    run([files / "a.h5", files / "c.h5"], tmp_path / "e.h5",
        Settings(periods=10, chain="cycle", scheme="exact"), progress=False)
    with h5py.File(tmp_path / "e.h5") as f:
        T = f["periods/temperature"][()]
    with scratch() as file:
        got = cycle_of(p, PeriodTables(p, file, "exact"), range(p.recorded_periods), 10)
    assert np.allclose(got, T, rtol=0, atol=1e-9)


def test_recordings_that_are_no_replicates_of_one_scene_are_refused(files, tmp_path):
    a = read_recording(files / "a.h5")
    with pytest.raises(RecordingError, match=r"other\.h5: not a replicate of .*a\.h5: its "
                                             r"particle count is 151, not 150"):
        pool([a, read_recording(files / "other.h5")])
    with pytest.raises(RecordingError, match="the same recording as .*give each replicate once"):
        pool([a, read_recording(files / "a.h5")])
    scene = tmp_path / "s.h5"
    synthetic.recording(scene, n=N, samples=60, periods=2, rng=5, dt=2e-4)
    with pytest.raises(RecordingError, match="its dt is 0.0002, not 0.0001"):
        pool([a, read_recording(scene)])


def test_what_a_pooled_recording_does_not_take_is_refused_in_one_line(files, tmp_path):
    paths = [files / "a.h5", files / "c.h5"]      # c's 3 periods, then a's 2: the seam at 3
    with pytest.raises(SettingError, match="hold the seam at its boundary 3"):
        Settings(group=3).check_for(read_pooled(paths))          # the table [2, 5)
    Settings(group=2).check_for(read_pooled(paths))              # [1, 3) and [3, 5): taken
    with pytest.raises(RecordingError, match="own thermal case only"):
        run(paths, tmp_path / "x.h5", Settings(periods=2, case=ThermalCase(conductivity=5.0)),
            progress=False)
    run(paths, tmp_path / "e.h5", Settings(periods=2), progress=False)
    with pytest.raises(FileError, match=r"pooled with .*c\.h5 \(pooled_recordings\), not with "
                                        r"none: give the recordings it was made from"):
        open_inputs(paths[0], [tmp_path / "e.h5"], reference=False)
    assert open_inputs(paths, [tmp_path / "e.h5"], reference=False).recording.recorded_periods == 5
    r = cli("run", *paths, "--group", "3", "-o", tmp_path / "y.h5")
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--group 3" in r.stderr
    r = cli("run", files / "a.h5", files / "other.h5", "-o", tmp_path / "y.h5")
    assert r.returncode == 2 and "not a replicate" in r.stderr
    assert not (tmp_path / "y.h5").exists()


def test_plot_finds_the_recordings_an_extrapolation_pooled(files, tmp_path):
    """`plot EXT` reads the recording and the replicates its extrapolation
    names (recording, pooled_recordings); given only the first, refused."""
    paths = [files / "a.h5", files / "b.h5"]
    run(paths, tmp_path / "e.h5", Settings(periods=3), progress=False)
    with h5py.File(tmp_path / "e.h5") as f:
        assert json.loads(f.attrs["pooled_recordings"]) == [str(files / "b.h5")]
        assert json.loads(f.attrs["pooled_ids"]) == [read_recording(paths[1]).identity]
    r = cli("plot", tmp_path / "e.h5", "-o", tmp_path / "p.png")
    assert r.returncode == 0 and (tmp_path / "p.png").stat().st_size > 0, r.stderr
    r = cli("plot", tmp_path / "e.h5", files / "a.h5", "-o", tmp_path / "q.png")
    assert r.returncode == 2 and "pooled with" in r.stderr and not (tmp_path / "q.png").exists()


def test_replicates_of_a_drum_with_lifters_start_with_them_at_one_angle(files, tmp_path):
    """Six lifters and periods of a quarter turn: 3 periods apart turn the
    drum 0.75 turns, not whole lifter spacings: the scene refuses it (and
    names 4), the launcher chooses 4, and pooling refuses a replicate so
    made (its seams would pair beds with the lifters at two angles)."""
    from extrapolate.dem import bed_geometry, scene
    from extrapolate.pipeline import replicates
    lifters = scene.load(f"{ROOT}/scenes/lifters.toml")
    assert bed_geometry.decorrelation(lifters, 3) == 4
    assert bed_geometry.decorrelation(scene.load(f"{ROOT}/scenes/tiny.toml"), 3) == 3
    with pytest.raises(scene.SceneError, match="give time.decorrelate = 4"):
        scene.load(f"{ROOT}/scenes/lifters.toml", {"time.perturbation": 1e-7,
                                                   "time.perturb_at": "bed",
                                                   "time.decorrelate": 3})
    argv = replicates.commands(f"{ROOT}/scenes/lifters.toml", tmp_path, 2)[1][1]
    assert "time.decorrelate=4" in argv
    drum = {"scene": {"name": "x"}, "drum": {"lifters": 6}, "time": {"tau": 0.25}}
    for name, extra in (("a", {}), ("b", {"decorrelate": 3, "perturb_at": "bed"})):
        shutil.copy(files / f"{name}.h5", tmp_path / f"{name}.h5")
        with h5py.File(tmp_path / f"{name}.h5", "a") as f:
            f.attrs["scene"] = json.dumps({**drum, "time": {"tau": 0.25, **extra}})
    with pytest.raises(RecordingError, match=r"b\.h5: 3 periods of 0\.25 rotations \(its "
                                             r"decorrelation\) turn the drum by 0\.75"):
        read_pooled([tmp_path / "a.h5", tmp_path / "b.h5"])
    with h5py.File(tmp_path / "b.h5", "a") as f:
        f.attrs["scene"] = json.dumps({**drum, "time": {"tau": 0.25, "decorrelate": 4}})
    assert read_pooled([tmp_path / "a.h5", tmp_path / "b.h5"]).recorded_periods == 4


def test_replicates_go_into_a_folder_not_over_a_file(tmp_path):
    """`replicates -o` naming a file (the scene, a recording) is refused in
    one line before anything runs; the file untouched."""
    from extrapolate.pipeline import replicates
    scene = tmp_path / "tiny.toml"
    shutil.copy(f"{ROOT}/scenes/tiny.toml", scene)
    before = scene.read_bytes()
    with pytest.raises(SettingError, match="a file, not a folder"):
        replicates.commands(scene, scene, 2)
    r = cli("replicates", scene, "-o", scene, "-k", "2")
    assert r.returncode == 2 and r.stderr.count("\n") == 1
    assert f"--outdir {scene}: a file, not a folder" in r.stderr
    assert scene.read_bytes() == before
