"""A wall at a fixed temperature in the replay (rows (i, N) against node N):
the analytic exponential of one particle on it, the energy balance (the
change of sum C T is the heat that entered through the wall), the maximum
principle within [min(T, T_w), max(T, T_w)], on ordinary and hard tables,
for every scheme."""
import numpy as np
import pytest

from extrapolate.method.collisions import build_table
from extrapolate.method.replay import SCHEMES, replay, scheme as make_scheme

T_WALL = 80.0


def table_with_wall(n, samples, rng, h=1.0, wall_h=2.0, max_slots=None):
    """Random sphere contacts among n particles and, at every sample, a
    few particles against the wall (j = n)."""
    rows = []
    for s in range(samples):
        i = rng.integers(0, n - 1, n)
        j = i + 1 + rng.integers(0, n - 1 - i)
        pairs = np.unique(np.column_stack([i, j]), axis=0)
        walled = np.unique(rng.integers(0, n, max(1, n // 5)))
        pairs = np.vstack([pairs, np.column_stack([walled, np.full(len(walled), n)])])
        hs = np.where(pairs[:, 1] == n, wall_h, h) * rng.random(len(pairs))
        rows.append(np.column_stack([np.full(len(pairs), s), pairs, hs]))
    r = np.vstack(rows)
    return build_table(r[:, 0].astype(int), r[:, 1].astype(int), r[:, 2].astype(int), r[:, 3],
                       max_slots=max_slots)


@pytest.mark.parametrize("name", list(SCHEMES))
@pytest.mark.parametrize("slot", [1e-3, 10.0])        # ordinary; H dt / C >> 1
def test_the_wall_balances_energy_and_bounds_temperatures(name, slot):
    rng = np.random.default_rng(4)
    n = 40
    C = rng.uniform(0.5, 2.0, n)
    t = table_with_wall(n, 30, rng, max_slots=1 if name == "dem" else 5)
    T0 = rng.uniform(10.0, 30.0, n)
    sch = make_scheme(name, C, slot, T_WALL)
    T = sch.with_wall(T0)
    for _ in range(20):
        sch.apply(T, t)
    assert T[n] == T_WALL                     # the wall does not move
    T = T[:n]
    assert np.all(np.isfinite(T))
    assert T.min() >= T0.min() - 1e-12 * T_WALL and T.max() <= T_WALL * (1 + 1e-12)
    assert sch.wall_heat > 0                  # heat came in from the hotter wall
    assert abs(C @ T - C @ T0 - sch.wall_heat) <= 1e-12 * (C @ T)


@pytest.mark.parametrize("name", list(SCHEMES))
def test_a_cooled_bed_loses_what_the_wall_takes(name):
    rng = np.random.default_rng(5)
    n = 30
    C = np.full(n, 1.0)
    t = table_with_wall(n, 20, rng, max_slots=1 if name == "dem" else None)
    T0 = rng.uniform(10.0, 30.0, n)
    T, sch = replay(T0, C, t, 1e-2, name, wall_temperature=-5.0)
    assert sch.wall_heat < 0 and T.min() >= -5.0 and T.max() <= T0.max()
    assert abs(C @ T - C @ T0 - sch.wall_heat) <= 1e-12 * abs(C @ T0)


def test_one_particle_on_a_heated_wall_follows_the_exponential():
    """One particle touching the wall at every sample with conductance H:
    exact gives T_w + (T0 - T_w) exp(-H t / C) to round-off; paper and dem
    its explicit Euler form (1 - H dt / C)^steps, dem step by step."""
    H, C, dt, steps, T0 = 0.3, 2.0, 0.05, 60, 20.0
    s = np.arange(steps)
    zeros, ones = np.zeros(steps, int), np.ones(steps, int)
    whole = build_table(s, zeros, ones, np.full(steps, H), max_slots=7)
    single = build_table(s, zeros, ones, np.full(steps, H), max_slots=1)
    t = dt * steps
    T, _ = replay([T0], [C], whole, dt, "exact", wall_temperature=T_WALL)
    np.testing.assert_allclose(T, T_WALL + (T0 - T_WALL) * np.exp(-H * t / C), rtol=1e-13)
    explicit = T_WALL + (T0 - T_WALL) * (1 - H * dt / C) ** steps
    T, _ = replay([T0], [C], single, dt, "dem", wall_temperature=T_WALL)
    np.testing.assert_allclose(T, explicit, rtol=1e-13)
    T, _ = replay([T0], [C], single, dt, "paper", wall_temperature=T_WALL)
    np.testing.assert_allclose(T, explicit, rtol=1e-13)


@pytest.mark.parametrize("name", list(SCHEMES))
def test_the_bed_ends_at_the_wall_temperature(name):
    rng = np.random.default_rng(6)
    n = 20
    C = rng.uniform(0.5, 2.0, n)
    t = table_with_wall(n, 10, rng, max_slots=1 if name == "dem" else None)
    sch = make_scheme(name, C, 1e-1, T_WALL)
    T = sch.with_wall(rng.uniform(10.0, 30.0, n))
    for _ in range(3000):
        sch.apply(T, t)
    np.testing.assert_allclose(T[:n], T_WALL, rtol=0, atol=1e-9)


def test_wall_rows_need_a_wall_temperature():
    t = build_table(np.arange(3), np.zeros(3, int), np.ones(3, int), np.ones(3))
    with pytest.raises(ValueError, match="need its temperature"):
        replay([20.0], [1.0], t, 1e-3, "exact")
    with pytest.raises(ValueError, match="wall temperature must be finite"):
        make_scheme("exact", [1.0], 1e-3, float("nan"))


# ------------------------------------------------------------ recordings with a wall

import h5py  # noqa: E402

from extrapolate.files import synthetic  # noqa: E402
from extrapolate.method.conductance import conductance, wall_conductance  # noqa: E402
from extrapolate.method.extrapolation import Settings  # noqa: E402
from extrapolate.pipeline.run import run  # noqa: E402
from extrapolate.files.recording import RecordingError, read_recording  # noqa: E402
from extrapolate.method.thermal_case import ThermalCase  # noqa: E402

N, SAMPLES, DT = 150, 60, 1e-3


@pytest.fixture(scope="module")
def walled(tmp_path_factory):
    path = tmp_path_factory.mktemp("wall") / "rec.h5"
    d = synthetic.recording(path, n=N, samples=SAMPLES, dt=DT, rng=2, wall_temperature=T_WALL)
    return path, d


def explicit_dem(T0, C, d, k=None, k_wall=50.0, r=0.005):
    """An independent oracle of YADE's scheme with a wall: at every sample,
    all contacts at once (sphere rows, then rows against the wall held at
    T_WALL), explicit Euler over the sample spacing."""
    T = np.array(T0, float)
    ws, wi, wh, _ = d["wall"]
    H, HW = d["H"], wh
    if k is not None:          # another conductivity: YADE's law of touching spheres
        H = np.full(len(d["H"]), 2 * k * r)
        HW = np.full(len(wh), 2 * (k + k_wall) * r)
    for s in range(SAMPLES):
        flux = np.zeros(len(T))
        m = d["sample"] == s
        f = H[m] * (T[d["j"][m]] - T[d["i"][m]])
        np.add.at(flux, d["i"][m], f)
        np.add.at(flux, d["j"][m], -f)
        w = ws == s
        np.add.at(flux, wi[w], HW[w] * (T_WALL - T[wi[w]]))
        T += DT * flux / C
    return T


def test_the_recorded_period_with_a_wall_is_the_dem_scheme(walled, tmp_path):
    """The recording's T(t1) (the dem scheme with the wall's rows) equals an
    independent explicit oracle; the extrapolation's replay of the recorded
    period from T(t0) gives it back to 1e-9 K."""
    path, d = walled
    assert len(d["wall"][0]) > SAMPLES                     # particles do touch the wall
    np.testing.assert_allclose(d["T1"], explicit_dem(d["T0"], d["C"], d), rtol=0, atol=1e-12)
    attrs = run(path, tmp_path / "e.h5", Settings(periods=2, scheme="dem"), progress=False)
    assert attrs["recorded_period_max_error"] < 1e-9


@pytest.mark.parametrize("name", list(SCHEMES))
def test_an_extrapolation_with_a_wall_balances_its_heat(walled, tmp_path, name):
    path, d = walled
    out = tmp_path / "e.h5"
    attrs = run(path, out, Settings(periods=30, scheme=name), progress=False)
    assert attrs["wall_temperature"] == T_WALL and attrs["wall_heat"] > 0
    assert attrs["energy_relative_drift"] < 1e-12
    with h5py.File(out) as f:
        T = f["/periods/temperature"][()]
    energy = T @ d["C"]
    assert np.all(np.diff(energy) > 0)              # the hotter wall only gives heat
    assert T.min() >= d["T0"].min() - 1e-9 and T.max() <= T_WALL + 1e-9
    assert energy[-1] - energy[0] == pytest.approx(attrs["wall_heat"], rel=1e-11)


def test_another_conductivity_reconducts_the_wall_too(walled, tmp_path):
    """A thermal case: the wall rows' conductances are the law's against a
    wall for the new conductivity, and the recorded period replayed from
    T(t0) is the oracle's at that conductivity."""
    path, d = walled
    attrs = run(path, tmp_path / "k.h5", Settings(periods=1, scheme="dem",
                                                  case=ThermalCase(conductivity=40.0)),
                progress=False)
    assert attrs["wall_heat"] > 0
    with h5py.File(tmp_path / "k.h5") as f:
        T1 = f["/recorded_period/temperature"][()]
    np.testing.assert_allclose(T1, explicit_dem(d["T0"], d["C"], d, k=40.0), rtol=0, atol=1e-9)


def test_the_wall_law_is_the_sphere_law_of_an_infinite_radius():
    r, k, kw, overlap = 0.004, 30.0, 12.0, np.array([0.0, 1e-5, 1e-4])
    np.testing.assert_allclose(wall_conductance(r, k, kw, overlap),
                               conductance(r, 1e9 * r, k, kw, overlap), rtol=1e-8)
    with pytest.raises(ValueError, match="no limit against a wall"):
        wall_conductance(r, k, kw, overlap, "kern")


@pytest.mark.parametrize("fault, message", [
    (lambda f: f.attrs.__delitem__("wall_temperature"), "missing root attribute 'wall_temperature'"),
    (lambda f: f["/record/wall/i"].__setitem__(0, N),
     f"/record/wall/i: row 0: particle {N}, not one of the {N} .0 to {N - 1}."),
    (lambda f: f["/record/wall/conductance"].__setitem__(3, -1.0),
     "/record/wall/conductance: row 3"),
    (lambda f: f["/record/wall/sample"].__setitem__(0, 5), "/record/wall/sample: row 1"),
])
def test_bad_wall_rows_are_refused_with_their_name(walled, tmp_path, fault, message):
    import shutil
    path = tmp_path / "bad.h5"
    shutil.copy(walled[0], path)
    with h5py.File(path, "r+") as f:
        fault(f)
    with pytest.raises(RecordingError, match=message.replace("(", r"\(")):
        read_recording(path).check_rows()


# ------------------------------------------------------------ heating observables

from extrapolate.analysis.heating import curves  # noqa: E402
from extrapolate.observables import reach_times  # noqa: E402


def test_reach_times_of_an_exponential_approach():
    """Mean T = T_w + (T0 - T_w) exp(-t / tau): 50 % at tau ln 2, 90 % at
    tau ln 10 (to the linear interpolation's error); never reached: NaN."""
    tau, T0 = 3.0, 20.0
    t = np.linspace(0, 20, 4001)
    mean = T_WALL + (T0 - T_WALL) * np.exp(-t / tau)
    got = reach_times(t, mean, T_WALL, (0.5, 0.9, 0.999))
    assert got[0.5] == pytest.approx(tau * np.log(2), rel=1e-5)
    assert got[0.9] == pytest.approx(tau * np.log(10), rel=1e-5)
    assert np.isnan(got[0.999])
    # a bed cooled by its wall: the same fractions of the way down
    cooled = reach_times(t, 2 * T0 - mean, 2 * T0 - T_WALL, (0.5,))
    assert cooled[0.5] == pytest.approx(tau * np.log(2), rel=1e-5)


def test_curves_are_the_heat_capacity_weighted_mean_and_spread():
    rng = np.random.default_rng(7)
    T, C = rng.uniform(10, 30, (5, 40)), rng.uniform(0.5, 2.0, 40)
    mean, spread = curves(T, C)
    np.testing.assert_allclose(mean, [np.average(row, weights=C) for row in T], rtol=1e-13)
    np.testing.assert_allclose(spread, [np.sqrt(np.cov(row, aweights=C, bias=True))
                                        for row in T], rtol=1e-12)


def test_the_check_of_a_heated_bed_points_to_heating(tmp_path, capsys):
    """check refuses a heated wall in one line that names the command that
    judges a heated bed."""
    from extrapolate.cli import main
    synthetic.recording(tmp_path / "w.h5", n=40, samples=40, dt=DT, rng=3,
                        wall_temperature=T_WALL, periods=4)
    assert main(["check", str(tmp_path / "w.h5")]) == 2
    err = capsys.readouterr().err
    assert "extrapolate heating REC EXT" in err and len(err.strip().splitlines()) == 1
