"""The trust checks: exact where the answer is known (a rigid bed whose
reference is its own table replayed), and a known bias found."""
import json

import h5py
import numpy as np
import pytest

from conftest import answer_of
from extrapolate.files.inputs import open_inputs
from extrapolate.analysis import cross_validation, estimators, jackknife, trust, verdicts
from extrapolate.cli import main
from extrapolate.method.collisions import build_table, max_slots_for
from extrapolate.files.recording import read_recording
from extrapolate.files.recording_writer import RecordingWriter
from extrapolate.method.replay import replay

N, S, DT = 64, 30, 1e-3
#: conductances that change from one recorded period to the next (an interval to measure)
CHANGING = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])


def rigid(path, reference_factor=1.0, recorded=1, P=8, spreads=None, factors=None,
          dem_factor=1.0):
    """A bed that does not move (the pairing is the identity): every
    neighbour pair touches at every sample; the reference periods are its
    own table replayed again and again, with the conductances times
    `reference_factor` (1: the flow after t1 is the recorded one); or, with
    `spreads` (P factors), T(t1)'s deviations from its mean scaled by their
    running product, so that period k's decay is 2 log spreads[k].
    factors: (recorded,) the conductances of each recorded period times
    these (default all 1).  dem_factor: the DEM's temperatures at the
    recorded boundaries conducted with the recorded conductances times it
    (1: by the recorded ones)."""
    factors = np.ones(recorded) if factors is None else np.asarray(factors, float)
    g = np.arange(4) * 0.0101
    x = np.array([(a, b, c) for a in g for b in g for c in g], float)
    assert len(x) == N
    d = np.linalg.norm(x[:, None] - x[None], axis=2)
    i, j = np.nonzero(np.triu(d < 0.0102, 1))
    C = np.full(N, 0.5)
    T0 = np.where(x[:, 0] < 0.015, 30.0, 10.0)
    samples = S * recorded
    sample = np.repeat(np.arange(samples), len(i))
    ii, jj = np.tile(i, samples), np.tile(j, samples)
    h = 0.2 * factors[sample // S]

    def table(factor, s, first=0):
        keep = (sample >= first) & (sample < s)
        return build_table(sample[keep] - first, ii[keep], jj[keep], factor * h[keep],
                           max_slots=max_slots_for(10, 1))

    T1 = replay(T0, C, table(dem_factor, samples), DT, "exact")[0]
    w = RecordingWriter(path, {"radius": np.full(N, 0.005), "mass": C / 840,
                               "heat_capacity": C, "conductivity": np.full(N, 2.0)},
                        {"dt": DT, "t0": 1.0, "t1": 1.0 + samples * DT, "sample_every": 1,
                         "recorded_periods": recorded}, x, T0, reference=True)
    w.add_samples(1.0 + np.arange(samples) * DT, sample, ii, jj, h, np.zeros(len(h)))
    T = T0
    for r in range(1, recorded):
        T = replay(T, C, table(dem_factor, r * S, (r - 1) * S), DT, "exact")[0]
        w.add_boundary(1.0 + r * S * DT, x, T)
    w.set_t1(x, T1)
    T, one = T1, table(reference_factor / factors[0], S)
    mean = C @ T1 / C.sum()
    for k in range(P + 1):
        w.add_reference(1.0 + (samples + k * S) * DT, x, T)
        T = (replay(T, C, one, DT, "exact")[0] if spreads is None else
             mean + (T - mean) * spreads[min(k, P - 1)])
    w.close()


def test_a_bed_that_repeats_its_period_has_no_bias(tmp_path):
    """Rigid bed, reference = the recorded table replayed: no bias, to
    round-off, with one recorded period or two."""
    for R in (1, 2):
        rigid(tmp_path / f"rec{R}.h5", recorded=R)
        b = trust.check(tmp_path / f"rec{R}.h5").reference
        assert abs(b.bias) < 1e-12 and b.error < 1e-12 and b.verdict() == "consistent"
        assert b.count == 8


@pytest.mark.parametrize("factor,said", [(0.5, "faster"), (2.0, "slower")])
def test_a_flow_that_conducts_otherwise_is_found(tmp_path, factor, said):
    """The flow after t1 conducting half (twice) as much as the recorded
    periods: the check finds the recorded periods faster (slower), with
    the decays' ratio close to 1 / factor."""
    rigid(tmp_path / "rec.h5", reference_factor=factor)
    b = trust.check(tmp_path / "rec.h5").reference
    assert b.verdict() == said
    assert b.replayed / b.own == pytest.approx(1 / factor, rel=0.1)


def test_the_command_prints_its_verdict(tmp_path, capsys):
    rigid(tmp_path / "rec.h5", reference_factor=0.5)
    assert main(["check", str(tmp_path / "rec.h5")]) == 0
    assert "conduct faster than the flow after them" in capsys.readouterr().out
    rigid(tmp_path / "short.h5", P=3)
    assert main(["check", str(tmp_path / "short.h5")]) == 2
    assert "1 recorded and 3 reference periods: the check needs at least 4 recorded periods" \
        in capsys.readouterr().err


def test_sampling_error_of_independent_periods():
    """Periods that decay independently (normal, sd 0.02 about -0.2): R
    of them sample the mean decay to 0.02 / 0.2 / sqrt(R), whatever the
    batch."""
    own = np.random.default_rng(1).normal(-0.2, 0.02, 200_000)
    for batch in (1, 5):
        assert estimators.sampling_error(own, 8, batch) == pytest.approx(0.1 / np.sqrt(8), rel=0.02)


def test_sampling_error_counts_the_correlation_between_periods():
    """Decays correlated from period to period (AR(1), phi = 0.6): the
    mean of R periods has the long-run standard deviation sigma / (1 -
    phi) / sqrt(R), which long batches find; one-period batches see only
    the marginal one, smaller by sqrt((1 - phi) / (1 + phi))."""
    phi, sigma, n = 0.6, 0.01, 400_000
    e = np.random.default_rng(2).normal(0.0, sigma, n)
    d = np.empty(n)
    d[0] = 0.0
    for k in range(1, n):
        d[k] = phi * d[k - 1] + e[k]
    own = -0.2 + d
    long_run = sigma / (1 - phi) / 0.2 / np.sqrt(8)
    assert estimators.sampling_error(own, 8, batch=400) == pytest.approx(long_run, rel=0.05)
    assert estimators.sampling_error(own, 8, batch=1) == pytest.approx(
        long_run * np.sqrt((1 - phi) / (1 + phi)), rel=0.03)
    assert estimators.sampling_error(own[:9], 8) is None      # fewer than two batches of 5


def test_the_check_finds_the_sampling_error_of_the_reference(tmp_path):
    """Reference periods whose decays are known: all alike, no sampling
    error (within 3 % with the periods recorded); alternating in batches
    of five between two values, the batch means' spread over the mean
    decay, over sqrt(R); with fewer than ten, none."""
    rigid(tmp_path / "even.h5", P=20, spreads=np.full(20, 0.9))
    out = trust.check(tmp_path / "even.h5")
    assert out.sampling == pytest.approx(0, abs=1e-12) and "within 3%" in out.verdict
    d = np.repeat([0.1, 0.3, 0.1, 0.3], 5)                  # decays 2 log(spread) per period
    rigid(tmp_path / "batches.h5", P=20, spreads=np.exp(-d / 2))
    out = trust.check(tmp_path / "batches.h5")
    expected = np.std([0.1, 0.3, 0.1, 0.3], ddof=1) * np.sqrt(5) / 0.2 / np.sqrt(1)
    assert out.sampling == pytest.approx(expected, rel=1e-9)
    assert f"+-{expected:.1%}" in out.verdict
    assert "about 32 recorded periods would bring it to 3%" in verdicts.sampling_verdict(0.06, 8)
    rigid(tmp_path / "short.h5", P=8)
    assert trust.check(tmp_path / "short.h5").sampling is None
    assert "needs at least 10 reference periods" in trust.check(tmp_path / "short.h5").verdict


# ------------------------------------------------ the check from the recording alone

def test_the_cross_validation_of_a_repeating_bed_has_no_bias(tmp_path):
    """Rigid bed, every recorded period the same table: each field replayed
    through another period is its own next period, to round-off; the
    tables' effects and the jackknife's error are zero."""
    rigid(tmp_path / "rec.h5", recorded=8, P=0)
    out = trust.check(tmp_path / "rec.h5")
    r = out.recorded
    assert abs(r.bias.bias) < 1e-9 and r.bias.verdict() == "consistent" and r.bias.count == 8
    assert r.sampling < 1e-9 and out.reference is None and out.sampling is None
    assert "std 50% +-0.0%" in out.verdict
    assert all(e == pytest.approx(0, abs=1e-9) for _, e in r.times.values())


def two_spheres(path, factors, h=0.05, C=0.5):
    """Two spheres in contact at every sample of R = len(factors) recorded
    periods, period q conducting h x factors[q] (W/K); equal heat
    capacities C (J/K).  The exact scheme gives their gap's decay by
    exp(-2 h c_q S DT / C) a period: std(T) (half the gap) decays by
    2 h c_q S DT / C in log."""
    factors = np.asarray(factors, float)
    R = len(factors)
    x = np.array([[0.0, 0.0, 0.0], [0.0099, 0.0, 0.0]])
    T = np.array([30.0, 10.0])
    w = RecordingWriter(path, {"radius": np.full(2, 0.005), "mass": np.full(2, C / 840),
                               "heat_capacity": np.full(2, C), "conductivity": np.full(2, 2.0)},
                        {"dt": DT, "t0": 1.0, "t1": 1.0 + R * S * DT, "sample_every": 1,
                         "recorded_periods": R}, x, T)
    n = R * S
    w.add_samples(1.0 + np.arange(n) * DT, np.arange(n), np.zeros(n, int), np.ones(n, int),
                  h * np.repeat(factors, S), np.full(n, 1e-4))
    for r in range(R):
        T = T.mean() + (T - T.mean()) * np.exp(-2 * h * factors[r] * S * DT / C)
        if r < R - 1:
            w.add_boundary(1.0 + (r + 1) * S * DT, x, T)
    w.set_t1(x, T)
    w.close()
    return 2 * h * S * DT / C            # log decay a period at factor 1


def test_the_jackknife_is_the_standard_error_of_the_tables_mean(tmp_path):
    """Two spheres whose recorded periods conduct with factors c_q: the
    cycle of any of them decays, in log std(T), by the mean of their c_q
    times one period's, exactly: so the late decay is -k mean(c), and the
    jackknife over blocks of two is the jackknife standard error of the
    mean of c over blocks of two, relative; the tables' effects, on common
    fields, are c_q / mean(c) - 1."""
    c = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])
    k = two_spheres(tmp_path / "rec.h5", c)
    r = trust.check(tmp_path / "rec.h5").recorded
    assert r.late_decay == pytest.approx(-k * c.mean(), rel=1e-9)
    for f in ("50%", "25%", "10%"):      # the gap is 2 std(T): the same times, the same errors
        assert r.times[f"gap {f}"] == pytest.approx(r.times[f"std {f}"], rel=1e-9)
    blocks = c.reshape(4, 2).mean(1)
    left = np.array([(c.sum() - 2 * b) / 6 for b in blocks])     # the mean without block k
    expected = np.sqrt(3 / 4 * ((left - left.mean()) ** 2).sum()) / c.mean()
    assert r.sampling == pytest.approx(expected, rel=1e-9)
    from extrapolate.files.recording import read_recording
    from extrapolate.files.table_store import scratch
    rec = read_recording(tmp_path / "rec.h5")
    with scratch() as f:
        cc = cross_validation.cross_check(rec, cross_validation.PeriodTables(rec, f))
    expected_effects = [np.mean([c[q] / np.mean(np.delete(c, b)) - 1 for b in range(8) if b != q])
                        for q in range(8)]
    np.testing.assert_allclose(cc.effects, expected_effects, rtol=1e-9)


def test_the_check_and_its_cost_from_the_recording_alone(tmp_path, capsys):
    """No reference periods: the check prints the cross-validation, the
    interval and, for a horizon, the recorded periods a tolerance needs;
    a recording of fewer than four periods and no reference is refused."""
    c = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])
    rigid(tmp_path / "rec.h5", recorded=8, P=0, factors=c)
    with h5py.File(tmp_path / "rec.h5", "a") as f:
        f.attrs.update(seconds_until_t0=10.0, seconds_record=16.0)
    assert main(["check", str(tmp_path / "rec.h5"), "--horizon", "1000", "--tolerance",
                 "0.01", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    sigma = max(e for _, e in out["recorded"]["times"].values())    # the least known time
    needed = estimators.periods_for(sigma, 8, 0.01)
    # the standard error falls as 1 / sqrt(R), the widening with the blocks' number
    raw = sigma / estimators.widening(4)
    assert raw * np.sqrt(8 / needed) * estimators.widening(needed // 2) <= 0.01
    assert needed > 8 * (raw / 0.01) ** 2
    assert out["cost"]["needed"] == needed and not out["cost"]["plain"]
    assert out["cost"]["seconds_recorded"] == pytest.approx(10.0 + 2.0 * needed)
    assert out["cost"]["seconds_full"] == pytest.approx(10.0 + 2.0 * (needed + 1000))
    rigid(tmp_path / "three.h5", recorded=3, P=0)
    assert main(["check", str(tmp_path / "three.h5")]) == 2
    assert "at least 4 recorded periods" in capsys.readouterr().err


def test_the_checks_times_are_runs_after_t1_in_seconds(tmp_path, capsys):
    """check --json gives its heating times in periods after t1 (times)
    and in s after t1 (times_s), and says so; those in s are run's."""
    rigid(tmp_path / "rec.h5", recorded=8, P=0, factors=CHANGING)
    assert main(["check", str(tmp_path / "rec.h5"), "--json"]) == 0
    recorded = json.loads(capsys.readouterr().out)["recorded"]
    assert "periods after t1" in recorded["times_unit"] and "s after t1" in recorded["times_unit"]
    assert main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / "e.h5"), "--periods",
                 "300", "--quiet"]) == 0
    capsys.readouterr()
    answer = answer_of(tmp_path / "rec.h5", tmp_path / "e.h5").times
    tau = read_recording(tmp_path / "rec.h5", rows=False).tau
    reached = 0
    for key, (periods, error) in recorded["times"].items():
        seconds, half = recorded["times_s"][key]
        assert seconds == pytest.approx(periods * tau, rel=1e-12)
        assert half == pytest.approx(error * seconds, rel=1e-12)
        if np.isfinite(answer[key][0]):
            assert seconds == pytest.approx(answer[key][0], rel=1e-9)
            reached += 1
    assert reached >= 4


def test_the_cost_of_a_recording_without_timings_is_said_unknown(tmp_path, capsys):
    """A recording without drum.py's timings (a user's own writer): the
    recorded periods needed are printed, the DEM seconds said unknown (was
    "nan s of DEM ... nanx")."""
    rigid(tmp_path / "rec.h5", recorded=8, P=0, factors=np.array([1.0, 1.3, 0.8, 1.1] * 2))
    assert main(["check", str(tmp_path / "rec.h5"), "--horizon", "100"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("for 100 periods within 3%: record ") and "nan" not in last
    assert "not known: the recording has no timings" in last


def test_run_prints_its_heating_times_with_their_interval(tmp_path, capsys):
    """run of the default chain: each heating time after t1 with its
    interval, the jackknife's and what the pairing's bias adds in
    quadrature (the same relative error on each); another chain: the times
    without one, and why."""
    c = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])
    rigid(tmp_path / "rec.h5", recorded=8, P=0, factors=c)
    sigma = trust.check(tmp_path / "rec.h5").recorded.times["std 50%"][1]
    assert main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / "e.h5"), "--periods",
                 "300", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    sigma = np.hypot(sigma, cross_validation.bias_sigma(out["pairing_bias"]))     # the jackknife's and the bias's
    assert cross_validation.bias_sigma(out["pairing_bias"]) > 0
    assert out["interval_relative"]["std 50%"] == pytest.approx(sigma, rel=1e-12)
    t, _, d, unit = out["heating_times_after_t1"]["std 50%"].split()
    assert unit == "s" and float(d) == pytest.approx(sigma * float(t), rel=0.05)
    assert main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / "r.h5"), "--periods",
                 "300", "--quiet", "--chain", "random"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "default chain" in out["interval_relative"]
    assert "+-" not in out["heating_times_after_t1"]["gap 50%"]


def test_compare_puts_the_interval_on_the_times_after_t1(tmp_path):
    """compare of the default extrapolation against the DEM and a twin:
    each heating time is run's, after t1, and carries the same interval
    of its observable, and says whether the DEM and twins' mean is
    inside 2 sigma widened by the standard error of that mean."""
    from extrapolate.analysis import compare
    from extrapolate.method.extrapolation import Settings
    from extrapolate.pipeline.run import run
    c = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])
    rigid(tmp_path / "rec.h5", recorded=8, P=300, factors=c)
    rigid(tmp_path / "twin.h5", recorded=8, P=300, factors=c)      # another run, same bed
    run(tmp_path / "rec.h5", tmp_path / "e.h5", Settings(periods=300), progress=False)
    out = compare.report(open_inputs(tmp_path / "rec.h5", [tmp_path / "e.h5"], [tmp_path / "twin.h5"]), cells=8)
    iv = jackknife.interval(tmp_path / "rec.h5")
    extra = cross_validation.bias_sigma(cross_validation.measured_bias(tmp_path / "rec.h5"))
    iv = {k: (w, np.hypot(e, extra)) for k, (w, e) in iv.items()}     # and the pairing's bias
    answer = answer_of(tmp_path / "rec.h5", tmp_path / "e.h5")     # run's times, after t1
    assert out.as_json()["time_axis"].startswith("fall times in s after t1")
    assert out.interval["sampling"] == {k: v[1] for k, v in iv.items()}
    checked = 0
    for key, v in out.envelope["fall_times"].items():
        sigma = iv.get(compare.interval_key(*key.split()), (None, None))[1]
        if v["inside"] is None or sigma is None:
            continue
        key = compare.interval_key(*key.split())
        assert v["value"] == pytest.approx(answer.times[key][0], rel=1e-12)
        assert v["interval"] == pytest.approx(answer.times[key][1], rel=1e-12)
        half = 2 * np.hypot(v["interval"], v["ensemble_sd"] / np.sqrt(2))
        assert v["mean_in_interval"] == (abs(v["value"] - v["ensemble_mean"]) <= half)
        checked += 1
    assert checked >= 2
    assert "+-" in compare.summary(out) and "no yardstick" not in compare.summary(out)
    alone = compare.report(open_inputs(tmp_path / "rec.h5", [tmp_path / "e.h5"], []), cells=8)
    assert "no twin: these errors have no yardstick" in compare.summary(alone)


def test_run_keeps_the_interval_and_compare_reads_it(tmp_path, capsys, monkeypatch):
    """`run` measures the interval once and keeps it in the extrapolation
    (root attribute interval: the scheme, the periods, the jackknife's
    times); it is the interval measured afresh, and `compare` reads it
    instead of measuring again; another scheme is measured afresh."""
    from extrapolate.analysis import compare
    c = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])
    rigid(tmp_path / "rec.h5", recorded=8, P=300, factors=c)
    assert main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / "e.h5"), "--periods",
                 "300", "--quiet"]) == 0
    capsys.readouterr()
    with h5py.File(tmp_path / "e.h5") as f:
        kept = json.loads(f.attrs["interval"])
    assert kept["scheme"] == "exact" and kept["max_periods"] == 450 + 8
    fresh = jackknife.interval(tmp_path / "rec.h5", "exact", 458)
    assert {k: tuple(v) for k, v in kept["times"].items()} == fresh
    extra = cross_validation.bias_sigma(kept["bias"])
    assert extra > 0 and kept["bias"] == cross_validation.measured_bias(tmp_path / "rec.h5")
    combined = {k: np.hypot(v[1], extra) for k, v in fresh.items()}
    measured = []
    monkeypatch.setattr(trust, "interval_and_bias",      # what a fresh measure runs
                        lambda *a, **k: measured.append(a) or (fresh, kept["bias"]))
    out = compare.report(open_inputs(tmp_path / "rec.h5", [tmp_path / "e.h5"], []), cells=8)
    assert measured == [] and out.interval["sampling"] == combined
    answer_of(tmp_path / "rec.h5", tmp_path / "e.h5", "dem")
    assert len(measured) == 1
    with h5py.File(tmp_path / "e.h5", "a") as f:       # not run's JSON: measured afresh
        f.attrs["interval"] = "{not json"
    assert answer_of(tmp_path / "rec.h5", tmp_path / "e.h5").sampling == combined
    assert len(measured) == 2


@pytest.mark.parametrize("edit", [
    lambda t: t.update({"gap 50%": [t["gap 50%"][0], float("nan")]}),      # NaN error
    lambda t: t.update({"gap 50%": [t["gap 50%"][0], -0.068]}),            # negative
    lambda t: t.update({"gap 50%": [t["gap 50%"][0], float("inf")]}),
    lambda t: t.update({"gap 50%": [-3.0, 0.01]}),                         # a time before t1
    lambda t: t.update({"foo 50%": [1.0, 0.01]}),                          # not a known name
    lambda t: t.pop("std 25%"),
    "recording_id", "no id", "bias NaN", "no bias"])
def test_a_kept_interval_that_does_not_fit_is_measured_afresh(tmp_path, edit, monkeypatch):
    """The interval `run` keeps is a cache: one whose errors are NaN,
    infinite or negative, whose times are negative, whose names are not the
    interval's, or that was measured for another recording (its
    recording_id; or none, as before it was kept), or whose pairing bias is
    not finite or absent (kept before it was), is measured afresh, not
    printed."""
    c = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])
    rigid(tmp_path / "rec.h5", recorded=8, P=300, factors=c)
    e = tmp_path / "e.h5"
    assert main(["run", str(tmp_path / "rec.h5"), "-o", str(e), "--periods", "300",
                 "--quiet"]) == 0
    with h5py.File(e, "a") as f:
        kept = json.loads(f.attrs["interval"])
        if edit == "recording_id":
            kept["recording_id"] = "another"
        elif edit == "no id":
            del kept["recording_id"]
        elif edit == "bias NaN":
            kept["bias"]["chain"] = float("nan")
        elif edit == "no bias":                       # kept before the bias was
            del kept["bias"]
        else:
            edit(kept["times"])
        f.attrs["interval"] = json.dumps(kept)
    fresh = jackknife.interval(tmp_path / "rec.h5", "exact", 458)
    bias = cross_validation.measured_bias(tmp_path / "rec.h5")
    extra = cross_validation.bias_sigma(bias)
    measured = []
    monkeypatch.setattr(trust, "interval_and_bias",      # what a fresh measure runs
                        lambda *a, **k: measured.append(a) or (fresh, bias))
    assert answer_of(tmp_path / "rec.h5", e).sampling == {
        k: np.hypot(v[1], extra) for k, v in fresh.items()}
    assert len(measured) == 1


def test_the_interval_is_widened_for_its_degrees_of_freedom():
    """Twice the widened error is Student's t 95 % quantile of blocks - 1
    degrees of freedom: 12.71 / 2 for two blocks, 2.365 / 2 for eight."""
    assert estimators.widening(2) == pytest.approx(12.706 / 2, rel=1e-4)
    assert estimators.widening(8) == pytest.approx(2.3646 / 2, rel=1e-4)


def test_a_scaled_replay_is_the_replay_of_scaled_conductances(tmp_path):
    """PeriodTables.scaled(c) replays a field as the tables of a recording
    whose every conductance is c times larger: to round-off."""
    from extrapolate.files import synthetic
    from extrapolate.files.recording import read_recording
    from extrapolate.files.table_store import scratch
    synthetic.recording(tmp_path / "a.h5", n=N, samples=40, rng=1, periods=4,
                        conductance=0.2)
    synthetic.recording(tmp_path / "b.h5", n=N, samples=40, rng=1, periods=4,
                        conductance=0.5)
    a, b = read_recording(tmp_path / "a.h5"), read_recording(tmp_path / "b.h5")
    T = a.boundary_temperature(1)
    with scratch() as fa, scratch() as fb:
        ta, tb = cross_validation.PeriodTables(a, fa).scaled(2.5), cross_validation.PeriodTables(b, fb)
        for q in (0, 2, 3):
            got = ta.scheme.replay(T, ta.stores[q])
            want = tb.scheme.replay(T, tb.stores[q])
            assert np.abs(got - want).max() < 1e-12 and np.abs(got - T).max() > 1e-3


@pytest.mark.parametrize("dem_factor", [0.5, 0.8, 1.6])
def test_the_debiased_scale_is_the_conductance_the_dem_had(tmp_path, dem_factor):
    """A rigid bed whose DEM conducted with the recorded conductances times
    dem_factor: the cross-validation finds the bias, all of it the tables'
    own (the pairing is the identity: it adds nothing, to round-off), and
    the scale that removes it is dem_factor (a decay about proportional to
    the conductances: to 2 %); applied where the bias is 10 % or more."""
    rigid(tmp_path / "rec.h5", recorded=8, P=2, dem_factor=dem_factor)
    d = cross_validation.debias(tmp_path / "rec.h5")
    assert d.applied and abs(d.before.bias) > 0.1
    assert d.scale == pytest.approx(dem_factor, rel=0.02) and abs(d.pairing) < 1e-12


def test_no_bias_keeps_scale_one(tmp_path, capsys):
    """Where the cross-validation finds no bias, auto keeps the recorded
    conductances, and says why in run's summary: the extrapolation is the
    default's (scale 1), bit for bit."""
    import h5py
    rigid(tmp_path / "rec.h5", recorded=8, P=2)
    d = cross_validation.debias(tmp_path / "rec.h5")
    assert not d.applied and d.scale == 1.0
    said = []
    for name, extra in (("a.h5", ["--conductance-scale", "auto"]), ("d.h5", [])):
        assert main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / name),
                     "--periods", "5", "--quiet", *extra]) == 0
        said.append(json.loads(capsys.readouterr().out))
    assert said[0]["conductance_scale"] == 1.0 and "below 10%" in said[0]["conductance_scale_why"]
    assert "conductance_scale" not in said[1]
    with h5py.File(tmp_path / "a.h5") as fa, h5py.File(tmp_path / "d.h5") as fd:
        assert np.array_equal(fa["periods/temperature"][()], fd["periods/temperature"][()])
        assert "conductance_scale" not in fa.attrs


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "x"])
def test_a_bad_conductance_scale_is_one_line(tmp_path, capsys, value):
    rigid(tmp_path / "rec.h5", recorded=8, P=2)
    with pytest.raises(SystemExit) as e:
        main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / "e.h5"),
              "--conductance-scale", value])
    assert e.value.code == 2 and "--conductance-scale: must be a" in capsys.readouterr().err
    assert not (tmp_path / "e.h5").exists()


def test_auto_scale_of_a_short_recording_or_another_chain_is_one(tmp_path, capsys):
    """auto where the recording cannot measure the pairing's bias (2
    recorded periods), or for a chain the scale is not measured for: scale
    1, and why, in run's summary."""
    rigid(tmp_path / "rec.h5", recorded=2, P=2)
    assert main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / "e.h5"),
                 "--conductance-scale", "auto", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["conductance_scale"] == 1.0
    assert out["conductance_scale_why"].startswith("the recording cannot measure")
    rigid(tmp_path / "r8.h5", recorded=8, P=2)
    assert main(["run", str(tmp_path / "r8.h5"), "-o", str(tmp_path / "e8.h5"), "--chain",
                 "random", "--quiet", "--conductance-scale", "auto"]) == 0
    assert json.loads(capsys.readouterr().out)["conductance_scale_why"].startswith(
        "not the default chain")


def test_the_cost_on_k_replicates_is_its_model():
    """K replicates side by side: the periods needed with K pairings a
    round, shared out; the wall clock and DEM seconds of the model (the
    bed once, each replicate but the first started and decorrelated)."""
    from extrapolate.analysis import cost
    from extrapolate.analysis.cross_validation import Debiased
    from extrapolate.pipeline.replicates import DECORRELATE
    d = Debiased(1.0, None, tables=0.001, pairing=0.15, pairing_error=0.03, chain=0.0,
                 applied=False)
    needed = []
    for K in (1, 2, 8, 16, 64):
        c = cost.model(10.0, 2.0, 1.5, 0.5, 0.05, 16, 1000, 0.03, K, d)
        n = c.needed_workers
        assert n == estimators.periods_for(0.05, 16, 0.03, cost.pairing_error(d, K))
        bias = np.hypot(0.001 + 0.15 * K / n, 0.03 * K / n)
        jack = 0.05 / estimators.widening(8) * np.sqrt(16 / n) * estimators.widening(n // 2)
        assert np.hypot(jack, bias) <= 0.03
        each = -(-n // K)
        apart = (0.5 + DECORRELATE * 1.5) if K > 1 else 0.0
        assert c.per_worker == each
        assert c.wall_recorded == pytest.approx(10.0 + apart + each * 2.0)
        assert c.dem_recorded == pytest.approx(10.0 + (K - 1) * apart + n * 2.0)
        assert c.gain_wall == pytest.approx((10.0 + (each + 1000) * 1.5) / c.wall_recorded)
        assert c.needed == estimators.periods_for(0.05, 16, 0.03, cost.pairing_error(d, 1))
        needed.append(n)
    assert needed == sorted(needed) and needed[-1] > 2 * needed[0]   # the seams' pairings
    far = Debiased(1.0, None, tables=0.04, pairing=0.15, pairing_error=0.03, chain=0.0,
                   applied=False)
    c = cost.model(10.0, 2.0, 1.5, 0.5, 0.05, 16, 1000, 0.03, 4, far)
    assert c.needed is None and c.needed_workers is None
    assert "not within reach" in verdicts.cost_verdict(c)
    none = cost.model(10.0, 2.0, 1.5, 0.5, 0.05, 16, 1000, 0.03, 1, None)
    assert none.needed == estimators.periods_for(0.05, 16, 0.03)
