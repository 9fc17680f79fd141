"""Conductance laws and the scene's pure-numpy geometry, without YADE
(tests/test_yade_drum.py checks the laws against YADE's engine)."""
import math
import os

import numpy as np
import pytest

from extrapolate.method import conductance as laws
from extrapolate.dem import bed_geometry, scene, stability

from conftest import ROOT


def test_lens_is_where_the_spheres_meet():
    """The circle of radius rc at distance x from centre 1 lies on both
    spheres: x^2 + rc^2 = r1^2 and (d - x)^2 + rc^2 = r2^2."""
    rng = np.random.default_rng(0)
    r1, r2 = rng.uniform(1e-3, 1e-2, 200), rng.uniform(1e-3, 1e-2, 200)
    overlap = rng.uniform(0, 0.5, 200) * np.minimum(r1, r2)
    d = r1 + r2 - overlap
    rc2 = laws.lens_radius_squared(r1, r2, overlap)
    x = np.sqrt(r1 ** 2 - rc2)
    np.testing.assert_allclose(x ** 2 + rc2, r1 ** 2, rtol=1e-12)
    np.testing.assert_allclose((d - x) ** 2 + rc2, r2 ** 2, rtol=1e-9)
    assert np.all(rc2 > 0)


def test_laws_are_symmetric_and_scale_with_conductivity():
    rng = np.random.default_rng(1)
    r1, r2 = rng.uniform(1e-3, 1e-2, 50), rng.uniform(1e-3, 1e-2, 50)
    k1, k2 = rng.uniform(0.1, 100, 50), rng.uniform(0.1, 100, 50)
    o = 1e-2 * np.minimum(r1, r2)
    for law in laws.LAWS:
        h = laws.conductance(r1, r2, k1, k2, o, law)
        np.testing.assert_allclose(h, laws.conductance(r2, r1, k2, k1, o, law), rtol=1e-12)
        np.testing.assert_allclose(laws.conductance(r1, r2, 3 * k1, 3 * k2, o, law), 3 * h,
                                   rtol=1e-12)
    # touching spheres: the lens closes, the default law does not
    assert laws.kern(0.005, 0.005, 1.0, 1.0, 0.0) == pytest.approx(0.0, abs=1e-15)
    assert laws.yade(0.005, 0.005, 1.0, 1.0, 0.0) == pytest.approx(2 * 2 * 0.005 / 2)
    with pytest.raises(ValueError, match="unknown conductance law"):
        laws.conductance(1, 1, 1, 1, 0, "hertz")


def test_scene_bound_is_the_law_at_the_largest_overlap():
    s = scene.load(os.path.join(ROOT, "scenes", "tiny.toml"))
    r, k = s["particles"]["radius"], s["particles"]["conductivity"]
    overlaps = np.linspace(0, 2 * r * stability.MAX_RELATIVE_OVERLAP, 50)
    for law in laws.LAWS:
        s["thermal"]["conductance_law"] = law
        assert stability.max_conductance(s) == pytest.approx(
            laws.conductance(r, r, k, k, overlaps, law).max(), rel=1e-12)


def test_outside_drum():
    s = scene.load(os.path.join(ROOT, "scenes", "tiny.toml"))
    R, L = s["drum"]["radius"], s["drum"]["length"]
    x = np.array([[0, 0, L / 2], [0.99 * R, 0, L / 2], [0.8 * R, 0.8 * R, L / 2],
                  [0, 0, -1e-6], [0, 0, L + 1e-6], [np.nan, 0, 0], [0, 0, np.inf]])
    np.testing.assert_array_equal(bed_geometry.outside_drum(x, s),
                                  [False, False, True, True, True, True, True])


def test_rolling_stiffness_follows_its_model():
    """k_r = 2.25 k_n mu_r^2 R*^2 with Hertz k_n = 2 E* sqrt(R* delta):
    quadratic in the rolling friction, linear in Young's modulus, with
    delta = 1e-3 r, R* = r / 2, E* = E / (2 (1 - nu^2))."""
    s = scene.load(os.path.join(ROOT, "scenes", "tiny.toml"))
    p = s["particles"]
    k = stability.rolling_stiffness(s)
    p["rolling_friction"] *= 3
    assert stability.rolling_stiffness(s) == pytest.approx(9 * k, rel=1e-12)
    p["young"] *= 4
    assert stability.rolling_stiffness(s) == pytest.approx(36 * k, rel=1e-12)
    r, E, nu, mu = p["radius"], p["young"], p["poisson"], p["rolling_friction"]
    kn = 2 * E / (2 * (1 - nu ** 2)) * math.sqrt(r / 2 * 1e-3 * r)
    assert stability.rolling_stiffness(s) == pytest.approx(2.25 * kn * mu ** 2 * (r / 2) ** 2,
                                                       rel=1e-12)


def test_the_paper_law_conducts_through_liggghts_contact_area():
    """The paper's law (its Eq. 2) is 4 k1 k2 / (k1 + k2) sqrt(A), A the
    area LIGGGHTS computes from the centres' distance d, -pi/4 (d - r1 -
    r2)(d + r1 - r2)(d - r1 + r2)(d + r1 + r2) / d^2: the lens's pi rc^2;
    for small overlaps about twice Hertz's pi R* overlap; no conductance
    (and no NaN) where a conductivity is 0."""
    rng = np.random.default_rng(2)
    r1, r2 = rng.uniform(1e-3, 1e-2, 300), rng.uniform(1e-3, 1e-2, 300)
    k1, k2 = rng.uniform(0.1, 100, 300), rng.uniform(0.1, 100, 300)
    overlap = rng.uniform(1e-6, 0.3, 300) * np.minimum(r1, r2)
    d = r1 + r2 - overlap
    area = -np.pi / 4 * (d - r1 - r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2) / d ** 2
    np.testing.assert_allclose(laws.paper(r1, r2, k1, k2, overlap),
                               4 * k1 * k2 / (k1 + k2) * np.sqrt(area), rtol=1e-9)
    small = 1e-6 * np.minimum(r1, r2)
    hertz = np.pi * r1 * r2 / (r1 + r2) * small
    np.testing.assert_allclose(np.pi * laws.lens_radius_squared(r1, r2, small), 2 * hertz,
                               rtol=1e-5)
    with np.errstate(all="raise"):
        h = laws.conductance([0.005, 0.005], [0.005, 0.005], [0.0, 0.0], [2.0, 0.0],
                             [1e-5, 1e-5], "paper")
    assert h.tolist() == [0.0, 0.0]


@pytest.mark.parametrize("exponent", [1.5, 1.0])
def test_the_stiffness_factor_is_the_real_overlap_at_the_same_force(exponent):
    """A contact of two like spheres at force F: Hertz's F = 4/3 E* sqrt(R*)
    overlap^1.5 (E* = E / (2 (1 - nu^2))), or a spring F = k overlap with k
    in proportion to E*: the factor turns the soft DEM's overlap into the
    real material's."""
    E_dem, nu_dem, E, nu, R, F = 1e7, 0.3, 7e10, 0.22, 2.5e-3, 0.0128
    star = lambda young, poisson: young / (2 * (1 - poisson ** 2))  # noqa: E731
    if exponent == 1.5:
        depth = lambda young, poisson: (3 * F / (4 * star(young, poisson) * math.sqrt(R))) ** (2 / 3)  # noqa: E731,E501
    else:
        depth = lambda young, poisson: F / (star(young, poisson) * R)  # noqa: E731
    factor = laws.stiffness_factor(E_dem, nu_dem, E, nu, exponent)
    assert factor * depth(E_dem, nu_dem) == pytest.approx(depth(E, nu), rel=1e-12)
    assert laws.stiffness_factor(E, nu, E, nu) == 1.0
