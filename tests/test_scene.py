"""Scene files: every mistake is refused before any DEM step, naming the key."""
import copy
import glob
import os
import tomllib

import pytest

from extrapolate.dem import bed_geometry, scene, scene_schema, stability

from conftest import ROOT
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


def test_a_perturbation_is_a_nudge_below_a_hundredth_of_the_smallest_radius():
    """A twin or a replicate moved by 1 % of the smallest radius or more is
    refused before any DEM (a bed moved 1e3 m left the drum in the DEM)."""
    s = tiny()
    s["particles"]["classes"] = [{"radius": 0.004, "fraction": 0.5},
                                 {"radius": 0.006, "fraction": 0.5}]
    s["particles"].pop("radius")
    for at in ("t0", "t1"):
        s["time"].update(perturb_at=at, perturbation=3.96e-5)       # 0.99 % of 0.004 m
        assert scene.validate(copy.deepcopy(s))["time"]["perturbation"] == 3.96e-5
        s["time"]["perturbation"] = 4e-5
        with pytest.raises(scene.SceneError, match=r"time.perturbation = 4e-05 m: .* below 1% "
                           r"of the smallest radius \(0.004 m"):
            scene.validate(copy.deepcopy(s))


@pytest.mark.parametrize("edit,match", [
    (lambda s: s["particles"].update(colour="red"), "unknown scene key particles.colour"),
    (lambda s: s.update(extra={}), r"unknown scene section \[extra\]"),
    (lambda s: s["particles"].pop("radius"), r"missing scene key particles.radius \(m\)"),
    (lambda s: s.pop("thermal"), r"missing scene section \[thermal\]"),
    (lambda s: s["particles"].update(count="many"), "must be int"),
    (lambda s: s["particles"].update(radius=-1.0), "particles.radius = -1.0 m is out of range"),
    (lambda s: s["scene"].update(effects=["gravity", "magnetism"]), "unknown effect 'magnetism'"),
    (lambda s: s["thermal"].update(conductance_law="hertz"), "conductance_law"),
    (lambda s: s["thermal"].update(conductance_law="paper"),
     "YADE's heat engine conducts by yade or kern only"),
    (lambda s: s["time"].update(spin_up=0.5), "at least 1 rotation"),
    (lambda s: s["particles"].update(count=5000), "the fill does not fit the drum"),
    (lambda s: s["drum"].update(length=0.01), "do not fit a drum"),
    (lambda s: s["time"].update(dt=2e-4), "above the DEM stability limit"),
    (lambda s: s["particles"].update(specific_heat=1e-3), "explicit heat-conduction limit"),
    (lambda s: s["time"].update(perturb_at="bed", perturbation=1e-7),
     'time.perturb_at = "bed" makes a replicate: give .* time.decorrelate > 0 periods'),
    (lambda s: s["time"].update(decorrelate=3),
     'time.decorrelate = 3 periods runs a replicate.*give time.perturb_at = "bed"'),
])
def test_bad_scene(edit, match):
    s = tiny()
    edit(s)
    with pytest.raises(scene.SceneError, match=match):
        scene.validate(s)


def test_the_paper_law_is_a_recording_of_overlaps_without_the_heat_engine():
    """thermal.conductance_law = "paper" with conduction refused (YADE's
    engine has no such law); without conduction the scene stands: its
    recording holds the paper law's conductances of the overlaps."""
    s = tiny()
    s["thermal"]["conductance_law"] = "paper"
    s["scene"]["effects"] = ["gravity", "rotation", "rolling_resistance"]
    assert scene.validate(s)["thermal"]["conductance_law"] == "paper"


def test_thermal_limit_ignored_without_conduction():
    s = tiny()
    s["particles"]["specific_heat"] = 1e-3
    s["scene"]["effects"] = ["gravity", "rotation"]
    scene.validate(s)


def test_dem_limit_is_a_fraction_of_the_rayleigh_time():
    s = scene.load(TINY)
    assert stability.rayleigh_time(s) == pytest.approx(4.33e-4, rel=0.01)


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
    x = bed_geometry.lattice_sites(s)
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


# ------------------------------------------------------------------ size mixtures

MIXTURE = os.path.join(ROOT, "scenes", "mixture.toml")


def mixture():
    with open(MIXTURE, "rb") as f:
        return tomllib.load(f)


def test_size_classes_by_volume_and_by_number():
    """Half the volume each at radius ratio 2: eight small spheres per large
    one; by number: the fractions themselves; counts always sum to N."""
    assert scene_schema.size_classes(scene.load(MIXTURE)) == [(0.0025, 800), (0.005, 100)]
    s = mixture()
    s["particles"]["fraction_by"] = "number"
    s["particles"]["count"] = 301
    classes = scene_schema.size_classes(scene.validate(s))
    assert [n for _, n in classes] in ([150, 151], [151, 150])
    assert scene_schema.size_classes(scene.load(TINY)) == [(0.005, 200)]


def test_mixture_fill_is_clear_mixed_and_inside():
    """The random fill of a mixture: every class's count, no two spheres
    closer than a tenth of a radius, every sphere inside the polygonal
    shell and between the end caps, the sizes spread over the whole drum
    (the small ones' mean height within 10 % of the drum radius of the
    large ones'), and the same fill from the same seed."""
    import numpy as np
    from scipy.spatial.distance import pdist, squareform
    s = scene.load(MIXTURE)
    x, r = bed_geometry.fill(s, np.random.default_rng(1))
    assert sorted(np.unique(r, return_counts=True)[1]) == [100, 800]
    d = squareform(pdist(x)) - (r[:, None] + r[None, :])
    np.fill_diagonal(d, np.inf)
    assert d.min() >= 0.1 * r.min()
    R, L = s["drum"]["radius"], s["drum"]["length"]
    assert np.all(np.hypot(x[:, 0], x[:, 1]) + r <= R * np.cos(np.pi / s["drum"]["segments"]))
    assert np.all(x[:, 2] - r > 0) and np.all(x[:, 2] + r < L)
    small, large = r == r.min(), r == r.max()
    assert abs(x[small, 1].mean() - x[large, 1].mean()) < 0.1 * R
    x2, r2 = bed_geometry.fill(s, np.random.default_rng(1))
    assert np.array_equal(x, x2) and np.array_equal(r, r2)


def test_mixture_limits_take_the_smallest_and_largest_size():
    """The DEM step's limit is the small spheres' Rayleigh time, the lattice
    and drum checks the large ones' size, the heat step's the tightest
    class: the same as a one-size scene of the size that sets each."""
    s = scene.load(MIXTURE)
    one = mixture()
    del one["particles"]["classes"], one["particles"]["fraction_by"]
    one["particles"]["radius"] = 0.0025
    one["particles"]["count"] = 100
    small = scene.validate(one)
    assert stability.rayleigh_time(s) == stability.rayleigh_time(small)
    assert scene_schema.radius_range(s) == (0.0025, 0.005)
    # the largest conductance pairs a sphere with the largest class
    assert stability.max_conductance(s, 0.0025) > stability.max_conductance(small)
    s2 = mixture()
    s2["time"]["dt"] = 1e-3                    # far above both limits
    with pytest.raises(scene.SceneError, match="time.dt"):
        scene.validate(s2)


@pytest.mark.parametrize("change, said", [
    (lambda p: p.update(radius=0.005), "radius.*or particles.classes.*not both"),
    (lambda p: p["classes"][0].update(fraction=0.6), "sum to 1.1"),
    (lambda p: p["classes"][1].update(radius=0.0025), "repeat"),
    (lambda p: p["classes"][0].update(radius=-1.0), r"classes\[0\].radius must be"),
    (lambda p: p["classes"][0].update(colour="red"), r"classes\[0\] must be a table"),
    (lambda p: p.update(classes=[{"radius": 0.001 * (k + 1), "fraction": 1 / 17}
                                 for k in range(17)]), "1 to 16 size classes"),
    (lambda p: p.update(count=3), "gets no particle"),
    (lambda p: p.update(fraction_by="mass"), "fraction_by"),
])
def test_bad_size_classes_are_refused(change, said):
    s = mixture()
    change(s["particles"])
    with pytest.raises(scene.SceneError, match=said):
        scene.validate(s)


def test_a_mixture_that_does_not_fit_is_refused():
    """Too many for the drum's volume, or for a loose random fill of it."""
    s = mixture()
    s["particles"]["count"] = 20000
    with pytest.raises(scene.SceneError, match="would fill"):
        scene.validate(s)
    s = mixture()
    s["drum"].update(radius=0.03, length=0.03)
    s["particles"]["count"] = 350             # 79 % of the drum settled: no loose fill
    with pytest.raises(scene.SceneError, match="fill does not fit the drum: .* placed"):
        scene.validate(s)


def test_the_shell_exchange_at_the_recorders_pace_is_stable():
    """The heated shell exchanges once every sample_every steps, with a step
    of sample_every x dt: refused where that step overshoots the wall's
    temperature (C / (2 H_wall)), accepted one step below."""
    s = scene.load(os.path.join(ROOT, "scenes", "kiln.toml"),
                   {"wall.conductivity": 1e4, "time.sample_every": 1})
    C = s["derived"]["heat_capacity"]
    limit = C / (2 * stability.shell_conductance(s))               # s
    n = int(limit / s["time"]["dt"])
    assert scene.load(os.path.join(ROOT, "scenes", "kiln.toml"),
                      {"wall.conductivity": 1e4, "time.sample_every": n})
    with pytest.raises(scene.SceneError, match="time.sample_every = .*explicit limit"):
        scene.load(os.path.join(ROOT, "scenes", "kiln.toml"),
                   {"wall.conductivity": 1e4, "time.sample_every": n + 1})


LIFTERS = os.path.join(ROOT, "scenes", "lifters.toml")


def test_lifter_plates_and_the_fill_around_them():
    """Six plates at 60 degree intervals, each in a plane through the axis,
    from inside the shell to lifter_height from it, along the whole length;
    the fill keeps every sphere clear of them; a scene without lifters has
    none."""
    import numpy as np
    s = scene.load(LIFTERS)
    plates = bed_geometry.lifter_plates(s)
    R, L, h = s["drum"]["radius"], s["drum"]["length"], s["drum"]["lifter_height"]
    assert len(plates) == 6
    for k, p in enumerate(plates):
        angle = np.arctan2(p[:, 1], p[:, 0])
        assert np.allclose(np.cos(angle - 2 * np.pi * k / 6), 1.0)      # one plane
        rho = np.hypot(p[:, 0], p[:, 1])
        assert rho.min() == pytest.approx(R - h) and R * 0.99 < rho.max() < R
        assert sorted(set(p[:, 2])) == [0.0, L]
    x, r = bed_geometry.fill(s, np.random.default_rng(1))
    assert len(x) == s["particles"]["count"] and bed_geometry.clear_of_lifters(x, r, s).all()
    assert not bed_geometry.clear_of_lifters(plates[0][:2].mean(axis=0, keepdims=True), 0.005, s)[0]
    assert bed_geometry.lifter_plates(scene.load(TINY)) == []


@pytest.mark.parametrize("change, said", [
    (lambda d: d.pop("lifters"), "drum.lifter_height without drum.lifters"),
    (lambda d: d.pop("lifter_height"), "missing scene key drum.lifter_height"),
    (lambda d: d.update(lifter_height=0.04), "more than half the drum radius"),
    (lambda d: d.update(lifter_thermal="cold"), "lifter_thermal"),
])
def test_bad_lifters_are_refused(change, said):
    with open(LIFTERS, "rb") as f:
        s = tomllib.load(f)
    change(s["drum"])
    with pytest.raises(scene.SceneError, match=said):
        scene.validate(s)
