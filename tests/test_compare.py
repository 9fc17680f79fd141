"""Comparison with the full DEM: Eq. 9 cell errors, Eq. 10, group means,
timing table, ParaView files."""
import dataclasses
import json
import xml.etree.ElementTree as ET

import h5py
import numpy as np
import pytest

from extrapolate.files.inputs import open_inputs
from extrapolate.files.recording import root_attributes
from extrapolate.errors import SettingError

from extrapolate.analysis import compare, timing
from extrapolate.files import vtk
from extrapolate.cli import main
from extrapolate.files.recording_writer import RecordingWriter

N, P, TAU = 400, 4, 0.5


def _reference(path, rng=0, radius=None):
    """A recording with P + 1 reference boundaries: particles in a slab,
    hot on the left, temperatures relaxing towards 20 K at a rate that
    differs per particle (so cell means and exchanges are not trivial);
    radius (N,) m (default 5 mm each)."""
    rng = np.random.default_rng(rng)
    x = rng.uniform(0, 0.1, (P + 1, N, 3))
    T0 = np.where(x[0, :, 0] < 0.05, 30.0, 10.0)
    rate = rng.uniform(0.1, 0.5, N)
    T = 20 + (T0 - 20) * np.exp(-rate * np.arange(P + 1)[:, None])
    C = np.full(N, 1.1)
    radius = np.full(N, 0.005) if radius is None else radius
    w = RecordingWriter(path, {"radius": radius, "mass": C / 840,
                               "heat_capacity": C, "conductivity": np.full(N, 2.0)},
                        {"dt": 1e-4, "t0": 1.0, "t1": 1.0 + TAU, "sample_every": int(TAU / 1e-4)},
                        x[0], T0, reference=True)
    w.add_samples(np.array([1.0]), np.array([0]), np.array([0]), np.array([1]),
                  np.array([0.1]), np.array([0.0]))
    w.set_t1(x[0], T[0])
    for k in range(P + 1):
        w.add_reference(1.0 + TAU * (k + 1), x[k], T[k])
    w.close(seconds_until_t0=100.0, seconds_record=30.0,
            seconds_reference_periods=np.array([20.0, 24.0, 22.0]))
    return x, T, T0 > 20, C


def _other(path, x, T, times=None):
    """An extrapolation-like file holding /periods, complete and made from
    the recording rec.h5 beside it."""
    with h5py.File(path.parent / "rec.h5", "r") as f:
        rid = f.attrs["recording_id"]
    with h5py.File(path, "w") as f:
        f.attrs.update(complete=True, recording_id=rid)
        f["periods/time"] = 1.0 + TAU * (np.arange(len(T)) + 1) if times is None else times
        f["periods/temperature"] = T
        f["periods/position"] = x
        f["particles/radius"] = np.full(T.shape[1], 0.005)
        f.attrs.update(seconds_pairing=2.0, seconds_table=3.0, seconds_per_period=0.01)


@pytest.fixture
def ref(tmp_path):
    path = tmp_path / "rec.h5"
    return path, _reference(path)


def test_identical_fields_have_no_error(ref, tmp_path):
    path, (x, T, hot, C) = ref
    _other(tmp_path / "same.h5", x, T)
    r = compare.compare(open_inputs(path, {"e": tmp_path / "same.h5"}), cells=20)
    for row in r.boundaries:
        assert row["e"]["eps_abs"] == 0.0
        assert row["e"]["energy_drift"] == row["full_dem"]["energy_drift"]
        assert row["e"].get("exchange_error", 0.0) == 0.0
        assert row["gap"] == pytest.approx(abs(T[row["k"], hot].mean() - T[row["k"], ~hot].mean()))
    assert r.particles_per_cell["mean"] == pytest.approx(N / 20)


def test_chaos_free_observables(ref, tmp_path):
    """Identical fields: the same spread, mixing index and fall times as the
    DEM; a uniform offset leaves std(T) alone; relabelled particles (each
    with its temperature) keep spread but not the mixing of the labels."""
    path, (x, T, hot, C) = ref
    _other(tmp_path / "same.h5", x, T)
    r = compare.compare(open_inputs(path, {"e": tmp_path / "same.h5"}), cells=20)
    assert r.fall_times["e"] == r.fall_times["full_dem"]
    assert r.fall_times["full_dem"]["spread"]["0.75"] is not None
    # the results object reads what its JSON holds, and is read back from it whole
    t = r.fall_time("full_dem", "spread", 0.75)
    assert t == r.fall_times["full_dem"]["spread"]["0.75"] and t > 0
    assert compare.Comparison.from_json(json.loads(json.dumps(r.as_json()))) == r
    for row in r.boundaries:
        assert row["e"]["spread"] == row["full_dem"]["spread"] == pytest.approx(T[row["k"]].std())
        assert row["e"]["lacey"] == row["full_dem"]["lacey"]
    _other(tmp_path / "off.h5", x, T + 5.0)
    for row in compare.compare(open_inputs(path, {"e": tmp_path / "off.h5"}), cells=20).boundaries:
        assert row["e"]["spread"] == pytest.approx(row["full_dem"]["spread"], rel=1e-12)
    # hot particles moved to the left half, cold ones to the right: segregated
    order = np.argsort(x[:, :, 0], axis=1)
    ranks = np.argsort(np.argsort(~hot, kind="stable"), kind="stable")
    seg = np.take_along_axis(x, order[:, ranks, None], axis=1)
    _other(tmp_path / "seg.h5", seg, T)
    for row in compare.compare(open_inputs(path, {"e": tmp_path / "seg.h5"}), cells=20).boundaries[1:]:
        assert row["full_dem"]["lacey"] > 0.7                 # the DEM's beds are mixed
        assert row["e"]["lacey"] < 0.4
        assert row["e"]["spread"] == pytest.approx(row["full_dem"]["spread"], rel=1e-12)


def test_uniform_offset_gives_its_size_and_exchange(ref, tmp_path):
    path, (x, T, hot, C) = ref
    c = 0.25 * np.arange(P + 1)[:, None]       # K, grows by 0.25 K per period
    _other(tmp_path / "off.h5", x, T + c)
    r = compare.compare(open_inputs(path, {"e": tmp_path / "off.h5"}), cells=20)
    for row in r.boundaries:
        k, e = row["k"], row["e"]
        assert e["eps_abs"] == pytest.approx(0.25 * k, abs=1e-12)
        assert e["eps_rel"] == pytest.approx(0.25 * k / row["gap"], rel=1e-12)
        assert e["group_error"] == pytest.approx(0.25 * k / row["gap"], rel=1e-9)
        if k:
            # hot particles cool, cold ones warm: |dT + 0.25| differs by sign
            d = T[k] - T[k - 1]
            dem, other = C @ np.abs(d), C @ np.abs(d + 0.25)
            assert e["exchange_error"] == pytest.approx((dem - other) / dem, rel=1e-12)


def test_relabelled_particles_leave_cell_means_alone(ref, tmp_path):
    """Fields, not particles: exchanging which particle sits where (with its
    temperature) changes group means but not one cell mean."""
    path, (x, T, hot, C) = ref
    perm = np.random.default_rng(5).permutation(N)
    _other(tmp_path / "perm.h5", x[:, perm], T[:, perm])
    r = compare.compare(open_inputs(path, {"e": tmp_path / "perm.h5"}), cells=20)
    for row in r.boundaries[1:]:
        assert row["e"]["eps_abs"] < 1e-12
        assert abs(row["e"]["hot"] - row["full_dem"]["hot"]) > 0.1


def test_seeded_cells_repeat_and_bad_cells_refused(ref, tmp_path):
    path, (x, T, hot, C) = ref
    noisy = T + np.random.default_rng(1).normal(0, 0.3, T.shape)
    _other(tmp_path / "n.h5", x, noisy)
    a = compare.compare(open_inputs(path, {"e": tmp_path / "n.h5"}), cells=20, seed=3)
    b = compare.compare(open_inputs(path, {"e": tmp_path / "n.h5"}), cells=20, seed=3)
    c = compare.compare(open_inputs(path, {"e": tmp_path / "n.h5"}), cells=20, seed=4)
    ea = [r["e"]["eps_abs"] for r in a.boundaries]
    assert ea == [r["e"]["eps_abs"] for r in b.boundaries]
    assert ea != [r["e"]["eps_abs"] for r in c.boundaries]
    with pytest.raises(SettingError, match="cells must be between 1 and the number"):
        compare.compare(open_inputs(path, {"e": tmp_path / "n.h5"}), cells=N + 1)


def test_only_common_boundaries_compared(ref, tmp_path):
    path, (x, T, hot, C) = ref
    Tf = T[::2] * 1.01
    _other(tmp_path / "few.h5", x[::2], Tf, times=1.0 + TAU * (np.arange(0, P + 1, 2) + 1))
    r = compare.compare(open_inputs(path, {"e": tmp_path / "few.h5"}), cells=10)
    have = [row["k"] for row in r.boundaries if "e" in row]
    assert have == list(range(0, P + 1, 2))
    # Eq. 10 over each of its own intervals (two periods), against the DEM's
    # exchange over the same interval
    rows = [row for row in r.boundaries if "e" in row]
    assert "exchange_error" not in rows[0]["e"]
    for m, row in enumerate(rows[1:], 1):
        k = row["k"]
        dem = compare.exchanged(T[k - 2], T[k], C)
        assert np.isclose(row["e"]["exchange_error"],
                          (dem - compare.exchanged(Tf[m - 1], Tf[m], C)) / dem, rtol=1e-12)


def test_timing_table_adds_up(ref, tmp_path):
    path, (x, T, hot, C) = ref
    _other(tmp_path / "e.h5", x, T)
    t = timing.table(root_attributes(path), root_attributes(tmp_path / "e.h5"), periods=100)
    assert t.full_dem["one_period"] == 22.0                     # median of 20, 24, 22
    assert t.full_dem["total"] == pytest.approx(100 + 22 + 100 * 22)
    assert t.extrapolated["total"] == pytest.approx(100 + 30 + 2 + 3 + 100 * 0.01)
    assert t.gain_per_period == pytest.approx(2200)


def test_cli_report_and_errors(ref, tmp_path, capsys):
    path, (x, T, hot, C) = ref
    _other(tmp_path / "e.h5", x, T + 0.1)
    out = tmp_path / "report.json"
    assert main(["compare", str(path), str(tmp_path / "e.h5"), "--cells", "20",
                 "--report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "eps_rel" in text and "gain" in text
    r = json.loads(out.read_text())
    assert r["boundaries"][1]["extrapolated"]["eps_abs"] == pytest.approx(0.1)
    with h5py.File(tmp_path / "bare.h5", "w") as f:
        f["x"] = 1
    assert main(["compare", str(path), str(tmp_path / "bare.h5")]) == 2
    assert "neither /periods" in capsys.readouterr().err


def test_a_missing_timing_is_one_warning_line(ref, tmp_path, capsys):
    # the data contract makes the timings optional: compare answers, and
    # says in one line (not Python's file:line and source) what it left out
    path, (x, T, hot, C) = ref
    _other(tmp_path / "e.h5", x, T + 0.1)
    with h5py.File(tmp_path / "e.h5", "r+") as f:
        for k in [k for k in f.attrs if k.startswith("seconds")]:
            del f.attrs[k]
    assert main(["compare", str(path), str(tmp_path / "e.h5"), "--cells", "20",
                 "--report", str(tmp_path / "r.json")]) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("warning: no timing table: ")
    assert "seconds_pairing" in err[0]
    assert json.loads((tmp_path / "r.json").read_text())["timing"] is None
    # the library warns (a caller may filter it), it does not print
    with pytest.warns(UserWarning, match="no timing table"):
        assert compare.report(open_inputs(path, [tmp_path / "e.h5"]), cells=20).timing is None
    assert capsys.readouterr().err == ""


def test_vtk_files_hold_the_boundaries(ref, tmp_path):
    path, (x, T, hot, C) = ref
    pvd = vtk.export(path, tmp_path / "vtk", "dem")
    entries = ET.parse(pvd).getroot().find("Collection").findall("DataSet")
    assert len(entries) == P + 1
    times = [float(e.get("timestep")) for e in entries]
    assert times == pytest.approx(1.0 + TAU * (np.arange(P + 1) + 1))
    piece = ET.parse(tmp_path / "vtk" / entries[2].get("file")).getroot().find("PolyData/Piece")
    arrays = {a.get("Name"): np.array(a.text.split(), float) for a in piece.iter("DataArray")}
    np.testing.assert_allclose(arrays["position"].reshape(-1, 3), x[2], rtol=1e-8)
    np.testing.assert_allclose(arrays["temperature"], T[2], rtol=1e-8)
    np.testing.assert_array_equal(arrays["radius"], 0.005)
    assert int(piece.get("NumberOfPoints")) == N


def _fake_report(values, times):
    """A compare report with one boundary k = 1 whose gap, spread and lacey
    per label are `values[label]`, and fall times `times[label]` (s)."""
    b = {"k": 1, "time": 1.0, "gap": values["full_dem"]}
    for label, v in values.items():
        b[label] = {"hot": 20.0 + v / 2, "cold": 20.0 - v / 2, "spread": v, "lacey": v,
                    "eps_rel": v}
    ft = {label: {name: {"0.5": t, "0.25": 2 * t} for name in ("gap", "spread")}
          for label, t in times.items()}
    return compare.Comparison("", {k: "" for k in values if k != "full_dem"}, 1, 1, 0, 1.0, {},
                              1.0, 1.0, 0.0, ft, {}, [b])


def test_envelope_of_the_twins():
    vals = {"full_dem": 10.0, "twin1": 9.0, "twin2": 11.0, "twin3": 10.5}
    times = {"full_dem": 100.0, "twin1": 99.9, "twin2": 100.1, "twin3": 100.05}
    inside = compare.envelope(_fake_report({**vals, "extrapolated": 10.8},
                                           {**times, "extrapolated": 101.0}))
    b = inside["boundaries"][0]
    sd = np.std([-1.0, 1.0, 0.5], ddof=1)
    for name in ("gap", "spread", "lacey"):
        assert b[name]["inside"] and (b[name]["lo"], b[name]["hi"]) == (9.0, 11.0)
        assert b[name]["spreads"] == pytest.approx(0.8 / sd)
    assert not b["eps_rel"]["at_or_below"]                  # 10.8 > median 10.5
    t = inside["fall_times"]["gap 0.5"]
    # 101 s is outside 99.9-100.1 s, which is narrower than 2 % of 100 s; 1 % off the DEM
    assert t["inside"] is False and t["within_tolerance_of_dem"] is True
    ens = [100.0, 99.9, 100.1, 100.05]                     # the DEM and its twins
    assert t["ensemble_mean"] == pytest.approx(np.mean(ens))
    assert t["bias_in_sd"] == pytest.approx((101.0 - np.mean(ens)) / np.std(ens, ddof=1))
    outside = compare.envelope(_fake_report({**vals, "extrapolated": 8.0},
                                            {**times, "extrapolated": 100.0}))
    b = outside["boundaries"][0]
    assert not b["gap"]["inside"] and b["eps_rel"]["at_or_below"]
    assert outside["fall_times"]["spread 0.25"]["inside"]
    assert compare.envelope(_fake_report({"full_dem": 1.0, "extrapolated": 1.0},
                                         {"full_dem": 1.0, "extrapolated": 1.0})) is None


def test_eps_rel_by_cell_count_is_each_counts_own_report(ref, tmp_path):
    path, (x, T, hot, C) = ref
    noisy = T + np.random.default_rng(2).normal(0, 0.3, T.shape)
    _other(tmp_path / "n.h5", x, noisy)
    r = compare.compare(open_inputs(path, {"e": tmp_path / "n.h5"}), cells=20, cell_counts=(5, 20))
    for c in (5, 20):
        alone = compare.compare(open_inputs(path, {"e": tmp_path / "n.h5"}), cells=c)
        mean = np.mean([b["e"]["eps_rel"] for b in alone.boundaries if b["k"] > 0])
        assert r.eps_rel_by_cells[str(c)] == {"e": pytest.approx(mean, rel=1e-12)}
    fake = _fake_report({"full_dem": 1.0, "twin1": 1.0, "twin2": 1.0, "extrapolated": 1.0},
                        {"full_dem": 1.0, "twin1": 1.0, "twin2": 1.0, "extrapolated": 1.0})
    fake.eps_rel_by_cells = {"5": {"extrapolated": 0.2, "twin1": 0.1, "twin2": 0.3},
                                "10": {"extrapolated": 0.4, "twin1": 0.1, "twin2": 0.3}}
    by = compare.envelope(fake)["eps_rel_by_cells"]
    assert by["5"]["at_or_below"] and by["5"]["twins_median"] == pytest.approx(0.2)
    assert not by["10"]["at_or_below"]


def test_a_twin_must_be_another_dem_run(ref, tmp_path, capsys):
    """--twin the recording itself (or a copy: the same recording_id) or an
    extrapolation is refused, by compare, heating's loader and the study:
    either would pass for the DEM's own spread and make it zero or
    circular.  A second run of the scene is accepted."""
    import shutil
    from extrapolate.cli import main
    path, (x, T, hot, C) = ref
    copy = tmp_path / "copy.h5"
    shutil.copy(path, copy)
    _other(tmp_path / "ext.h5", x, T)
    other = tmp_path / "other.h5"
    _reference(other, rng=1)
    for twin, said in ((path, "itself"), (copy, "itself"), (tmp_path / "ext.h5",
                                                           "an extrapolation, not a twin")):
        with pytest.raises(compare.CompareError, match=said):
            open_inputs(path, [tmp_path / "ext.h5"], [twin])
        assert main(["study", str(path), "--twin", str(twin), "--csv",
                     str(tmp_path / "s.csv")]) == 2
        assert said in capsys.readouterr().err
    r = compare.compare(open_inputs(path, [tmp_path / "ext.h5"], [other]), cells=20)
    assert "twin" in r.boundaries[1]
    assert not (tmp_path / "s.csv").exists()


def test_a_twin_of_another_scene_is_refused(ref, tmp_path):
    """Where both recordings name their scene (drum.py's JSON), a twin may
    differ by its perturbation and length only."""
    import json
    path, (x, T, hot, C) = ref
    _other(tmp_path / "ext.h5", x, T)
    other = tmp_path / "other.h5"
    _reference(other, rng=1)
    scene = {"scene": {"name": "s", "seed": 1}, "particles": {"conductivity": 2.0},
             "time": {"perturbation": 0.0, "twin": 0, "reference_periods": 4, "dt": 1e-4},
             "derived": {"tau": 0.5}}
    twin = dict(scene, time=dict(scene["time"], perturbation=1e-7, twin=1, reference_periods=6),
                derived={"tau": 0.25})
    for p, s in ((path, scene), (other, twin)):
        with h5py.File(p, "r+") as f:
            f.attrs["scene"] = json.dumps(s)
    assert "twin" in compare.compare(open_inputs(path, [tmp_path / "ext.h5"], [other]),
                                     cells=20).boundaries[1]
    with h5py.File(other, "r+") as f:
        f.attrs["scene"] = json.dumps(dict(twin, particles={"conductivity": 3.0}))
    with pytest.raises(compare.CompareError,
                       match=r"another scene .*particles.conductivity = 3.0, not 2.0"):
        open_inputs(path, [tmp_path / "ext.h5"], [other])


def test_size_classes_are_compared_by_class(tmp_path):
    """A two-size bed: per class mean temperatures and segregation, the same
    for an identical field, and the class gap and segregation found where
    the small particles are moved into the core; a one-size bed has none
    of these keys; the envelope judges them against twins."""
    radius = np.where(np.arange(N) % 2, 0.004, 0.005)
    path = tmp_path / "rec.h5"
    x, T, hot, C = _reference(path, radius=radius)
    small = radius == 0.004
    _other(tmp_path / "same.h5", x, T)
    core = x.copy()
    centre = x[:, :, :2].mean(axis=1, keepdims=True)
    core[:, small, :2] = centre + 0.2 * (x[:, small, :2] - centre)    # small ones in the core
    hotter = T + np.where(small, 3.0, 0.0)                              # and 3 K hotter
    _other(tmp_path / "core.h5", core, hotter)
    r = compare.compare(open_inputs(path, {"e": tmp_path / "same.h5", "c": tmp_path / "core.h5"}), cells=20)
    for row in r.boundaries[1:]:
        k = row["k"]
        dem = row["full_dem"]
        assert row["e"]["class_means"] == dem["class_means"] == pytest.approx(
            [T[k, small].mean(), T[k, ~small].mean()])
        assert row["e"]["segregation"] == dem["segregation"]
        assert row["c"]["class_means"][0] == pytest.approx(dem["class_means"][0] + 3.0)
        assert row["c"]["class_gap"] == pytest.approx(abs(row["c"]["class_means"][0]
                                                          - row["c"]["class_means"][1]))
        assert row["c"]["segregation"][0] < 0.5 < 0.9 < dem["segregation"][0]
    one = compare.compare(open_inputs(tmp_path / "rec.h5", {"e": tmp_path / "same.h5"}), cells=20)
    assert "class_means" in one.boundaries[1]["full_dem"]
    plain = tmp_path / "plain"
    plain.mkdir()
    _reference(plain / "rec.h5")
    _other(plain / "same.h5", x, T)
    assert "class_means" not in compare.compare(open_inputs(plain / "rec.h5", {"e": plain / "same.h5"}),
                                                cells=20).boundaries[1]["full_dem"]
    # twins: the envelope judges the class gap and the small class's segregation too
    ft = r.fall_times
    env = compare.envelope(dataclasses.replace(r, others=["twin1", "extrapolated"], boundaries=[
        {**b, "twin1": b["e"], "extrapolated": b["c"]} for b in r.boundaries],
        fall_times={"full_dem": ft["full_dem"], "twin1": ft["e"], "extrapolated": ft["c"]}))
    assert {"class_gap", "segregation"} <= set(env["boundaries"][1])
    assert not env["boundaries"][1]["segregation"]["inside"]
