"""A recording made in parts (one per MPI rank) and their streamed merge:
exactly the recording of the whole bed, whatever the chunk sizes; bad parts
refused by name.  No YADE: the workers are simulated on a moving bed."""
import os

import h5py
import numpy as np
import pytest

from extrapolate.dem.contacts import ContactFinder
from extrapolate.dem.decomposition import owned, slabs
from extrapolate.files import parts
from extrapolate.files.recording import RecordingError, read_recording
from extrapolate.files.recording_writer import RecordingWriter
from extrapolate.files.synthetic import drum_bed
from extrapolate.method.conductance import conductance

DT, EVERY, R = 1e-4, 2, 2
STEPS = 12                              # samples of one period


def trajectory(n=300, samples=2 * STEPS + 1, rng=0):
    """(samples, n, 3) m: a bed whose spheres (radius 5 mm, 5.5 mm apart at
    closest) jiggle by 0.2 mm a sample, and their radii (m)."""
    rng = np.random.default_rng(rng)
    x, _ = drum_bed(n, rng=rng)
    steps = rng.normal(scale=2e-4, size=(samples, n, 3))
    steps[0] = 0
    return x + np.cumsum(steps, axis=0), rng.uniform(0.0045, 0.0055, n)


def whole_recording(path, X, r, k, cp):
    """The recording a single process writes of trajectory X (reference)."""
    n, S = X.shape[1], R * STEPS
    particles = {"radius": r, "mass": 2500 * 4 / 3 * np.pi * r**3,
                 "heat_capacity": 840 * 2500 * 4 / 3 * np.pi * r**3, "conductivity": k,
                 "body_id": np.arange(n), "material": np.zeros(n, np.int32)}
    attrs = {"dt": DT, "t0": 0.0, "t1": S * EVERY * DT, "recorded_periods": R,
             "sample_every": EVERY}
    T0 = np.where(X[0, :, 0] < np.median(X[0, :, 0]), 30.0, 10.0)
    w = RecordingWriter(path, particles, attrs, X[0], T0, dem_temperatures=False, law="yade")
    find = ContactFinder(r)
    for s in range(S):
        i, j, o = find(X[s])
        w.add_samples([s * EVERY * DT], np.full(len(i), s), i, j,
                      conductance(r[i], r[j], k[i], k[j], o, "yade"), o)
        w.add_position(s * EVERY * DT, X[s])
        if s and s % STEPS == 0:
            w.add_boundary(s * EVERY * DT, X[s])
    w.set_t1(X[S])
    w.close(complete=True)
    return particles, attrs, T0


def write_parts(out, X, r, particles, attrs, T0, workers, run="run-a", law="yade"):
    """The head and the workers' parts (of the run `run`), each worker
    finding the contacts of its spheres and of the others' within reach (as
    mpy's mirror bodies), and keeping those it owns."""
    sub = slabs(X[0], workers)
    parts.write_head(out, workers + 1, particles, attrs, X[0], T0, law, run)
    reach = 2 * r.max() + 1e-3
    for rank in range(1, workers + 1):
        local = np.flatnonzero(sub == rank)
        w = parts.PartWriter(out, rank, workers + 1, local, run)
        for s in range(R * STEPS):
            d = np.linalg.norm(X[s][:, None, :] - X[s][None, local, :], axis=2).min(axis=1)
            seen = np.flatnonzero(d < reach)              # its own and its neighbours
            i, j, o = ContactFinder(r[seen])(X[s][seen])
            a, b = seen[i], seen[j]
            m = owned(sub, a, b, rank)
            w.add_samples([s * EVERY * DT], np.full(m.sum(), s), a[m], b[m], o[m])
            w.add_position("positions", s * EVERY * DT, X[s][local])
            if s and s % STEPS == 0:
                w.add_position("boundaries", s * EVERY * DT, X[s][local])
        w.set_t1(X[R * STEPS][local])
        w.close(True)


@pytest.fixture(scope="module")
def bed():
    X, r = trajectory()
    return X, r, np.full(len(r), 20.0), 840.0


@pytest.mark.parametrize("workers, chunk, rows", [(3, 5, 7), (2, 64, 1 << 20), (5, 1, 1)])
def test_merged_parts_are_the_recording_of_the_whole_bed(tmp_path, bed, monkeypatch,
                                                         workers, chunk, rows):
    X, r, k, cp = bed
    ref = tmp_path / "whole.h5"
    particles, attrs, T0 = whole_recording(ref, X, r, k, cp)
    out = str(tmp_path / "rec.h5")
    write_parts(out, X, r, particles, attrs, T0, workers)
    # contacts across slabs exist, so the owner rule is exercised
    sub = slabs(X[0], workers)
    i, j, _ = ContactFinder(r)(X[0])
    assert (sub[i] != sub[j]).sum() > 10
    monkeypatch.setattr(parts, "ROWS", rows)
    assert parts.merge(out, chunk_samples=chunk) == out
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rec.h5", "whole.h5"]  # parts gone
    with h5py.File(ref) as f, h5py.File(out) as g:
        for name in ("record/contacts/sample", "record/contacts/i", "record/contacts/j",
                     "record/contacts/overlap_code", "record/sample_time", "record/positions/position", "record/positions/time",
                     "record/boundaries/position", "record/boundaries/time",
                     "record/t0/position", "record/t1/position", "record/t0/temperature",
                     "particles/radius", "particles/heat_capacity"):
            np.testing.assert_array_equal(f[name][:], g[name][:], err_msg=name)
        assert g.attrs["conductance_law"] == "yade" and g.attrs["complete"]
    rec = read_recording(out)
    assert rec.complete and rec.T1 is None and rec.n_contact_rows > 1000


def test_bad_parts_are_refused_by_name_and_nothing_is_written(tmp_path, bed):
    X, r, k, cp = bed
    particles, attrs, T0 = whole_recording(tmp_path / "whole.h5", X, r, k, cp)
    out = str(tmp_path / "rec.h5")
    write_parts(out, X, r, particles, attrs, T0, 3)
    part2 = parts.part_name(out, 2)
    with h5py.File(part2, "r+") as f:
        f.attrs["complete"] = False                     # its rank's run died
    with pytest.raises(RecordingError, match=r"rec\.part-2\.h5: incomplete part"):
        parts.merge(out)
    with h5py.File(part2, "r+") as f:
        f.attrs["complete"] = True
        f["local"][0] = f["local"][1]                   # a particle twice, one missing
    with pytest.raises(RecordingError, match="not each of the 300 particles once"):
        parts.merge(out)
    import os
    good = open(part2, "rb").read()
    open(part2, "wb").write(good[:20000])                 # truncated
    with pytest.raises(RecordingError, match=r"rec\.part-2\.h5: not a readable HDF5 file"):
        parts.merge(out)
    os.remove(part2)
    os.symlink(tmp_path / "whole.h5", part2)               # a recording, not a part
    with pytest.raises(RecordingError, match=r"rec\.part-2\.h5: not a part of a recording"):
        parts.merge(out)
    os.remove(part2)
    with pytest.raises(RecordingError, match=r"parts \[0, 1, 3\] on disk"):
        parts.merge(out)
    assert not os.path.exists(out) and not os.path.exists(str(tmp_path / "rec.partial.h5"))


def test_slabs_hold_as_many_spheres_each_in_order_along_the_axis():
    x = np.random.default_rng(1).uniform(size=(1003, 3))
    sub = slabs(x, 4)
    assert sorted(np.bincount(sub)[1:]) == [250, 251, 251, 251]
    z = [x[sub == s, 2] for s in range(1, 5)]
    assert all(a.max() <= b.min() for a, b in zip(z, z[1:]))
    with pytest.raises(ValueError, match="workers"):
        slabs(x, 0)


def test_merge_command_merges_and_refuses_in_one_line(tmp_path, bed, capsys):
    from extrapolate.cli import main
    X, r, k, cp = bed
    out = str(tmp_path / "rec.h5")
    assert main(["merge", out]) == 2                       # no parts yet
    assert "no head part" in capsys.readouterr().err
    particles, attrs, T0 = whole_recording(tmp_path / "whole.h5", X, r, k, cp)
    write_parts(out, X, r, particles, attrs, T0, 2)
    assert main(["merge", out, "--chunk", "0"]) == 2
    assert main(["merge", out, "--keep-parts"]) == 0
    assert read_recording(out).complete and len(parts.part_names(out)) == 3


def test_parts_of_two_runs_are_not_merged(tmp_path, bed):
    """A head of one run beside workers' parts of another (a second run
    stopped after t0 beside an earlier run's parts): refused, naming the
    foreign part; the parts are kept and nothing is written."""
    X, r, k, cp = bed
    particles, attrs, T0 = whole_recording(tmp_path / "single.h5", X, r, k, cp)
    out = tmp_path / "mpi.h5"
    write_parts(out, X, r, particles, attrs, T0, 2, run="earlier")
    os.remove(parts.part_name(str(out), 0))
    parts.write_head(str(out), 3, particles, attrs, X[0] + 0.06, T0, "yade", "later")
    before = sorted(os.listdir(tmp_path))
    with pytest.raises(RecordingError, match=r"part-1.h5: a part of another run than the head"):
        parts.merge(str(out))
    assert sorted(os.listdir(tmp_path)) == before


def test_a_head_with_a_bad_law_is_named(tmp_path, bed):
    X, r, k, cp = bed
    particles, attrs, T0 = whole_recording(tmp_path / "single.h5", X, r, k, cp)
    out = tmp_path / "mpi.h5"
    write_parts(out, X, r, particles, attrs, T0, 2)
    with h5py.File(parts.part_name(str(out), 0), "a") as f:
        f.attrs["conductance_law"] = "hertz"
    with pytest.raises(RecordingError, match=r"part-0.h5: conductance_law 'hertz'"):
        parts.merge(str(out))


def test_a_second_merge_waits_for_the_first_then_merges_or_finds_the_parts_merged(
        tmp_path, bed, wait_for):
    """Two merges in one folder at once: the second (a process) says it
    waits while the first holds the folder's lock (here, the test), and
    merges once it is released; a merge after that refuses in one line
    (the parts merged, the output there)."""
    import fcntl
    import subprocess
    import sys
    X, r, k, cp = bed
    particles, attrs, T0 = whole_recording(tmp_path / "whole.h5", X, r, k, cp)
    os.mkdir(tmp_path / "sub")
    out = str(tmp_path / "sub" / "rec.h5")
    write_parts(out, X, r, particles, attrs, T0, 2)
    fd = os.open(tmp_path / "sub", os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)                       # as a first merge holds it
    second = subprocess.Popen([sys.executable, "-m", "extrapolate", "merge", out],
                              cwd=os.path.dirname(os.path.dirname(__file__)),
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = wait_for(second.stdout.readline, second, "the waiting line")
    assert "another merge runs in" in line and "waiting" in line
    # it waits, writing nothing
    assert sorted(os.listdir(tmp_path / "sub")) == [f"rec.part-{k}.h5" for k in range(3)]
    os.close(fd)
    rest, err = second.communicate(timeout=600)
    assert second.returncode == 0, err
    assert sorted(os.listdir(tmp_path / "sub")) == ["rec.h5"]
    with h5py.File(tmp_path / "whole.h5") as f, h5py.File(out) as g:
        np.testing.assert_array_equal(f["record/contacts/overlap_code"][:],
                                      g["record/contacts/overlap_code"][:])
    with pytest.raises(RecordingError, match=r"no parts of .*rec.h5, which is there"):
        parts.merge(out)


def test_a_merge_onto_a_full_disk_is_one_line_and_keeps_the_parts(tmp_path, bed):
    """The disk fills while the merge writes: exit 2, one line naming the
    output and what the parts hold (no traceback, no segfault), no
    temporary file left, the parts kept."""
    import subprocess
    import sys
    from conftest import small_disk_at
    import shutil
    X, r, k, cp = bed
    particles, attrs, T0 = whole_recording(tmp_path / "whole.h5", X, r, k, cp)
    whole = os.path.getsize(tmp_path / "whole.h5")
    write_parts(str(tmp_path / "rec.h5"), X, r, particles, attrs, T0, 2)
    names = parts.part_names(str(tmp_path / "rec.h5"))
    held = sum(map(os.path.getsize, names))
    disk = small_disk_at(tmp_path, f"{(held + whole) // 1024 + 512}k")
    try:
        out = str(disk / "rec.h5")
        for p in names:
            shutil.copy(p, disk)
        before = sorted(os.listdir(disk))
        free = os.statvfs(disk).f_bavail * os.statvfs(disk).f_frsize
        (disk / "filler").write_bytes(b"\0" * max(0, free - 16384))    # 16 KiB left
        p = subprocess.run([sys.executable, "-m", "extrapolate", "merge", out],
                           cwd=os.path.dirname(os.path.dirname(__file__)),
                           capture_output=True, text=True, timeout=600)
        assert p.returncode == 2, p.stderr
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and "rec.h5: the disk is full" in lines[0], p.stderr
        assert "the parts hold" in lines[0]
        assert sorted(os.listdir(disk)) == sorted(before + ["filler"])
    finally:
        subprocess.run(["umount", str(disk)])
