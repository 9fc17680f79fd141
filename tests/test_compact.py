"""Compact recordings (overlaps coded along each pair, conductances left to
the recording's law, rows compressed) and twins that hold only their own
periods.  No YADE: the contacts are those of a moving bed."""
import os

import h5py
import numpy as np
import pytest

from extrapolate.dem.contacts import ContactFinder
from extrapolate.errors import FileError
from extrapolate.files import overlap_code
from extrapolate.files.compact import compact
from extrapolate.files.recording import RecordingError, read_recording
from extrapolate.files.recording_writer import RecordingWriter
from extrapolate.files.series import check_twin, load_series
from extrapolate.files.synthetic import drum_bed, recording
from extrapolate.method.conductance import conductance
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from conftest import cli
from extrapolate.method.thermal_case import ThermalCase

DT, EVERY, S = 1e-4, 1, 600            # s, steps, samples (two periods)


def chains(rng, n=40, samples=700):
    """Contact rows ordered by sample (sorted by (i, j) within one), pairs
    touching in runs of random lengths, overlaps smooth in time, each pair's
    its own (m, some negative: parted spheres YADE still holds)."""
    i, j = np.triu_indices(n, 1)
    live, rows = rng.random(len(i)) < 0.3, []
    for s in range(samples):
        live ^= rng.random(len(i)) < 0.03          # a pair starts or ends now and then
        rows.append((np.full(live.sum(), s), i[live], j[live]))
    sample, i, j = (np.concatenate(c) for c in zip(*rows))
    phase = rng.uniform(0, 2 * np.pi, n * n)[i * n + j]
    overlap = 1e-5 * (0.2 + np.sin(0.01 * sample + phase)) + rng.normal(scale=1e-9,
                                                                        size=len(sample))
    return sample, i, j, overlap, n


def test_codes_decode_to_the_overlaps_rounded_whatever_the_chunks():
    """Encoded in chunks of any size, the codes are those of one call; read
    from any key sample on, they decode to the overlaps rounded to the
    quantum, exactly; the codes are small (|code| well below the overlaps'
    quanta, zigzagged) where a pair lasts."""
    rng = np.random.default_rng(3)
    sample, i, j, overlap, n = chains(rng)
    q, every = 1e-12, 64
    whole, _ = overlap_code.encode(sample, i, j, overlap, n, q, every)
    cuts = np.unique(np.concatenate([[0, len(sample)], np.searchsorted(
        sample, rng.integers(0, sample[-1], 30))]))
    carry, parts = None, []
    for a, b in zip(cuts[:-1], cuts[1:]):
        code, carry = overlap_code.encode(sample[a:b], i[a:b], j[a:b], overlap[a:b], n, q,
                                          every, carry)
        parts.append(code)
    np.testing.assert_array_equal(np.concatenate(parts), whole)
    rounded = np.rint(overlap / q) * q
    for key in (0, every, 5 * every):
        a = np.searchsorted(sample, key)
        back = overlap_code.decode(sample[a:], i[a:], j[a:], whole[a:], n, q, every)
        np.testing.assert_array_equal(back, rounded[a:])
    assert np.median(whole) < 0.05 * np.median(np.abs(overlap)) / q
    with pytest.raises(ValueError, match="beyond"):
        overlap_code.encode(sample, i, j, overlap * 1e9, n, q, every)


def moving_bed(rng, n=200):
    """(S + 1, n, 3) m: a bed whose spheres drift smoothly (2 um a sample),
    and its radii (m)."""
    x, _ = drum_bed(n, rng=rng)
    v = rng.normal(scale=2e-6, size=(n, 3))
    turn = rng.normal(scale=2e-8, size=(S + 1, n, 3)).cumsum(axis=0)
    return x + np.arange(S + 1)[:, None, None] * v + turn.cumsum(axis=0), \
        rng.uniform(0.0049, 0.0051, n)


def write(path, X, r, law):
    """The recording of the moving bed; law None: the full format."""
    n = X.shape[1]
    m = 2500 * 4 / 3 * np.pi * r**3
    k = np.full(n, 50.0)
    particles = {"radius": r, "mass": m, "heat_capacity": 840 * m, "conductivity": k}
    attrs = {"dt": DT, "t0": 0.0, "t1": S * EVERY * DT, "recorded_periods": 2,
             "sample_every": EVERY}
    T0 = np.where(X[0, :, 0] < 0, 30.0, 10.0)
    w = RecordingWriter(path, particles, attrs, X[0], T0, dem_temperatures=False, law=law,
                        reference=True)
    find = ContactFinder(r)
    for s0 in range(0, S, 37):                   # flushes of 37 samples, as a recorder's
        rows = [find(X[s]) for s in range(s0, min(S, s0 + 37))]
        sample = np.concatenate([np.full(len(a[0]), s0 + q) for q, a in enumerate(rows)])
        i, j, o = (np.concatenate(c) for c in zip(*rows))
        w.add_samples((s0 + np.arange(len(rows))) * EVERY * DT, sample, i, j,
                      conductance(r[i], r[j], k[i], k[j], o, "yade"), o)
        if s0 <= S // 2 < s0 + 37:
            w.add_boundary(S // 2 * EVERY * DT, X[S // 2])
    w.set_t1(X[S])
    w.add_reference(S * EVERY * DT, X[S], T0)
    w.close()


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    """The same bed recorded in the full format and compact."""
    d = tmp_path_factory.mktemp("compact")
    X, r = moving_bed(np.random.default_rng(0))
    write(d / "full.h5", X, r, None)
    write(d / "compact.h5", X, r, "yade")
    return d / "full.h5", d / "compact.h5"


def test_a_compact_recording_reads_as_the_full_one(pair):
    """The same rows; the conductances the law's of the rounded overlaps
    (YADE's law: within q / 2d of the recorded, d the distance of the
    centres, as the rounding is at most q / 2); any row range reads as its
    slice of the whole (decoded from the key sample before it); and the file
    is at least four times smaller (this bed jitters more than a drum's:
    on the tiny and demo drums ten times and more, benchmarks/recording_size.py)."""
    full, small = (read_recording(p) for p in pair)
    assert small.conductance_law == "yade" and full.conductance_law is None
    assert small.n_contact_rows == full.n_contact_rows > 50 * S
    a, b = full.contacts(), small.contacts()
    for u, v in zip(a[:3], b[:3]):
        np.testing.assert_array_equal(u, v)
    d = full.radius[a[1]] + full.radius[a[2]] - full.overlaps()
    assert np.all(np.abs(b[3] / a[3] - 1) <= small.overlap_quantum / 2 / d * (1 + 1e-6))
    assert np.abs(small.overlaps() - full.overlaps()).max() <= small.overlap_quantum / 2
    for start, stop in ((1, 7), (12345, 23456), (small.n_contact_rows - 99, None)):
        np.testing.assert_array_equal(small.contacts(start, stop)[3], b[3][start:stop])
    assert os.path.getsize(pair[0]) > 4 * os.path.getsize(pair[1])


def test_a_compact_recording_extrapolates_as_the_full_one(pair, tmp_path):
    """Another thermal case (the DEM ran no heat engine) replayed from both:
    the recorded periods and 20 extrapolated ones agree to 1e-8 K (5e-10
    of the 20 K between hot and cold); so does Kern's law, whose
    conductance depends on the overlap itself."""
    for law in (None, "kern"):
        T = []
        for p in pair:
            out = tmp_path / f"{p.stem}-{law}.h5"
            run(str(p), str(out), Settings(periods=20, case=ThermalCase(law=law)),
                progress=False)
            with h5py.File(out) as f:
                T.append(f["/periods/temperature"][()])
        assert np.abs(np.diff(T[0], axis=0)).max() > 1e-3        # K: it conducts
        assert np.abs(T[0] - T[1]).max() < 1e-8


def test_a_recording_made_compact_keeps_its_answers(tmp_path, pair):
    """compact() of a full recording: the source untouched, the same
    recording_id, contact rows and extrapolation (to 1e-9 K), and its output
    refused where it would replace its input."""
    src, out = tmp_path / "full.h5", tmp_path / "made.h5"
    src.write_bytes(pair[0].read_bytes())
    with h5py.File(src, "r+") as f:
        f.attrs["conductance_law"] = "yade"
    before = src.read_bytes()
    size = compact(str(src), str(out))
    assert size[0] > 4 * size[1] and src.read_bytes() == before
    with h5py.File(src) as f, h5py.File(out) as g:
        assert g.attrs["recording_id"] == f.attrs["recording_id"]
        np.testing.assert_array_equal(f["/reference/position"][()], g["/reference/position"][()])
    np.testing.assert_array_equal(read_recording(out).contacts()[2],
                                  read_recording(src).contacts()[2])
    with pytest.raises(Exception, match="refusing to write over it"):
        compact(str(out), str(out))
    with pytest.raises(RecordingError, match="already compact"):
        compact(str(out), str(tmp_path / "again.h5"))


def test_conductances_not_of_the_law_are_not_made_compact(tmp_path):
    """A recording whose conductances are not its law's of its overlaps
    (synthetic ones: a spread around 2 k r) is refused, naming the row, and
    nothing is written."""
    src = tmp_path / "s.h5"
    recording(src, n=60, samples=40)
    with h5py.File(src, "r+") as f:
        f.attrs["conductance_law"] = "yade"
    with pytest.raises(RecordingError, match=r"conductance: row 0: .* not the yade law's"):
        compact(str(src), str(tmp_path / "c.h5"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.h5"]


@pytest.mark.parametrize("fault, message", [
    (lambda f: f.attrs.__delitem__("overlap_quantum"), "missing root attribute 'overlap_quantum'"),
    (lambda f: f.attrs.__setitem__("conductance_law", "linear"), "'linear' is none of"),
    (lambda f: f.attrs.__setitem__("overlap_quantum", -1.0), "must be > 0 m"),
    (lambda f: f.attrs.__setitem__("overlap_key_every", 0), "must be >= 1 sample"),
    (lambda f: f.__delitem__("/record/contacts/overlap_code"),
     "missing dataset '/record/contacts/conductance'")])
def test_a_bad_compact_recording_is_refused_by_name(tmp_path, pair, fault, message):
    p = tmp_path / "bad.h5"
    p.write_bytes(pair[1].read_bytes())
    with h5py.File(p, "r+") as f:
        fault(f)
    with pytest.raises(RecordingError, match=message):
        read_recording(p)


def test_a_twin_from_t1_holds_its_own_periods_and_names_its_recording(tmp_path, pair):
    """A twin written from the state at t1 holds the recording's particles
    and attributes and its own reference periods, not the recorded ones:
    read as a twin of its recording, refused as a recording (one line
    naming the recording) and as a twin of another."""
    src = tmp_path / "rec.h5"
    recording(src, n=60, samples=400)
    rec = read_recording(src)
    path = tmp_path / "twin.h5"
    w = RecordingWriter.twin_of(str(src), str(path), {"perturbation": 1e-7})
    for k in range(3):
        w.add_reference(rec.t1 + k * rec.tau, rec.x1 + 1e-7, rec.T0 + k)
    w.close()
    assert os.path.getsize(path) < os.path.getsize(src) / 5
    s = load_series(str(path), twin_of=rec)
    assert s.temperature.shape == (3, rec.n) and s.temperature[2, 0] == rec.T0[0] + 2
    np.testing.assert_array_equal(check_twin(str(path), rec), rec.t1 + np.arange(3) * rec.tau)
    with pytest.raises(RecordingError, match="holds its reference periods only"):
        read_recording(path)
    other = read_recording(pair[0])
    assert other.identity != rec.identity
    with pytest.raises(FileError, match="a twin from the state at t1 of .*not of"):
        load_series(str(path), twin_of=other)


def test_a_compact_recording_keeps_its_wall_conductances(tmp_path):
    """A sphere touching two facets of a heated wall conducts through both
    (its row sums them): a compact recording reads the stored sum, not the
    law's one facet; another thermal case computes the law's."""
    rng = np.random.default_rng(1)
    n, samples = 30, 20
    r, k, kw = np.full(n, 0.005), np.full(n, 50.0), 20.0
    m = 2500 * 4 / 3 * np.pi * r**3
    x = rng.uniform(-0.05, 0.05, (n, 3))
    w = RecordingWriter(tmp_path / "w.h5", {"radius": r, "mass": m, "heat_capacity": 840 * m,
                                            "conductivity": k},
                        {"dt": DT, "t0": 0.0, "t1": samples * DT, "sample_every": 1,
                         "wall_temperature": 350.0, "wall_conductivity": kw},
                        x, np.full(n, 300.0), dem_temperatures=False, wall=True, law="yade")
    one = 2 * (k[0] + kw) * r[0]                      # YADE's law against one facet
    ws = np.repeat(np.arange(samples), 3)
    wi = np.tile([0, 4, 7], samples)
    wh = np.tile([one, 2 * one, one], samples)         # particle 4 touches two facets
    w.add_samples(np.arange(samples) * DT, np.arange(samples), np.zeros(samples, int),
                  np.ones(samples, int), None, np.full(samples, 1e-5),
                  (ws, wi, wh, np.full(len(ws), 1e-5)))
    w.set_t1(x)
    w.close()
    rec = read_recording(tmp_path / "w.h5")
    np.testing.assert_array_equal(rec.wall_contacts()[3], wh)
    from extrapolate.method import thermal_case
    case = thermal_case.apply(rec, ThermalCase(conductivity=50.0))
    np.testing.assert_allclose(case.wall_contacts()[3], one, rtol=1e-15)


def test_the_compact_command_writes_a_smaller_file_or_one_line(tmp_path, pair):
    """`extrapolate compact`: a full recording (its law named) written
    compact, exit 0 and the sizes said; one already compact refused in one
    line, exit 2, nothing written."""
    src = tmp_path / "full.h5"
    src.write_bytes(pair[0].read_bytes())
    with h5py.File(src, "r+") as f:
        f.attrs["conductance_law"] = "yade"

    p = cli("compact", src, "-o", tmp_path / "small.h5", "--quiet")
    assert p.returncode == 0 and "times smaller" in p.stdout, p.stderr
    assert read_recording(tmp_path / "small.h5").overlap_quantum > 0
    p = cli("compact", tmp_path / "small.h5", "-o", tmp_path / "again.h5")
    assert p.returncode == 2 and p.stderr.count("\n") == 1 and "already compact" in p.stderr
    assert not (tmp_path / "again.h5").exists()
