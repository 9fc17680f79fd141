"""Thermal cases chosen at extrapolation time on one recording: the laws'
conductances from the recorded overlaps, initial fields, hard cases far
beyond the explicit limit, refusals."""
import os
import warnings

import h5py
import numpy as np
import pytest

from extrapolate.analysis import compare
from extrapolate.files.extrapolation_file import read_extrapolation
from extrapolate.files import synthetic
from extrapolate.cli import main
from extrapolate.method.collisions import build_table
from extrapolate.method.conductance import conductance
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from extrapolate.files.recording import RecordingError, read_recording
from extrapolate.method.replay import replay
from extrapolate.method.thermal_case import ThermalCase, initial_field

N = 240


@pytest.fixture(scope="module")
def rec(tmp_path_factory):
    path = tmp_path_factory.mktemp("case") / "rec.h5"
    synthetic.recording(path, n=N, samples=80, rng=3)
    with h5py.File(path, "r+") as f:          # overlaps of real contacts: 0 to 1e-4 m
        ov = f["/record/contacts/overlap"]
        ov[...] = np.random.default_rng(0).uniform(0, 1e-4, ov.shape)
    return path


def _temps(path):
    with h5py.File(path) as f:
        return f["/periods/temperature"][()], f["/recorded_period/temperature"][()]


def test_conductances_are_the_laws_of_the_recorded_overlaps(rec, tmp_path):
    """Another conductivity, heat capacity, law and T(t0): the recorded
    period replayed with the DEM's scheme equals the table built from the
    raw rows with the law's conductances, replayed the same way."""
    case = ThermalCase(conductivity=40.0, specific_heat=500.0, law="kern", initial="layers:y:3")
    attrs = run(rec, tmp_path / "x.h5", Settings(periods=2, scheme="dem", case=case),
                progress=False)
    assert "recorded_period_max_error" not in attrs and "kern" in attrs["thermal_case"]
    r = read_recording(rec)
    with h5py.File(rec) as f:
        c = f["/record/contacts"]
        s, i, j, ov = (c[k][()] for k in ("sample", "i", "j", "overlap"))
    h = conductance(r.radius[i], r.radius[j], 40.0, 40.0, ov, "kern")
    T0 = initial_field("layers:y:3", r.x0, r.T0.max(), r.T0.min())
    C = r.mass * 500.0
    T1, _ = replay(T0, C, build_table(s, i, j, h, max_slots=1), r.sample_every * r.dt, "dem")
    T, recorded = _temps(tmp_path / "x.h5")
    np.testing.assert_allclose(recorded, T1, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(T[0], T1)                 # the extrapolation starts there
    np.testing.assert_allclose(T @ C, T1 @ C, rtol=1e-12)


def test_no_conductivity_keeps_every_temperature(rec, tmp_path):
    run(rec, tmp_path / "z.h5", Settings(periods=5, case=ThermalCase(conductivity=0.0)),
        progress=False)
    T, _ = _temps(tmp_path / "z.h5")
    np.testing.assert_array_equal(T, np.broadcast_to(read_recording(rec).T0, T.shape))


@pytest.mark.parametrize("name", ["exact", "paper", "dem"])
def test_hundred_times_the_explicit_limit_stays_bounded_and_conservative(rec, tmp_path, name):
    """H dt / C = 100 (re-conducted far beyond what the DEM could run):
    every scheme keeps sum C T to round-off and T within [Tmin, Tmax] of
    T(t0); the explicit ones say how often they could not step as asked."""
    r = read_recording(rec)
    h_unit = conductance(r.radius[:1], r.radius[:1], 1.0, 1.0, np.zeros(1))[0]   # W/K per W/(m K)
    k = 100 * r.heat_capacity.min() / (h_unit * r.sample_every * r.dt)
    case = ThermalCase(conductivity=float(k))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        attrs = run(rec, tmp_path / f"{name}.h5", Settings(periods=20, scheme=name, case=case,
                                                           max_duration=1), progress=False)
    T, _ = _temps(tmp_path / f"{name}.h5")
    E = T @ r.heat_capacity
    np.testing.assert_allclose(E, r.heat_capacity @ r.T0, rtol=1e-12)
    assert T.min() >= r.T0.min() - 1e-9 and T.max() <= r.T0.max() + 1e-9
    assert T[-1].std() < 0.5 * r.T0.std()
    if name == "exact":
        assert "unhonoured" not in attrs
    else:
        assert attrs["unhonoured"] > 0 and caught


def test_initial_fields():
    x = np.random.default_rng(2).uniform(-1, 1, (101, 3))
    T = initial_field("halves:x", x, 30.0, 10.0)
    assert set(T) == {30.0, 10.0} and x[T == 30, 0].max() < x[T == 10, 0].min()
    assert abs((T == 30).sum() - 50.5) <= 0.5
    T = initial_field("layers:z:3", x, 30.0, 10.0)
    order = np.argsort(x[:, 2])
    runs = np.flatnonzero(np.diff(T[order])) + 1
    assert len(runs) == 2 and np.all(np.abs(np.diff(np.r_[0, runs, 101]) - 101 / 3) <= 1)
    assert T[order][0] == 30.0 and T[order][-1] == 30.0
    for bad in ("halves:w", "layers:x:1", "halves:x:2", "stripes:x", "cold.txt"):
        with pytest.raises(ValueError, match="initial"):
            ThermalCase(initial=bad).check()


def test_initial_from_a_file(rec, tmp_path):
    T0 = np.linspace(1.0, 50.0, N)      # K, absolute
    np.save(tmp_path / "t0.npy", T0)
    run(rec, tmp_path / "f.h5", Settings(periods=1, case=ThermalCase(
        initial=str(tmp_path / "t0.npy"), conductivity=0.0)), progress=False)
    np.testing.assert_array_equal(_temps(tmp_path / "f.h5")[0][0], T0)
    np.save(tmp_path / "short.npy", T0[:-1])
    with pytest.raises(ValueError, match="expected 240 finite temperatures"):
        run(rec, tmp_path / "g.h5", Settings(case=ThermalCase(initial=str(tmp_path / "short.npy"))),
            progress=False)
    assert not (tmp_path / "g.h5").exists()


def test_refusals(rec, tmp_path, capsys):
    out = tmp_path / "x.h5"
    for args, match in ((["--conductivity", "-1"], "conductivity must be finite and >= 0"),
                        (["--specific-heat", "0"], "specific-heat must be finite and > 0"),
                        (["--conductivity", "nan"], "conductivity")):
        assert main(["run", str(rec), "-o", str(out), "--quiet", *args]) == 2
        assert match in capsys.readouterr().err and not out.exists()
    bare = tmp_path / "bare.h5"
    bare.write_bytes(rec.read_bytes())
    with h5py.File(bare, "r+") as f:
        del f["/record/contacts/overlap"]
    with pytest.raises(RecordingError, match="no /record/contacts/overlap"):
        run(bare, out, Settings(case=ThermalCase(conductivity=1.0)), progress=False)
    # the recording's own case is a plain extrapolation; another is refused by compare
    run(rec, out, Settings(periods=1, case=ThermalCase(conductivity=3.0)), progress=False)
    with pytest.raises(compare.CompareError, match="another thermal case"):
        read_extrapolation(out)
    assert read_extrapolation(out, own_case=False).attrs["complete"]


def test_sweep_is_one_run_per_case(rec, tmp_path):
    """extrapolate sweep: one file per combination, each what `run` writes
    for that case; the CSV's fall times ordered as conduction says (more
    conductive: faster)."""
    from extrapolate.analysis import sweep
    out = tmp_path / "sw"
    assert main(["sweep", str(rec), "-o", str(out), "--conductivity", "2000", "8000",
                 "--initial", "halves:x", "layers:y", "--periods", "30", "--workers", "2"]) == 0
    import csv
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert len(rows) == 4 and {r["file"] for r in rows} == {
        f"conductivity={k}_initial={i}.h5" for k in ("2000.0", "8000.0")
        for i in ("halves-x", "layers-y")}
    for init in ("halves:x", "layers:y"):
        slow, fast = (next(r for r in rows if r["conductivity"] == k and r["initial"] == init)
                      for k in ("2000.0", "8000.0"))
        assert float(fast["gap_t50_s"]) < float(slow["gap_t50_s"])
    case = ThermalCase(conductivity=8000.0, initial="layers:y")
    run(rec, tmp_path / "one.h5", Settings(periods=30, case=case), progress=False)
    np.testing.assert_array_equal(_temps(out / sweep.file_name(case))[0],
                                  _temps(tmp_path / "one.h5")[0])
    # the CSV's times are that run's, after t1, of the one gap and spread
    from extrapolate import observables
    from extrapolate.files.recording import read_recording
    from extrapolate.method.thermal_case import apply
    one = read_extrapolation(tmp_path / "one.h5", own_case=False, temperatures=True)
    r = next(r for r in rows if r["file"] == sweep.file_name(case))
    mine = apply(read_recording(rec, rows=False), case)
    hot, C = observables.hot_labels(mine.T0), mine.heat_capacity
    t = one.time - one.time[0]
    assert float(r["gap_t50_s"]) == pytest.approx(observables.fall_times(
        t, observables.gap(one.temperature, hot), (0.5,))[0.5], rel=1e-12)
    spread_t50 = observables.fall_times(t, observables.spread(one.temperature, C), (0.5,))[0.5]
    assert float(r["spread_t50_s"]) == pytest.approx(spread_t50, rel=1e-12, nan_ok=True)


def test_sweep_on_a_dask_cluster_is_the_sweep_on_processes(rec, tmp_path):
    """--scheduler: the cases computed on a Dask cluster (a LocalCluster of
    two worker processes here, reached by its tcp address) give the files
    and CSV rows of the process pool, to the bit."""
    distributed = pytest.importorskip("distributed")
    from extrapolate.analysis import sweep
    cases = sweep.cases(conductivity=(2000.0, 8000.0))
    local = sweep.sweep(rec, tmp_path / "pool", Settings(periods=10), cases, workers=2,
                        progress=None)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://")
        assert main(["sweep", str(rec), "-o", str(tmp_path / "dask"), "--conductivity", "2000",
                     "8000", "--periods", "10", "--scheduler", cluster.scheduler_address]) == 0
    import csv
    rows = list(csv.DictReader(open(tmp_path / "dask" / "sweep.csv")))
    assert [r["file"] for r in rows] == [r["file"] for r in local]
    for r, ref in zip(rows, local):
        assert float(r["gap_t50_s"]) == ref["gap_t50_s"]
        np.testing.assert_array_equal(_temps(tmp_path / "dask" / r["file"])[0],
                                      _temps(tmp_path / "pool" / r["file"])[0])


def test_sweep_refuses_an_unreachable_scheduler(rec, tmp_path):
    """A scheduler that is not there: a clear error, and no CSV written."""
    dask = pytest.importorskip("dask")
    pytest.importorskip("distributed")
    from extrapolate.analysis import sweep
    with dask.config.set({"distributed.comm.timeouts.connect": "1s"}), \
            pytest.raises(OSError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        sweep.sweep(rec, tmp_path / "x", Settings(periods=1), sweep.cases(conductivity=(1.0,)),
                    progress=None, scheduler="tcp://127.0.0.1:9")
    assert not (tmp_path / "x" / "sweep.csv").exists()


def test_sweep_that_would_fill_the_disk_refused_before_any_run(rec, tmp_path, monkeypatch):
    """Three cases whose stored boundaries fit the disk one at a time but
    not together: refused before the first, nothing written."""
    import shutil
    from extrapolate.analysis import sweep
    from extrapolate.errors import SettingError
    one = 31 * read_recording(rec, rows=False).n * 32          # 30 periods: 31 boundaries
    monkeypatch.setattr(shutil, "disk_usage",
                        lambda path: shutil._ntuple_diskusage(10 * one, 8 * one, 2 * one))
    with pytest.raises(SettingError, match="3 x 31 stored period boundaries"):
        sweep.sweep(rec, tmp_path / "sw", Settings(periods=30),
                    sweep.cases(conductivity=(1.0, 2.0, 3.0)), progress=None)
    assert os.listdir(tmp_path / "sw") == []
    rows = sweep.sweep(rec, tmp_path / "sw", Settings(periods=30),
                       sweep.cases(conductivity=(1.0, 2.0)), progress=None)
    assert len(rows) == 2


def test_two_spheres_by_the_paper_law_follow_the_two_body_solution():
    """Two spheres held at one overlap for S samples: the exact scheme
    replays the paper law's conductance H as the two-body solution, the
    difference falling as exp(-H t (1/C1 + 1/C2)), and the DEM's explicit
    scheme as (1 - dt H (1/C1 + 1/C2))^S; heat conserved."""
    r, k, overlap, S, dt = np.array([0.005, 0.004]), np.array([20.0, 50.0]), 2e-5, 400, 1e-4
    H = float(conductance(r[0], r[1], k[0], k[1], overlap, "paper"))
    assert H == pytest.approx(4 * 20 * 50 / 70 * np.sqrt(
        np.pi * (r[0] ** 2 - ((r.sum() - overlap) ** 2 + r[0] ** 2 - r[1] ** 2) ** 2
                 / (4 * (r.sum() - overlap) ** 2))), rel=1e-12)
    C, T0 = np.array([1.1, 0.6]), np.array([330.0, 290.0])
    rows = np.arange(S), np.zeros(S, np.int64), np.ones(S, np.int64), np.full(S, H)
    rate = H * (1 / C[0] + 1 / C[1])
    for scheme, fall in (("exact", np.exp(-rate * S * dt)), ("dem", (1 - dt * rate) ** S)):
        T, _ = replay(T0, C, build_table(*rows, max_slots=None if scheme == "exact" else 1),
                      dt, scheme)
        assert (T[0] - T[1]) / (T0[0] - T0[1]) == pytest.approx(fall, rel=1e-9)
        assert T @ C == pytest.approx(T0 @ C, rel=1e-14)


def test_the_paper_law_and_the_stiffness_correction_from_the_overlaps(rec, tmp_path):
    """run --law paper --young E: the recorded period replayed with the
    DEM's scheme is the table built from the raw rows with the paper law's
    conductances of the overlaps times (E*_dem / E*)^(2/3), replayed the
    same way; the stiffer material conducts less, as its overlaps' lens
    (the square root of its area) does."""
    import json
    from extrapolate.method.conductance import stiffness_factor
    stiff = tmp_path / "scened.h5"
    import shutil
    shutil.copy(rec, stiff)
    with h5py.File(stiff, "r+") as f:
        f.attrs["scene"] = json.dumps({"particles": {"young": 1e7, "poisson": 0.3}})
    r = read_recording(stiff)
    with h5py.File(stiff) as f:
        c = f["/record/contacts"]
        s, i, j, ov = (c[k][()] for k in ("sample", "i", "j", "overlap"))
    out = {}
    for young in (None, 1e8, 1e10):
        case = ThermalCase(law="paper", young=young)
        run(stiff, tmp_path / f"{young}.h5", Settings(periods=2, scheme="dem", case=case),
            progress=False)
        factor = 1.0 if young is None else stiffness_factor(1e7, 0.3, young, 0.3)
        h = conductance(r.radius[i], r.radius[j], r.conductivity[i], r.conductivity[j],
                        ov * factor, "paper")
        T1, _ = replay(r.T0, r.heat_capacity, build_table(s, i, j, h, max_slots=1),
                       r.sample_every * r.dt, "dem")
        _, recorded = _temps(tmp_path / f"{young}.h5")
        np.testing.assert_allclose(recorded, T1, rtol=0, atol=1e-12)
        out[young] = recorded.std()
    assert out[None] < out[1e8] < out[1e10]           # less conducted: more spread left
    assert stiffness_factor(1e7, 0.3, 1e10, 0.3) == pytest.approx(1e-2, rel=1e-12)


def test_the_stiffness_correction_refuses_what_it_cannot_correct(rec, tmp_path, capsys):
    """--young with the yade law (no area), without a scene naming the DEM's
    modulus, a modulus that is no modulus, --poisson alone: one line each,
    nothing written."""
    out = str(tmp_path / "x.h5")
    for args, said in ((["--law", "yade", "--young", "1e9"], "does not depend on it"),
                       (["--law", "paper", "--young", "1e9"], "particles.young"),
                       (["--law", "paper", "--young", "0"], "--young must be"),
                       (["--law", "paper", "--young", "nan"], "--young must be"),
                       (["--law", "paper", "--poisson", "0.2"], "with --young"),
                       (["--law", "paper", "--young", "1e9", "--poisson", "0.7"],
                        "--poisson must be")):
        assert main(["run", str(rec), "-o", out, "--quiet", *args]) == 2, args
        assert said in capsys.readouterr().err, args
        assert not os.path.exists(out)


def test_run_of_another_law_prints_its_heating_times_and_why_no_interval(rec, tmp_path, capsys):
    """run --law paper: the heating times of the case, after t1, and in place of
    the interval why there is none (it is the DEM's own thermal case's)."""
    import json
    assert main(["run", str(rec), "-o", str(tmp_path / "p.h5"), "--quiet", "--law", "paper",
                 "--periods", "40"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "own thermal case" in out["interval_relative"]
    assert set(out["heating_times_after_t1"]) == {f"{n} {f}%" for n in ("gap", "std")
                                                  for f in (50, 25, 10)}
    assert all("+-" not in v for v in out["heating_times_after_t1"].values())
