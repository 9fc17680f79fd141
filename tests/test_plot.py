"""`extrapolate plot`: the figure draws the answer's own numbers (the
observables of every answer, the band of twice its interval), for any
recording, and writes only whole files."""
import os

import numpy as np
import pytest

from conftest import answer_of
from extrapolate.files.inputs import open_inputs
from extrapolate.analysis import jackknife, plot
from extrapolate.cli import main
from extrapolate.files import synthetic
from extrapolate.files.recording import read_recording
from extrapolate.files.series import load_series
from extrapolate.method.extrapolation import Settings
from extrapolate.pipeline.run import run
from test_trust import CHANGING, rigid




@pytest.fixture(scope="module")
def answered(tmp_path_factory):
    """A rigid bed of 8 recorded periods whose conductances change period
    to period (an interval to draw), its twin, the default extrapolation."""
    d = tmp_path_factory.mktemp("plot")
    rigid(d / "rec.h5", recorded=8, P=300, factors=CHANGING)
    rigid(d / "twin.h5", recorded=8, P=300, factors=CHANGING)
    run(d / "rec.h5", d / "e.h5", Settings(periods=300), progress=False)
    return d


def test_the_figure_draws_the_answers_observables_and_interval(answered):
    """The extrapolation's curves are jackknife.observable over its value at
    t1 on the time after t1; the band at the 50 % level is the answer's
    heating time minus and plus twice its interval; the DEM and the twin
    drawn beside it."""
    d = answered
    p = plot.heating_plot(open_inputs(d / "rec.h5", [d / "e.h5"], [d / "twin.h5"], reference="optional"))
    assert [c.kind for c in p.curves] == ["extrapolation", "dem", "twin"]
    rec = read_recording(d / "rec.h5", rows=False)
    e = load_series(d / "e.h5")
    ext = p.curves[0]
    assert ext.time[0] == 0 and ext.time[-1] == pytest.approx(e.time[-1] - rec.t1, rel=1e-12)
    for name in ("std", "gap"):
        y = jackknife.observable(e.temperature, rec, name)
        np.testing.assert_allclose(ext.observables[name], y / y[0], rtol=1e-12)
    a = answer_of(d / "rec.h5", d / "e.h5")
    t50, half = a.times["std 50%"]
    levels, lo, hi = p.band["std"]
    assert levels[0] == pytest.approx(0.5, rel=1e-12) and levels.min() >= 0.1 * (1 - 1e-12)
    assert levels.min() <= ext.observables["std"].min() * 1.05     # as far as it falls
    assert lo[0] == pytest.approx(t50 - plot.BAND * half, rel=1e-6)
    assert hi[0] == pytest.approx(t50 + plot.BAND * half, rel=1e-6)
    assert np.all(np.diff(lo) > 0) and np.all(hi > lo)      # later as the level falls


def test_the_command_writes_a_whole_figure_from_the_extrapolation_alone(answered, tmp_path,
                                                                       capsys, monkeypatch):
    """Without the recording's path, the one the extrapolation names is
    read; the figure appears whole under its name and nothing else is left."""
    monkeypatch.chdir(answered)                 # the extrapolation names rec.h5 from here
    out = tmp_path / "fig.png"
    assert main(["plot", "e.h5", "--twin", "twin.h5", "-o", str(out)]) == 0
    assert "the interval as a band" in capsys.readouterr().out
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert os.listdir(tmp_path) == ["fig.png"]


@pytest.mark.parametrize("args, said", [
    (["e.h5", "rec.h5", "-o", "fig.jpg"], "ends in .png, .pdf, .svg"),
    (["e.h5", "rec.h5", "-o", "e.h5"], "refusing to write over it"),
    (["e.h5", "rec.h5", "--twin", "twin.h5", "--twin", "twin.h5", "-o", "f.png"], "give each twin once"),
    (["rec.h5", "rec.h5", "-o", "f.png"], "not an extrapolation"),
])
def test_a_bad_plot_is_one_line(answered, capsys, monkeypatch, args, said):
    monkeypatch.chdir(answered)
    before = sorted(os.listdir(answered))
    assert main(["plot", *args]) == 2
    err = capsys.readouterr().err
    assert said in err and len(err.strip().splitlines()) == 1, err
    assert sorted(os.listdir(answered)) == before


def test_a_heated_wall_is_drawn_as_the_bed_towards_the_wall(tmp_path):
    """With a heated wall: the bed's heat-capacity-weighted mean and the
    wall's temperature, and the distance to the wall falling from 1."""
    synthetic.recording(tmp_path / "rec.h5", n=60, samples=40, dt=1e-3, rng=3,
                        wall_temperature=400.0)
    run(tmp_path / "rec.h5", tmp_path / "e.h5", Settings(periods=20), progress=False)
    p = plot.heating_plot(open_inputs(tmp_path / "rec.h5", [tmp_path / "e.h5"], reference="optional"))
    ext = p.curves[0]
    assert set(ext.temperatures) == {"bed mean", "wall"} and set(ext.observables) == {"wall"}
    assert np.all(ext.temperatures["wall"] == 400.0)
    assert ext.observables["wall"][0] == 1 and np.all(np.diff(ext.observables["wall"]) < 0)
    assert p.why                                   # one recorded period: no interval, said
    plot.draw(p, tmp_path / "f.svg")
    assert (tmp_path / "f.svg").read_text().lstrip().startswith("<?xml")
