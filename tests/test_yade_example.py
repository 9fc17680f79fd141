"""A user's own YADE script (examples/hexagonal_drum.py) recorded with the
library extrapolate.dem and extrapolated by the command line, at a small
size: a hexagonal drum of two sphere sizes, the linear contact law, contacts
from YADE's interactions and six heated sides."""
import json
import os

import h5py
import numpy as np
import pytest

from extrapolate.files.recording import read_recording
import conftest
from yade_run import ROOT, needs_yade, yade

pytestmark = [needs_yade, pytest.mark.yade]

EXAMPLE = os.path.join(ROOT, "examples", "hexagonal_drum.py")
SMALL = ("spheres=60", "turns_per_period=0.25", "recorded=2", "reference=2",
         "sample_every=1")           # every step: the recorded period replays exactly


def cli(*args):
    p = conftest.cli(*args)
    assert p.returncode == 0, p.stderr[-3000:]
    return p.stdout


@pytest.fixture(scope="module")
def hexagonal(tmp_path_factory):
    d = tmp_path_factory.mktemp("hexagonal")
    yade(EXAMPLE, f"out={d / 'hex.h5'}", *SMALL)
    yade(EXAMPLE, f"out={d / 'twin.h5'}", "twin=1", *SMALL)
    return d


def test_the_recording_is_yades_heat_engine_and_wall(hexagonal, tmp_path):
    """Two radii, Cundall-Strack, contacts read from YADE's interactions:
    the DEM's sum C T grows by the heat let in through the six sides, to
    round-off; the recorded periods replayed with the dem scheme give
    YADE's T(t1) to 1e-9 K (every contact the engine conducted through,
    with its conductance, is in the file)."""
    rec = hexagonal / "hex.h5"
    with h5py.File(rec) as f:
        C, r = f["/particles/heat_capacity"][()], f["/particles/radius"][()]
        T0, T1 = f["/record/t0/temperature"][()], f["/record/t1/temperature"][()]
        heat = float(f.attrs["dem_wall_heat"])
        engines = json.loads(f.attrs["engines"])
        assert f.attrs["complete"] and f.attrs["wall_temperature"] == 350.0
    assert sorted(set(r)) == [0.004, 0.005]
    assert engines["contact_law"] == "Law2_ScGeom_FrictPhys_CundallStrack"
    assert heat > 0 and abs(C @ T1 - C @ T0 - heat) <= 1e-12 * (C @ T1)
    assert T0.min() == 300.0 and T1.max() <= 350.0
    out = json.loads(cli("run", rec, "--periods", 2, "--scheme", "dem", "-o",
                         tmp_path / "dem.h5", "--quiet"))
    assert out["recorded_period_max_error"] < 1e-9


def test_contacts_from_positions_are_the_interactions(hexagonal, tmp_path):
    """The same drum recorded with contacts from positions (checked against
    YADE's interactions at every flush): the same DEM, the same contact
    rows, overlaps equal to the quantum they are stored to (1e-15 m before
    rounding: the recorder checks that at every flush)."""
    other = tmp_path / "positions.h5"
    yade(EXAMPLE, f"out={other}", "contacts=positions", *SMALL)
    with h5py.File(hexagonal / "hex.h5") as a, h5py.File(other) as b:
        for name in ("/record/t1/temperature", "/reference/temperature", "/record/contacts/i",
                     "/record/contacts/j", "/record/contacts/sample", "/record/wall/i"):
            assert np.array_equal(a[name][()], b[name][()]), name
    a, b = (read_recording(p) for p in (hexagonal / "hex.h5", other))
    overlap = a.overlaps()
    assert len(overlap) > 1000 and a.overlap_quantum == b.overlap_quantum
    assert np.abs(overlap - b.overlaps()).max() <= a.overlap_quantum * (1 + 1e-9)


def test_extrapolated_and_compared_by_the_command_line(hexagonal, tmp_path):
    """The CLI takes the library's recording as it takes drum.py's: the
    extrapolation heats the bed as the DEM does over the reference periods
    (mean temperature within 15 % of the DEM's rise), and heating (the
    comparison for a heated wall) reads it with a twin."""
    rec, twin, ext = hexagonal / "hex.h5", hexagonal / "twin.h5", tmp_path / "ext.h5"
    cli("run", rec, "--periods", 4, "-o", ext, "--quiet")
    heating = tmp_path / "heating.json"
    cli("heating", rec, ext, "--twin", twin, "--report", heating)
    with h5py.File(rec) as f, h5py.File(ext) as e:
        C = f["/particles/heat_capacity"][()]
        start = f["/record/t0/temperature"][()] @ C / C.sum()
        # both at t1 + k tau, k = 0..P
        dem = f["/reference/temperature"][()] @ C / C.sum()
        mean = e["/periods/temperature"][:len(dem)] @ C / C.sum()
    rise = dem[-1] - start
    assert rise > 0.1                                   # K: the bed heats
    assert np.abs(mean - dem).max() < 0.15 * rise
    assert set(json.loads(heating.read_text())) >= {"series"}


def test_bad_settings_refused_before_any_step(tmp_path):
    """An output in a folder that does not exist is refused when the
    Recorder is made, before the DEM's first step."""
    p = yade(EXAMPLE, f"out={tmp_path / 'missing' / 'x.h5'}", *SMALL, check=False)
    assert p.returncode != 0
    assert "does not exist" in p.stderr and "settle" not in p.stdout


NEVER_ERASE = os.path.join(ROOT, "tests", "yade_never_erase.py")


def test_a_law_that_keeps_parted_contacts_is_recorded_from_interactions(tmp_path):
    """Cundall-Strack told never to erase a contact: parted spheres stay
    real interactions (negative overlap) and YADE's engine conducts through
    them.  Contacts from positions would miss them: the Recorder is refused
    when made, saying to record from interactions; from interactions the rows have them, and the
    recorded period replayed with the dem scheme is YADE's T(t1) to 1e-9 K."""
    p = yade(NEVER_ERASE, "positions", tmp_path / "p.h5", check=False)
    assert p.returncode == 1 and "contacts='interactions'" in p.stderr
    assert "settle" not in p.stdout           # refused when the Recorder is made
    assert not (tmp_path / "p.h5").exists()
    rec = tmp_path / "i.h5"
    yade(NEVER_ERASE, "interactions", rec)
    overlap = read_recording(rec).overlaps()
    assert (overlap < 0).sum() > 0.1 * len(overlap)
    out = json.loads(cli("run", rec, "--periods", 1, "--scheme", "dem", "-o", tmp_path / "x.h5",
                         "--quiet"))
    assert out["recorded_period_max_error"] < 1e-9
