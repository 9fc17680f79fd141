"""The analyses' inputs, each file opened once (files.inputs)."""
import collections
import json
import os

import h5py
import numpy as np
import pytest

from extrapolate.cli import main
from extrapolate.errors import FileError
from extrapolate.files.inputs import open_inputs
from test_trust import rigid

FACTORS = np.array([1.0, 1.3, 0.8, 1.1, 0.9, 1.2, 1.0, 0.7])


@pytest.fixture
def files(tmp_path, capsys):
    """A recording of 8 periods with 300 reference periods, a twin of it and
    the default extrapolation of it (which keeps its interval)."""
    rigid(tmp_path / "rec.h5", recorded=8, P=300, factors=FACTORS)
    rigid(tmp_path / "twin.h5", recorded=8, P=300, factors=FACTORS)
    assert main(["run", str(tmp_path / "rec.h5"), "-o", str(tmp_path / "e.h5"), "--periods",
                 "300", "--quiet"]) == 0
    capsys.readouterr()
    return tmp_path


def _counting(monkeypatch):
    """{real path: times h5py opened it} from now on."""
    opened = collections.Counter()
    real = h5py.File.__init__

    def counted(self, name, *args, **kwargs):
        if isinstance(name, (str, os.PathLike)):     # not h5py's own re-wrapping of an id
            opened[os.path.realpath(os.fspath(name))] += 1
        real(self, name, *args, **kwargs)
    monkeypatch.setattr(h5py.File, "__init__", counted)
    return opened


def test_compare_with_a_twin_opens_each_file_once(files, monkeypatch, capsys):
    """`compare REC EXT --twin TWIN --report R`: the recording, the
    extrapolation and the twin are each opened once (the interval is the
    one run kept: no contact row is read); the report is what the loaded
    files give."""
    opened = _counting(monkeypatch)
    assert main(["compare", str(files / "rec.h5"), str(files / "e.h5"), "--twin",
                 str(files / "twin.h5"), "--cells", "8", "--report",
                 str(files / "r.json")]) == 0
    assert dict(opened) == {str(files / n): 1 for n in ("rec.h5", "e.h5", "twin.h5")}
    r = json.loads((files / "r.json").read_text())
    assert r["interval"]["sampling"] and r["envelope"]["twins"] == ["twin"]
    assert set(r["others"]) == {"extrapolated", "twin"}


def test_heating_and_plot_open_each_input_once(files, monkeypatch):
    """plot (the interval kept) opens each file once, as compare does."""
    opened = _counting(monkeypatch)
    assert main(["plot", str(files / "e.h5"), str(files / "rec.h5"), "--twin",
                 str(files / "twin.h5"), "-o", str(files / "p.png")]) == 0
    assert dict(opened) == {str(files / n): 1 for n in ("rec.h5", "e.h5", "twin.h5")}
    assert (files / "p.png").stat().st_size > 0


def test_inputs_are_labelled_and_checked(files):
    """Paths are labelled as the reports label them; an extrapolation of
    another recording, a twin given twice and a file without /periods are
    refused naming the file."""
    one = open_inputs(files / "rec.h5", [files / "e.h5"], [files / "twin.h5"])
    assert list(one.series) == ["extrapolated", "twin"]
    assert one.extrapolation.tables == 8
    assert one.reference.temperature.shape == (301, one.recording.n)
    with h5py.File(files / "e.h5") as f:
        np.testing.assert_array_equal(one.series["extrapolated"].temperature,
                                      f["periods/temperature"][()])
    two = open_inputs(files / "rec.h5", [files / "e.h5", files / "e.h5"],
                      [files / "twin.h5"], reference=False)
    assert list(two.extrapolations) == ["extrapolated1", "extrapolated2"]
    assert two.reference is None
    with pytest.raises(FileError, match="exactly one|one expected"):
        two.extrapolation
    with pytest.raises(FileError, match="made from another recording"):
        open_inputs(files / "twin.h5", [files / "e.h5"], reference=False)
    with pytest.raises(FileError, match="the same DEM run as the twin"):
        open_inputs(files / "rec.h5", [], [files / "twin.h5", files / "twin.h5"])
    with pytest.raises(FileError, match="no /periods"):
        open_inputs(files / "rec.h5", [files / "twin.h5"], own_case=False)
