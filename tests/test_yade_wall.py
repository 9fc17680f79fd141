"""The heated shell in YADE (scene effect wall_conduction): one sphere on
the shell against the analytic exponential, the tiny drum's energy balance
and its recorded period replayed with the wall's rows."""
import json
import os
import shutil

import h5py
import numpy as np
import pytest

from extrapolate.method.conductance import wall_conductance
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from extrapolate.files.recording import read_recording
from yade_run import DRUM, TINY, needs_yade, yade

pytestmark = [needs_yade, pytest.mark.yade]

T_W, K_W, R, K, CP, RHO = 80.0, 50.0, 0.005, 100.0, 840.0, 2500.0
HEATED = ("wall.temperature=80.0", "wall.conductivity=50.0", 'thermal.initial="uniform"')


@pytest.mark.parametrize("every", [1, 5])
def test_one_sphere_on_the_heated_shell_follows_the_exponential(tmp_path, every):
    """A single sphere settled on the drum's shell (no rotation): every
    sample has its one wall row, of the law's conductance per facet it
    touches (H = 2 (k + k_w) r); its temperature approaches T_w as
    T_w + (T0 - T_w) exp(-H t / C), to the explicit step's error, and as the
    explicit product (1 - H n dt / C) over the samples to round-off: the
    shell exchanges at the recorder's pace, once every n = sample_every
    steps with a step of n dt; the recorded period replays it (dem scheme)
    to round-off."""
    out = tmp_path / "one.h5"
    yade(DRUM, TINY, out, 'scene.effects=["gravity", "conduction", "wall_conduction"]',
         "particles.count=1", "time.settle=0.3", "time.spin_up=0.0", "time.tau=0.25",
         "time.recorded_periods=4", "time.reference_periods=0", f"time.sample_every={every}",
         *HEATED)
    rec = read_recording(out)
    with h5py.File(out) as f:
        assert f.attrs.get("wall_exchange_every", 1) == every
    attrs = run(out, tmp_path / "x.h5", Settings(periods=1, scheme="dem"), progress=False)
    assert attrs["recorded_period_max_error"] < 1e-9
    sample, i, j, H = rec.sample_rows(0, len(rec.sample_time))
    H_w = float(wall_conductance(R, K, K_W, 0.0))
    assert np.array_equal(sample, np.arange(len(rec.sample_time)))     # resting: always touching
    assert np.all(j == 1)                                              # the wall's node
    touching = np.round(H / H_w)
    np.testing.assert_allclose(H, touching * H_w, rtol=1e-12)
    assert set(touching) <= {1.0, 2.0}                                 # a face, or a crease
    C = float(rec.heat_capacity[0])
    assert C == pytest.approx(RHO * CP * 4 / 3 * np.pi * R**3, rel=1e-12)
    dt = rec.sample_every * rec.dt
    T = np.array([rec.boundary_temperature(r)[0] for r in range(5)])
    per_period = len(sample) // 4
    explicit = [rec.T0[0]]
    for r in range(4):
        h = H[r * per_period:(r + 1) * per_period]
        explicit.append(T_W + (explicit[-1] - T_W) * np.prod(1 - h * dt / C))
    np.testing.assert_allclose(T, explicit, rtol=1e-12)
    t = dt * np.arange(0, 4 * per_period + 1, per_period)
    exact = T_W + (rec.T0[0] - T_W) * np.exp(-np.concatenate([[0], np.cumsum(
        [H[r * per_period:(r + 1) * per_period].sum() for r in range(4)])]) * dt / C)
    np.testing.assert_allclose(T, exact, rtol=1e-4 * every)     # first order in the step
    assert (T_W - T[-1]) / (T_W - T[0]) < 0.5                          # a real approach
    assert t[-1] == pytest.approx(1.0)


@pytest.fixture(scope="module")
def heated(tmp_path_factory):
    out = tmp_path_factory.mktemp("heated") / "heated.h5"
    p = yade(DRUM, TINY, out, 'scene.effects=["gravity", "rotation", "rolling_resistance", '
             '"conduction", "wall_conduction"]', "time.reference_periods=1", *HEATED)
    (out.parent / "stdout.txt").write_text(p.stdout)
    return out


def test_the_size_said_counts_the_walls_rows(heated):
    """Before its first step the recorder says what the file will take,
    the wall's rows counted: within 30 % of the file written."""
    line = next(x for x in (heated.parent / "stdout.txt").read_text().splitlines()
                if "the recording will take about" in x)
    assert "spheres on the wall" in line
    said = float(line.split("about ")[1].split(" MiB")[0]) * 2**20
    assert abs(said / os.path.getsize(heated) - 1) < 0.3


def test_the_heated_drum_balances_its_energy_and_its_recording_replays(heated, tmp_path):
    """The tiny drum with its shell at 80 K and a bed at 10 K: the DEM's sum
    C T grows by the heat it let in through the shell, to round-off; the
    recorded period replayed with the dem scheme, wall rows in, gives YADE's
    T(t1) to 1e-9 K; the extrapolation balances its own heat."""
    with h5py.File(heated) as f:
        C = f["/particles/heat_capacity"][()]
        T0, T1 = f["/record/t0/temperature"][()], f["/record/t1/temperature"][()]
        heat = float(f.attrs["dem_wall_heat"])
        assert f.attrs["wall_temperature"] == T_W and len(f["/record/wall/i"]) > 0
        assert "ThermalEngine" in json.loads(f.attrs["engines"])["engines"]
    assert np.all(T0 == 10.0) and heat > 0
    assert abs(C @ T1 - C @ T0 - heat) <= 1e-12 * (C @ T1)
    assert T1.min() >= 10.0 and T1.max() <= T_W
    attrs = run(heated, tmp_path / "x.h5", Settings(periods=20, scheme="dem"), progress=False)
    assert attrs["recorded_period_max_error"] < 1e-9
    assert attrs["energy_relative_drift"] < 1e-12 and attrs["wall_heat"] > 0


def test_the_heating_report_follows_the_dem(heated, tmp_path):
    """extrapolate heating: the DEM's and the extrapolation's mean
    temperature share the DEM's boundaries up to t1 and then rise (the
    shell is hotter than the whole bed); the report is written."""
    from extrapolate.cli import main
    ext = tmp_path / "x.h5"
    run(heated, ext, Settings(periods=4), progress=False)
    out = tmp_path / "heating.json"
    assert main(["heating", str(heated), str(ext), "--report", str(out)]) == 0
    rep = json.load(open(out))
    dem, e = rep["series"]["full_dem"], rep["series"]["extrapolated (none)"]
    assert rep["wall_temperature"] == T_W and rep["start_temperature"] == pytest.approx(10.0)
    assert rep["time_axis"].startswith("s of the DEM's clock") and dem["time"][0] == rep["t0"]
    np.testing.assert_allclose(dem["time"][:3], e["time"][:3], rtol=1e-12)
    np.testing.assert_allclose(dem["mean"][:2], e["mean"][:2], rtol=1e-13)   # the DEM's, to t1
    assert np.all(np.diff(e["mean"]) > 0) and np.all(np.diff(dem["mean"]) > 0)
    assert e["max_mean_error_K"] == pytest.approx(abs(e["mean"][2] - dem["mean"][2]))
    # the results object read back from its JSON writes that JSON again (the figure's way)
    from extrapolate.analysis.heating import Heating
    back = Heating.from_json(rep)
    assert e["cost"] is not None and back.series["extrapolated (none)"]["cost"].periods == 100
    assert json.loads(json.dumps(back.as_json())) == rep
    # the data contract makes the DEM's timings optional: without them, no cost table
    bare = tmp_path / "bare.h5"
    shutil.copy(heated, bare)
    with h5py.File(bare, "r+") as f:
        for k in [k for k in f.attrs if k.startswith("seconds")]:
            del f.attrs[k]
    ext2 = tmp_path / "x2.h5"
    run(bare, ext2, Settings(periods=4), progress=False)
    assert main(["heating", str(bare), str(ext2), "--report", str(tmp_path / "h2.json")]) == 0
    rep2 = json.load(open(tmp_path / "h2.json"))
    assert rep2["series"]["extrapolated (none)"]["cost"] is None
    assert rep2["series"]["extrapolated (none)"]["reach"] == e["reach"]


def test_lifters_conduct_as_the_scene_says(tmp_path):
    """scenes/lifters.toml, shortened, with its shell heated, the lifters
    held at the wall temperature or adiabatic: the DEM's sum C T grows by
    the heat through the wall to round-off; the recorded period replays
    YADE's T(t1) with the wall's rows; heated lifters let in more heat than
    adiabatic ones (the same flow: the key acts from t0)."""
    heat = {}
    for thermal in ("wall", "adiabatic"):
        out = tmp_path / f"{thermal}.h5"
        yade(DRUM, str(TINY).replace("tiny.toml", "lifters.toml"), out,
             'scene.effects=["gravity", "rotation", "rolling_resistance", "conduction", '
             '"wall_conduction"]', "time.settle=0.1", "time.tau=0.1", "time.recorded_periods=1",
             "time.reference_periods=0", "time.sample_every=1",   # every step: YADE's T(t1)
             f'drum.lifter_thermal="{thermal}"', *HEATED)
        with h5py.File(out) as f:
            C = f["/particles/heat_capacity"][()]
            T0, T1 = f["/record/t0/temperature"][()], f["/record/t1/temperature"][()]
            heat[thermal] = float(f.attrs["dem_wall_heat"])
        assert heat[thermal] > 0
        assert abs(C @ T1 - C @ T0 - heat[thermal]) <= 1e-12 * (C @ T1)
        attrs = run(out, tmp_path / f"x-{thermal}.h5", Settings(periods=1, scheme="dem"),
                    progress=False)
        assert attrs["recorded_period_max_error"] < 1e-9
    assert heat["wall"] > heat["adiabatic"]
