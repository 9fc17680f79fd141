"""Recording files: round trip, clear rejection of bad files, crash safety."""
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from extrapolate.files import synthetic
from extrapolate.files.recording import RecordingError, read_recording
from extrapolate.files.recording_writer import RecordingWriter


def test_round_trip(tmp_path):
    d = synthetic.recording(tmp_path / "r.h5", n=100, samples=30)
    rec = read_recording(tmp_path / "r.h5")
    assert rec.complete and rec.thermal and rec.n == 100
    sample, i, j, h = rec.contacts()
    np.testing.assert_array_equal(sample, d["sample"])
    np.testing.assert_array_equal(i, d["i"])
    np.testing.assert_allclose(h, d["H"])
    np.testing.assert_allclose(rec.x1, d["x1"])
    with h5py.File(tmp_path / "r.h5") as f:        # every dataset has units
        names = []
        f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
        assert all("units" in f[n].attrs for n in names)


@pytest.mark.parametrize("victim", ["/record/contacts/conductance", "/particles/mass",
                                    "/record/t1/position", "/record/t0/temperature"])
def test_missing_dataset_is_named(tmp_path, victim):
    synthetic.recording(tmp_path / "r.h5", n=50, samples=10)
    with h5py.File(tmp_path / "r.h5", "r+") as f:
        del f[victim]
    with pytest.raises(RecordingError, match=victim):
        read_recording(tmp_path / "r.h5")


@pytest.mark.parametrize("attr", ["dt", "t0", "t1", "sample_every"])
def test_missing_attribute_is_named(tmp_path, attr):
    synthetic.recording(tmp_path / "r.h5", n=50, samples=10)
    with h5py.File(tmp_path / "r.h5", "r+") as f:
        del f.attrs[attr]
    with pytest.raises(RecordingError, match=f"'{attr}'"):
        read_recording(tmp_path / "r.h5")


def test_only_required_names_suffice(tmp_path):
    """A file from another DEM code, with the contract's required names only."""
    d = synthetic.recording(tmp_path / "full.h5", n=60, samples=20)
    with h5py.File(tmp_path / "full.h5") as src, h5py.File(tmp_path / "min.h5", "w") as dst:
        for a in ("dt", "t0", "t1", "sample_every"):
            dst.attrs[a] = src.attrs[a]
        for name in ("/particles/radius", "/particles/mass", "/particles/heat_capacity",
                     "/particles/conductivity", "/record/sample_time",
                     "/record/contacts/sample", "/record/contacts/i", "/record/contacts/j",
                     "/record/contacts/conductance", "/record/t0/position",
                     "/record/t0/temperature", "/record/t1/position", "/record/t1/temperature"):
            dst[name] = src[name][()]
    rec = read_recording(tmp_path / "min.h5")
    assert rec.complete and rec.n_contact_rows == len(d["H"])


def test_not_hdf5(tmp_path):
    (tmp_path / "x.h5").write_text("hello")
    with pytest.raises(RecordingError, match="not a readable HDF5"):
        read_recording(tmp_path / "x.h5")


WRITER = r"""
import sys, time, numpy as np
from extrapolate.files.recording_writer import RecordingWriter
n = 20
w = RecordingWriter(sys.argv[1], {"radius": np.ones(n), "mass": np.ones(n),
                    "heat_capacity": np.ones(n), "conductivity": np.ones(n)},
                    {"dt": 1e-4, "t0": 0.0, "t1": 1e3, "sample_every": 1},
                    np.zeros((n, 3)), np.ones(n))
s = 0
while True:
    rows = 3
    w.add_samples(np.array([s * 1e-4]), np.full(rows, s), np.arange(rows),
                  np.arange(rows) + 1, np.ones(rows), np.zeros(rows))
    s += 1
    if s == 50:
        print("ready", flush=True)
"""


def test_killed_writer_leaves_readable_file(tmp_path):
    path = tmp_path / "dead.h5"
    p = subprocess.Popen([sys.executable, "-c", WRITER, str(path)], stdout=subprocess.PIPE)
    assert p.stdout.readline().strip() == b"ready"
    time.sleep(0.2)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    rec = read_recording(path)
    assert not rec.complete
    S = len(rec.sample_time)
    assert S >= 50
    sample, i, j, h = rec.contacts()
    assert len(sample) == 3 * S                    # every complete sample, whole
    np.testing.assert_array_equal(np.bincount(sample), np.full(S, 3))


def test_writer_close_marks_complete(tmp_path):
    n = 4
    w = RecordingWriter(tmp_path / "r.h5", {"radius": np.ones(n), "mass": np.ones(n)},
                        {"dt": 1.0, "t0": 0.0, "t1": 1.0, "sample_every": 1}, np.zeros((n, 3)))
    w.set_t1(np.ones((n, 3)))
    assert not read_recording(tmp_path / "r.h5").complete
    w.close(complete=True)
    rec = read_recording(tmp_path / "r.h5")
    assert rec.complete and not rec.thermal


def test_a_complete_recording_is_repacked_without_its_unused_space(tmp_path):
    """A recording written in many small appends in SWMR mode (each flush
    writes the last compressed chunk again, elsewhere) is rewritten without
    the space they left: smaller, and the same datasets and attributes."""
    import h5py
    from extrapolate.files.recording_writer import repack
    path = tmp_path / "rec.h5"
    synthetic.recording(path, n=200, samples=400, rng=1)
    with h5py.File(path, "a", libver="latest") as f:     # appended as the recorder does
        d = f.create_dataset("extra", (0,), maxshape=(None,), chunks=(1 << 14,),
                             compression="gzip", dtype=float)
        f.swmr_mode = True
        rng = np.random.default_rng(2)
        for _ in range(200):
            d.resize(len(d) + 100, axis=0)
            d[-100:] = rng.random(100)
            f.flush()
    def content(p):
        out = {}
        with h5py.File(p) as f:
            out["/"] = {k: (f.attrs.get_id(k).dtype, np.asarray(f.attrs[k]).tobytes())
                        for k in f.attrs}
            f.visititems(lambda name, o: out.__setitem__(name, (
                o[()].tobytes(), o.chunks, o.compression,
                {k: np.asarray(o.attrs[k]).tobytes() for k in o.attrs}))
                if isinstance(o, h5py.Dataset) else None)
        return out
    before = content(path)
    size, after = repack(path)
    assert after < 0.9 * size and after == os.path.getsize(path)
    assert content(path) == before
    assert not [p for p in os.listdir(tmp_path) if p != "rec.h5"]      # no temporary left
