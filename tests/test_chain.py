"""Chained tables (a recording of R periods): exactness where the chain is
deterministic, conservation and bounds where it is drawn at random."""
import h5py
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from extrapolate.method import chain as chains
from extrapolate.files import synthetic
from extrapolate.cli import main
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from extrapolate.files.recording import RecordingError, read_recording

R, N, S = 3, 200, 90


@pytest.fixture(scope="module")
def chained(tmp_path_factory):
    path = tmp_path_factory.mktemp("chain") / "rec.h5"
    return path, synthetic.recording(path, n=N, samples=S, rng=7, periods=R)


def _read(path, *names):
    with h5py.File(path) as f:
        return [f[n][()] for n in names]


def test_periods_split_the_recording(chained):
    """Each recorded period's samples are those of [t0 + r tau, t0 + (r + 1) tau):
    together every sample once; the reader gives each boundary's state."""
    path, d = chained
    rec = read_recording(path)
    assert rec.recorded_periods == R and np.isclose(rec.tau, (rec.t1 - rec.t0) / R)
    assert [rec.period_samples(r) for r in range(R)] == [(0, 30), (30, 60), (60, 90)]
    for r in range(R + 1):
        np.testing.assert_array_equal(rec.boundary_position(r), d["xb"][r])
        np.testing.assert_array_equal(rec.boundary_temperature(r), d["Tb"][r])


@pytest.mark.parametrize("mode", ["random", "cycle"])
def test_tables_of_the_periods_replay_the_recording(chained, tmp_path, mode):
    """With the DEM's scheme, the R tables replayed in order from T(t0)
    give the DEM's T(t1) to round-off: cutting the contacts at the
    boundaries loses nothing."""
    path, d = chained
    attrs = run(path, tmp_path / "x.h5", Settings(periods=4, scheme="dem", chain=mode),
                progress=False)
    assert attrs["chain"] == mode and attrs["recorded_periods"] == R
    assert attrs["recorded_period_max_error"] < 1e-12
    rows = sum(_read(tmp_path / "x.h5", f"/tables/{r}/i")[0].size for r in range(R))
    assert rows == attrs["table_rows"] > 0


def test_cycle_is_the_whole_recording_as_one_period(chained, tmp_path):
    """Cycling the R tables in order is the one map of the whole recording:
    at every R-th boundary the same temperatures and positions as one table
    of [t0, t1] paired end to start (the DEM's scheme: no piece is cut)."""
    path, d = chained
    whole = tmp_path / "whole.h5"
    synthetic.recording(whole, n=N, samples=S, rng=7)       # the same contacts, R = 1
    with h5py.File(whole, "r+") as f:                        # ... and the same t1
        f["/record/t1/position"][...] = d["xb"][-1]
        f["/record/t1/temperature"][...] = d["Tb"][-1]
    run(path, tmp_path / "c.h5", Settings(periods=3 * R, scheme="dem", chain="cycle"),
        progress=False)
    run(whole, tmp_path / "w.h5", Settings(periods=3, scheme="dem"), progress=False)
    Tc, xc = _read(tmp_path / "c.h5", "/periods/temperature", "/periods/position")
    Tw, xw = _read(tmp_path / "w.h5", "/periods/temperature", "/periods/position")
    np.testing.assert_allclose(Tc[::R], Tw, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(xc[::R], xw)


def test_none_repeats_the_last_period_with_its_own_optimal_pairing(chained, tmp_path):
    path, d = chained
    attrs = run(path, tmp_path / "n.h5", Settings(periods=2, chain="none"), progress=False)
    f_ext, = _read(tmp_path / "n.h5", "/pairing/f_ext")
    rows, cols = linear_sum_assignment(cdist(d["xb"][R - 1], d["xb"][R]))
    best = cdist(d["xb"][R - 1], d["xb"][R])[rows, cols].sum()
    assert np.isclose(np.linalg.norm(d["xb"][R][f_ext] - d["xb"][R - 1], axis=1).sum(), best,
                      rtol=1e-12)
    with h5py.File(tmp_path / "n.h5") as f:
        assert "table" in f and "tables" not in f and "chain" not in f
        assert list(f["table"].attrs["recorded_periods"]) == [R - 1, R]
    assert attrs["period_map_second_eigenvalue"] <= 1 + 1e-9      # a mixing map: |lambda| <= 1


def _conserved_bounded_and_placed(T, x, seq, d):
    """A chain's periods: sum C T kept to round-off, temperatures within
    [min T(t1), max T(t1)], each boundary's positions those of the end of
    its table (permuted)."""
    energy = T @ d["C"]
    np.testing.assert_allclose(energy, energy[0], rtol=1e-12)
    assert T.min() >= d["T1"].min() - 1e-12 and T.max() <= d["T1"].max() + 1e-12
    for k in range(1, len(seq) + 1):
        np.testing.assert_array_equal(np.sort(x[k], axis=0), np.sort(d["xb"][seq[k - 1] + 1], axis=0))


def test_random_chain_conserves_energy_and_stays_bounded(chained, tmp_path):
    """Drawn tables: sum C T kept to round-off, temperatures within
    [min T(t1), max T(t1)], each boundary's positions those of the end of
    its table (permuted), identity pairings where the chain goes on as the
    DEM did, the sequence fixed by its seed."""
    path, d = chained
    K = 40
    attrs = run(path, tmp_path / "r.h5", Settings(periods=K, chain="random", chain_seed=3),
                progress=False)
    T, x, seq, moves, maps = _read(tmp_path / "r.h5", "/periods/temperature", "/periods/position",
                                   "/chain/sequence", "/chain/transitions", "/chain/pairing")
    _conserved_bounded_and_placed(T, x, seq, d)
    assert T[-1].std() < T[0].std()
    assert len(set(seq.tolist())) == R and len(seq) == K
    for (a, b), f in zip(moves, maps):
        assert sorted(f) == list(range(N))
        if b == a + 1:
            np.testing.assert_array_equal(f, np.arange(N))
        else:
            assert not np.array_equal(f, np.arange(N))
    np.testing.assert_array_equal(chains.sequence("random", R, K, 3), seq)
    assert not np.array_equal(chains.sequence("random", R, K, 4), seq)
    assert "period_map_second_eigenvalue" not in attrs       # no single map to take it from


def test_blocks_enter_the_recording_at_random_and_play_it_on(chained, tmp_path):
    """Blocks: after the last table a table drawn at random, after any
    other the next one, so that every transition but those from the last
    table is the DEM's own continuation (the identity); conservation,
    bounds and the end positions of each period's table as for random
    chains; the sequence fixed by its seed."""
    seq = chains.sequence("blocks", 5, 400, 2)
    prev = np.concatenate([[4], seq[:-1]])
    assert np.all(seq[prev < 4] == prev[prev < 4] + 1)
    entered = seq[prev == 4]
    assert set(entered.tolist()) == set(range(5))          # every entry point drawn
    assert np.array_equal(chains.sequence("blocks", 5, 400, 2), seq)
    assert not np.array_equal(chains.sequence("blocks", 5, 400, 3), seq)
    path, d = chained
    K = 40
    attrs = run(path, tmp_path / "b.h5", Settings(periods=K, chain="blocks", chain_seed=5),
                progress=False)
    T, x, seq, moves, maps = _read(tmp_path / "b.h5", "/periods/temperature", "/periods/position",
                                   "/chain/sequence", "/chain/transitions", "/chain/pairing")
    assert attrs["chain"] == "blocks"
    np.testing.assert_array_equal(seq, chains.sequence("blocks", R, K, 5))
    _conserved_bounded_and_placed(T, x, seq, d)
    for (a, b), f in zip(moves, maps):
        if b == a + 1:
            np.testing.assert_array_equal(f, np.arange(N))
        else:
            assert a == R - 1 and sorted(f) == list(range(N))


def test_auto_chains_only_several_periods(chained, tmp_path):
    path, _ = chained
    assert run(path, tmp_path / "a.h5", Settings(periods=1), progress=False)["chain"] == "cycle"
    one = tmp_path / "one.h5"
    synthetic.recording(one, n=50, samples=20, rng=1)
    assert run(one, tmp_path / "b.h5", Settings(periods=1), progress=False)["chain"] == "none"


def test_cli_chain_options(chained, tmp_path, capsys):
    path, _ = chained
    assert main(["run", str(path), "-o", str(tmp_path / "c.h5"), "--periods", "3",
                 "--chain", "cycle", "--quiet"]) == 0
    assert _read(tmp_path / "c.h5", "/chain/sequence")[0].tolist() == [0, 1, 2]
    with pytest.raises(SystemExit):
        main(["run", str(path), "-o", str(tmp_path / "d.h5"), "--chain", "sometimes"])


@pytest.mark.parametrize("mutate, match", [
    (lambda f: f.attrs.__setitem__("recorded_periods", 0), "recorded_periods.*>= 1"),
    (lambda f: f.attrs.__setitem__("recorded_periods", 2.5), "recorded_periods.*whole number"),
    (lambda f: f.__delitem__("/record/boundaries/position"), "boundaries/position"),
    (lambda f: f["/record/boundaries/time"].__setitem__(1, 0.5), "boundary 2 at 0.5 s"),
    (lambda f: f["/record/boundaries/temperature"].__setitem__((0, 3), np.nan), "NaN"),
])
def test_bad_boundaries_refused(chained, tmp_path, mutate, match):
    path, _ = chained
    bad = tmp_path / "bad.h5"
    bad.write_bytes(path.read_bytes())
    with h5py.File(bad, "r+") as f:
        mutate(f)
    with pytest.raises(RecordingError, match=match):
        read_recording(bad)


def test_group_merges_recorded_periods_into_longer_ones(tmp_path):
    """--group M: tables of M recorded periods, cut from the end; with the
    DEM's scheme, group 2 of a 4-period recording cycled equals group 1
    cycled at every other boundary, and group 4 is the whole recording."""
    path = tmp_path / "r4.h5"
    synthetic.recording(path, n=120, samples=80, rng=2, periods=4)
    assert chains.spans(4, 2, "random").tolist() == [[0, 2], [2, 4]]
    assert chains.spans(5, 2, "cycle").tolist() == [[1, 3], [3, 5]]
    assert chains.spans(5, 2, "none").tolist() == [[3, 5]]
    with pytest.raises(ValueError, match="does not fit"):
        chains.spans(3, 4, "none")
    out = {}
    for g in (1, 2, 4):
        attrs = run(path, tmp_path / f"g{g}.h5", Settings(periods=8 // g, scheme="dem",
                                                          chain="cycle", group=g), progress=False)
        assert np.isclose(attrs["pairing_period"], g * read_recording(path).tau)
        assert attrs["recorded_period_max_error"] < 1e-12
        out[g] = _read(tmp_path / f"g{g}.h5", "/periods/temperature", "/periods/time")
    for g in (2, 4):
        np.testing.assert_allclose(out[g][0], out[1][0][::g], rtol=0, atol=1e-12)
        np.testing.assert_allclose(out[g][1], out[1][1][::g], rtol=1e-12)
    with pytest.raises(ValueError, match="group 5 is longer"):
        run(path, tmp_path / "g5.h5", Settings(group=5), progress=False)


def test_tables_chains_the_last_ones_only(chained, tmp_path):
    """--tables 2: the last two recorded periods, the first left out."""
    path, d = chained
    assert chains.spans(R, 1, "random", tables=2).tolist() == [[1, 2], [2, 3]]
    attrs = run(path, tmp_path / "t.h5", Settings(periods=6, scheme="dem", tables=2, chain="cycle"),
                progress=False)
    spans, seq = _read(tmp_path / "t.h5", "/chain/spans", "/chain/sequence")
    assert spans.tolist() == [[1, 2], [2, 3]] and seq.tolist() == [0, 1] * 3
    assert attrs["recorded_period_max_error"] < 1e-12       # from T at boundary 1 to T(t1)
    with pytest.raises(ValueError, match="tables 4"):
        run(path, tmp_path / "u.h5", Settings(tables=4), progress=False)
