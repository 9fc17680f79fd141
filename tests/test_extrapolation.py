"""The whole extrapolation on synthetic recordings, through the command line."""
import json
import re
import subprocess

import h5py
import numpy as np
import pytest

from extrapolate.method import motion
from extrapolate.files import synthetic
from extrapolate.method.chain import Chain
from extrapolate.cli import main
from extrapolate.method.extrapolation import Settings, periods
from extrapolate.pipeline.run import run
from extrapolate.files.recording import RecordingError, read_recording
from conftest import cli


def roles(fext, k):
    """P_k from the period kernel (motion only)."""
    return [p for kk, _, p, _ in periods(None, Chain.single(fext, k), [None], None)][k]


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "rec.h5"
    return path, synthetic.recording(path, n=300, samples=120, rng=4)


def test_recorded_period_dem_scheme_reproduces_t1(recording, tmp_path):
    path, d = recording
    attrs = run(path, tmp_path / "x.h5", Settings(periods=0, scheme="dem"), progress=False)
    assert attrs["recorded_period_max_error"] < 1e-12


@pytest.mark.parametrize("scheme", ["paper", "exact", "dem"])
def test_periods_conserve_energy_and_follow_the_pairing(recording, tmp_path, scheme):
    path, d = recording
    out = tmp_path / "x.h5"
    run(path, out, Settings(periods=6, scheme=scheme, max_duration=10), progress=False)
    with h5py.File(out) as f:
        T = f["/periods/temperature"][()]
        X = f["/periods/position"][()]
        fext = f["/pairing/f_ext"][()]
        np.testing.assert_allclose(f["/periods/time"][()], 1.012 + 0.012 * np.arange(7))
        assert f.attrs["complete"]
        # the cycles reported are the pairing's: P_k returns to the identity
        # after the least common multiple of the cycle lengths, not before
        cycles, longest = f.attrs["pairing_cycles"], f.attrs["pairing_longest_cycle"]
    # each particle's orbit length (the first k with f^k(i) = i), found by
    # applying f: a cycle of length L holds L particles of orbit L
    orbit, p = np.zeros(len(fext), int), fext.copy()
    for k in range(1, len(fext) + 1):
        orbit[(p == np.arange(len(p))) & (orbit == 0)] = k
        p = p[fext]
    lengths, counts = np.unique(orbit, return_counts=True)
    assert cycles == int((counts / lengths).sum()) and longest == orbit.max()
    E = T @ d["C"]
    np.testing.assert_allclose(E, E[0], rtol=1e-12)
    np.testing.assert_array_equal(T[0], d["T1"])
    assert T.min() >= 10.0 - 1e-12 and T.max() <= 30.0 + 1e-12
    # at the end of period k, particle P_k[j] stands where j stood at t1
    for k in (1, 3, 6):
        p = roles(fext, k)
        np.testing.assert_array_equal(X[k][p], d["x1"])
    # replay by hand: period 1 is the table on the paired temperatures
    with h5py.File(out) as f:
        table = {k: f[f"/table/{k}"][()] for k in ("i", "j", "start", "slots", "conductance")}
        slot = f["/table"].attrs["slot_seconds"]
    from extrapolate.method.replay import replay
    u, _ = replay(d["T1"][fext], d["C"], table, slot, scheme)
    expect = np.empty_like(u)
    expect[fext] = u
    np.testing.assert_allclose(T[1], expect, rtol=0, atol=1e-12)


def test_chunked_replay_equals_whole(recording, tmp_path):
    """A table held in memory (the default cache, sized from the memory
    available) and one re-read from disk in small chunks every period (no
    cache) give the same temperatures, to the bit, for every scheme."""
    path, _ = recording
    for scheme in ("paper", "exact", "dem"):
        for name, cache in (("a.h5", None), ("b.h5", 0)):
            attrs = run(path, tmp_path / name, Settings(periods=3, scheme=scheme, cache_bytes=cache,
                                                        chunk_rows=1 << 22 if cache is None else 777),
                        progress=False)
            assert attrs["tables_in_memory"] == (cache is None)
        with h5py.File(tmp_path / "a.h5") as a, h5py.File(tmp_path / "b.h5") as b:
            np.testing.assert_array_equal(a["/periods/temperature"][()],
                                          b["/periods/temperature"][()])


def test_cache_larger_than_the_memory_is_capped(recording, tmp_path, monkeypatch):
    """--cache beyond the memory available: a warning, and the tables kept
    in memory only up to what is available (here made 1 kB: none), the
    temperatures the same."""
    path, _ = recording
    run(path, tmp_path / "a.h5", Settings(periods=3), progress=False)
    monkeypatch.setattr("extrapolate.pipeline.run.memory_budget",
                        lambda fraction=0.5: int(fraction * 1000))
    with pytest.warns(UserWarning, match="more than the .* GiB of memory available"):
        attrs = run(path, tmp_path / "b.h5", Settings(periods=3, cache_bytes=1 << 40),
                    progress=False)
    assert not attrs["tables_in_memory"]
    with h5py.File(tmp_path / "a.h5") as a, h5py.File(tmp_path / "b.h5") as b:
        np.testing.assert_array_equal(a["/periods/temperature"][()], b["/periods/temperature"][()])


def test_motion_only_recording(tmp_path):
    path = tmp_path / "m.h5"
    d = synthetic.recording(path, n=200, samples=10, thermal=False)
    attrs = run(path, tmp_path / "x.h5", Settings(periods=4), progress=False)
    with h5py.File(tmp_path / "x.h5") as f:
        assert "/periods/temperature" not in f and "table" not in f
        X = f["/periods/position"][()]
    assert "seconds_table" not in attrs
    np.testing.assert_allclose(np.sort(X[4], axis=0), np.sort(d["x1"], axis=0))


def test_float32_recording(tmp_path):
    path = tmp_path / "f.h5"
    synthetic.recording(path, n=100, samples=40, dtype=np.float32)
    run(path, tmp_path / "x.h5", Settings(periods=5, scheme="paper"), progress=False)
    with h5py.File(tmp_path / "x.h5") as f:
        T = f["/periods/temperature"][()]
        C = f.file["/periods/temperature"].dtype
    assert C == np.float64 and np.all(np.isfinite(T))


def test_save_every_keeps_last(recording, tmp_path):
    path, _ = recording
    run(path, tmp_path / "x.h5", Settings(periods=7, save_every=3), progress=False)
    with h5py.File(tmp_path / "x.h5") as f:
        np.testing.assert_array_equal(f["/periods/k"][()], [0, 3, 6, 7])


def test_incomplete_recording_refused(recording, tmp_path):
    path, _ = recording
    bad = tmp_path / "bad.h5"
    bad.write_bytes(path.read_bytes())
    with h5py.File(bad, "r+") as f:
        f.attrs["complete"] = False
    with pytest.raises(RecordingError, match="incomplete"):
        run(bad, tmp_path / "x.h5", Settings(periods=1), progress=False)


def test_cli_runs_and_reports(recording, tmp_path, capsys):
    path, _ = recording
    rc = main(["run", str(path), "--periods", "2", "--sample-factor", "2",
               "--max-duration", "10", "--scheme", "paper", "-o", str(tmp_path / "x.h5"),
               "--quiet"])
    assert rc == 0
    assert '"table_rows"' in capsys.readouterr().out


def test_sample_every_is_a_deprecated_alias(recording, tmp_path, capsys):
    path, _ = recording
    out = tmp_path / "x.h5"
    assert main(["run", str(path), "--periods", "1", "--sample-every", "3", "-o", str(out),
                 "--quiet"]) == 0
    assert "deprecated" in capsys.readouterr().err
    with h5py.File(out) as f:
        assert f.attrs["sample_factor"] == 3 and f["/table"].attrs["sample_factor"] == 3
    assert main(["run", str(path), "--sample-every", "3", "--sample-factor", "2", "-o",
                 str(tmp_path / "y.h5"), "--quiet"]) == 2
    assert "disagree" in capsys.readouterr().err and not (tmp_path / "y.h5").exists()


def test_cli_errors_are_clear(tmp_path, capsys):
    assert main(["run", str(tmp_path / "nope.h5"), "-o", str(tmp_path / "x.h5")]) == 2
    assert "nope.h5: no such file" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["run", "r.h5", "-o", "x.h5", "--sample-factor", "0"])
    assert "--sample-factor: must be a whole number from 1 to" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["run", "r.h5", "-o", "x.h5", "--cache", "-1"])
    assert "size in GiB >= 0" in capsys.readouterr().err


def test_runs_summary_gives_every_numbers_unit(tmp_path):
    """Every number run prints (a bed with a heated wall: its attributes too)
    has its unit in the summary's units, and heating times say s."""
    rec = tmp_path / "w.h5"
    synthetic.recording(rec, n=60, samples=40, dt=1e-3, rng=3, wall_temperature=400.0)
    out = json.loads(cli("run", rec, "--periods", 3, "-o", tmp_path / "e.h5", "--quiet").stdout)
    numbers = [k for k, v in out.items() if isinstance(v, (int, float)) and not
               isinstance(v, bool)]
    assert "wall_heat" in numbers and "pairing_period" in numbers
    assert set(numbers) <= set(out["units"]), set(numbers) - set(out["units"])
    assert out["units"]["wall_heat"] == "J" and out["units"]["recorded_period_max_error"] == "K"


def test_no_help_shows_a_doubled_percent_sign():
    """argparse formats arguments' help with %, not descriptions: a
    description's "%%" was printed as it is."""
    from extrapolate.cli import COMMANDS
    for command in COMMANDS:
        out = cli(command, "--help").stdout
        assert "%%" not in out and out.startswith(f"usage: extrapolate {command}"), command


def test_help_explains_units():
    p = cli("run", "--help")
    assert p.returncode == 0, p.stderr
    out = p.stdout
    for word in ("DEM steps", "seconds", "--periods", "--scheme", "--sample-factor"):
        assert word in out


def test_the_console_script_is_the_module(tmp_path):
    """`extrapolate` on PATH (installed by `make install`) is this
    checkout's command: the same --help as ``python3 -m extrapolate``, and
    a bad input one line, exit 2."""
    import shutil
    exe = shutil.which("extrapolate")
    assert exe, "no `extrapolate` on PATH: run `make install` (the README's commands do)"
    for args in (["--help"], ["run", "--help"]):
        mine = subprocess.run([exe, *args], capture_output=True, text=True, cwd=tmp_path)
        assert mine.returncode == 0 and mine.stdout == cli(*args).stdout
    (tmp_path / "bad.h5").write_text("not HDF5")
    p = subprocess.run([exe, "run", str(tmp_path / "bad.h5"), "-o", str(tmp_path / "e.h5")],
                       capture_output=True, text=True, cwd=tmp_path)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr


def test_positions_inside_a_period_join_the_boundaries(recording, tmp_path):
    """Where a particle is at the start of period k (playing its role's t0
    position) is where it was at the end of period k - 1, up to the pairing
    distance of that role."""
    path, d = recording
    run(path, tmp_path / "x.h5", Settings(periods=4), progress=False)
    with h5py.File(tmp_path / "x.h5") as f:
        X = f["/periods/position"][()]
        fext = f["/pairing/f_ext"][()]
        gap = f["/pairing/distance"][()]
    for k in (1, 2, 4):
        p = roles(fext, k)
        start = motion.place(d["x0"], p)            # at t1 + (k - 1) tau, from the recording
        jump = np.empty(len(p))
        jump[p] = gap                                 # by particle: its role's pairing distance
        np.testing.assert_allclose(np.linalg.norm(start - X[k - 1], axis=1), jump, atol=1e-12)


def test_measured_like_keeps_the_contact_statistics(tmp_path):
    """A recording generated from another's statistics, at 4x its size, has
    its coordination, pairs per particle, collisions per pair and collision
    durations; a coarser sampling keeps the period and scales durations."""
    synthetic.recording(tmp_path / "m.h5", n=500, samples=400, rng=2, mean_duration=12.0,
                        coordination=6.0)
    st = synthetic.contact_statistics(tmp_path / "m.h5")
    out = synthetic.measured_like(tmp_path / "g.h5", 2000, st, rng=3)
    got = synthetic.contact_statistics(tmp_path / "g.h5")
    assert out["rows"] == read_recording(tmp_path / "g.h5").n_contact_rows
    for key in ("coordination", "pairs_per_particle", "collisions_per_pair"):
        assert got[key] == pytest.approx(st[key], rel=0.08), key
    assert np.median(got["durations"]) == pytest.approx(np.median(st["durations"]), abs=1)
    assert got["durations"].mean() == pytest.approx(st["durations"].mean(), rel=0.1)
    synthetic.measured_like(tmp_path / "c.h5", 2000, st, samples=100, rng=3)
    coarse = read_recording(tmp_path / "c.h5")
    assert coarse.sample_every == 4 * st["sample_every"]
    assert coarse.tau == pytest.approx(read_recording(tmp_path / "m.h5").tau)
    assert np.median(synthetic.contact_statistics(tmp_path / "c.h5")["durations"]) == \
        pytest.approx(np.median(st["durations"]) / 4, abs=1)


@pytest.mark.parametrize("spans, said", [
    ([(0, 9)], "expected [s, e) with 0 <= s < e <= 4"),
    ([(2, 1)], "table span (2, 1)"),
    ([(-1, 2)], "table span (-1, 2)"),
    ([(1, 1)], "table span (1, 1)"),
    ([(0, 1, 2)], "expected (L, 2)"),
])
def test_tables_refuse_spans_outside_the_recording(tmp_path, spans, said):
    """A table span the recording does not hold is refused when the Tables
    are made, naming it (it built a table of the periods there were, or
    failed with an IndexError)."""
    from extrapolate.files.table_store import scratch
    from extrapolate.pipeline.tables import Tables
    synthetic.recording(tmp_path / "r.h5", n=50, samples=40, rng=1, periods=4)
    rec = read_recording(tmp_path / "r.h5")
    with scratch() as f, pytest.raises(ValueError, match=re.escape(said)):
        Tables(rec, f, spans)


def test_tables_one_a_period_rebuild_the_recorded_period(tmp_path):
    """The tables of each recorded period, replayed in turn from T(t0) with
    the dem scheme (the heat engine's own steps), give the T(t1) of the one
    table of all of them, to round-off: pieces at a period's edge are split,
    not lost."""
    from extrapolate.files.table_store import scratch
    from extrapolate.pipeline.tables import Tables
    synthetic.recording(tmp_path / "r.h5", n=60, samples=48, rng=2, periods=4)
    rec = read_recording(tmp_path / "r.h5")
    key = Settings(scheme="dem").table_key(rec.sample_every)
    with scratch() as f:
        each = Tables(rec, f, None, key=key)
        whole = Tables(rec, f, [(0, 4)], key=key, names=["all"])
        sch = each.scheme("dem")
        T = rec.T0
        for store in each.stores(sch):
            T = sch.replay(T, store)
        T_whole = sch.replay(rec.T0, whole.stores(sch)[0])
    assert sum(each.rows) >= whole.rows[0] > 0
    np.testing.assert_allclose(T, T_whole, rtol=0, atol=1e-12 * np.abs(rec.T0).max())


@pytest.mark.parametrize("field, value, said", [
    ("sample_factor", 0, "sample_factor must be >= 1, got 0"),
    ("group", 0, "group must be >= 1, got 0"),
    ("periods", -1, "periods must be >= 0, got -1"),
    ("cache_bytes", -5, "cache_bytes must be >= 0 bytes"),
    ("max_duration", 0, "max_duration must be > 0 DEM steps"),
    ("max_duration", float("nan"), "max_duration must be > 0 DEM steps"),
    ("scheme", "euler", "scheme: unknown scheme 'euler'"),
    ("chain", "spiral", "chain: unknown chain 'spiral'"),
])
def test_settings_are_refused_by_their_own_name(field, value, said):
    # one error for every setting out of range, naming the field as Settings
    # does (the CLI names its option: SettingError.naming)
    from extrapolate.errors import SettingError
    with pytest.raises(SettingError, match=re.escape(said)) as e:
        Settings(**{field: value}).check()
    assert e.value.setting == field
    assert e.value.naming("--x").startswith("--x")


def test_the_chains_seed_keeps_its_old_name_with_a_warning():
    # chain_seed is the name from option (--chain-seed) to setting; the old
    # Settings.seed still works, warned, and replace() does not warn
    import dataclasses
    import warnings
    with pytest.warns(DeprecationWarning, match="Settings.chain_seed"):
        old = Settings(periods=3, seed=7)
    assert old == Settings(periods=3, chain_seed=7)
    with pytest.warns(DeprecationWarning, match="Settings.chain_seed"):
        assert old.seed == 7
    with pytest.warns(DeprecationWarning):
        old.seed = 9
    assert old.chain_seed == 9
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert dataclasses.replace(old, periods=4).chain_seed == 9
        assert Settings(2, chain_seed=1).periods == 2
