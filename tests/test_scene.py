"""Scene files: every mistake is refused before any DEM step, naming the key."""
import glob
import os
import tomllib

import pytest

from extrapolate.dem import scene

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TINY = os.path.join(ROOT, "scenes", "tiny.toml")


def tiny():
    with open(TINY, "rb") as f:
        return tomllib.load(f)


@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(ROOT, "scenes", "*.toml"))))
def test_shipped_scenes_are_valid(path):
    s = scene.load(path)
    assert s["derived"]["tau_steps"] > 0
    assert s["derived"]["fill_fraction"] < 0.5        # room to cascade


def test_paper_parameters_in_demo_scene():
    s = scene.load(os.path.join(ROOT, "scenes", "drum.toml"))
    p, w, th = s["particles"], s["wall"], s["thermal"]
    assert (p["radius"], p["friction"], w["friction"], p["rolling_friction"]) == (0.005, 0.3, 0.5, 0.002)
    assert (p["restitution"], p["poisson"], p["young"], p["density"]) == (0.2, 0.3, 1e7, 2500.0)
    assert (th["hot_temperature"], th["cold_temperature"]) == (30.0, 10.0)
    assert (p["specific_heat"], s["drum"]["rotation_period"]) == (840.0, 5.0)
    # the one deviation: 2 W/(m K), not 100, so the hot/cold gap outlives the
    # reference periods (scenes/drum.toml explains)
    assert p["conductivity"] == 2.0


def test_optional_perturbation():
    path = os.path.join(ROOT, "scenes", "tiny.toml")
    assert scene.load(path)["time"]["perturbation"] == 0.0
    assert scene.load(path, {"time.perturbation": 1e-7})["time"]["perturbation"] == 1e-7
    with pytest.raises(scene.SceneError, match="time.perturbation = -1.0 m is out of range"):
        scene.load(path, {"time.perturbation": -1.0})


@pytest.mark.parametrize("edit,match", [
    (lambda s: s["particles"].update(colour="red"), "unknown scene key particles.colour"),
    (lambda s: s.update(extra={}), r"unknown scene section \[extra\]"),
    (lambda s: s["particles"].pop("radius"), r"missing scene key particles.radius \(m\)"),
    (lambda s: s.pop("thermal"), r"missing scene section \[thermal\]"),
    (lambda s: s["particles"].update(count="many"), "must be int"),
    (lambda s: s["particles"].update(radius=-1.0), "particles.radius = -1.0 m is out of range"),
    (lambda s: s["scene"].update(effects=["gravity", "magnetism"]), "unknown effect 'magnetism'"),
    (lambda s: s["thermal"].update(conductance_law="hertz"), "conductance_law"),
    (lambda s: s["time"].update(spin_up=0.5), "at least 1 rotation"),
    (lambda s: s["particles"].update(count=5000), "the fill does not fit the drum"),
    (lambda s: s["drum"].update(length=0.01), "do not fit a drum"),
    (lambda s: s["time"].update(dt=2e-4), "above the DEM stability limit"),
    (lambda s: s["particles"].update(specific_heat=1e-3), "explicit heat-conduction limit"),
])
def test_bad_scene(edit, match):
    s = tiny()
    edit(s)
    with pytest.raises(scene.SceneError, match=match):
        scene.validate(s)


def test_thermal_limit_ignored_without_conduction():
    s = tiny()
    s["particles"]["specific_heat"] = 1e-3
    s["scene"]["effects"] = ["gravity", "rotation"]
    scene.validate(s)


def test_dem_limit_is_a_fraction_of_the_rayleigh_time():
    s = scene.load(TINY)
    assert scene.rayleigh_time(s) == pytest.approx(4.33e-4, rel=0.01)


def test_overrides():
    s = scene.load(TINY, {"particles.count": 100, "scene.effects": ["gravity"]})
    assert s["particles"]["count"] == 100 and s["scene"]["effects"] == ["gravity"]
    with pytest.raises(scene.SceneError, match="unknown scene key"):
        scene.load(TINY, {"particles.colour": 1})
    with pytest.raises(scene.SceneError, match="section.key"):
        scene.load(TINY, {"count": 1})
    assert scene.parse_value("3") == 3 and scene.parse_value('["a"]') == ["a"]
    assert scene.parse_value("1e-4") == 1e-4


def test_lattice_inside_drum_without_overlap():
    import numpy as np
    from scipy.spatial.distance import pdist
    s = scene.load(TINY)
    x = scene.lattice_sites(s)
    r, R, L = s["particles"]["radius"], s["drum"]["radius"], s["drum"]["length"]
    assert pdist(x).min() >= 2 * r
    assert np.hypot(x[:, 0], x[:, 1]).max() + r < R * np.cos(np.pi / s["drum"]["segments"])
    assert x[:, 2].min() > r and x[:, 2].max() < L - r
    assert np.all(np.diff(x[:, 1]) >= -1e-12)          # lowest first


def test_missing_file():
    with pytest.raises(scene.SceneError, match="not found"):
        scene.load("/nonexistent.toml")


def test_the_dem_library_imports_yade_only_when_used():
    """extrapolate.dem and its pure-numpy modules import without YADE; a
    name of a YADE-side module is loaded on first use; an unknown name
    raises AttributeError."""
    import subprocess
    import sys
    code = ("import sys, extrapolate.dem as d, extrapolate.dem.scene, extrapolate.dem.contacts, "
            "extrapolate.dem.wall_contacts\n"
            "assert 'yade' not in sys.modules, 'yade imported'\n"
            "assert 'Recorder' in d.__all__\n"
            "try:\n    d.no_such_name\nexcept AttributeError:\n    print('ok')\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 0 and p.stdout.strip() == "ok", p.stderr
