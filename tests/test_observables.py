"""Observables chaos does not scramble: Lacey's index, fall times, cycles."""
import numpy as np
import pytest

from extrapolate import observables as ob


def grid(n):
    """n x n x 1 particles on a unit-spaced grid, m."""
    g = np.arange(n) - (n - 1) / 2
    X, Y = np.meshgrid(g, g, indexing="ij")
    return np.column_stack([X.ravel(), Y.ravel(), np.zeros(n * n)])


def test_lacey_is_zero_for_a_segregated_bed():
    x = grid(20)
    hot = x[:, 0] < 0
    # cells of 5 x 5 particles, none straddling x = 0
    seeds = grid(4) * 5
    assert ob.lacey(x, hot, seeds) == pytest.approx(0.0, abs=1e-12)


def test_lacey_of_an_evenly_mixed_bed():
    """Every cell holds exactly the bed's hot fraction: s^2 = 0, so the
    index is s0 / (s0 - sr) = 1 / (1 - 1 / n) for n particles per cell."""
    x = grid(20)
    hot = ((x[:, 0] + x[:, 1]) % 2 == 0)             # a checkerboard
    seeds = grid(5) * 4                               # 4 x 4 cells: 8 hot, 8 cold each
    assert ob.lacey(x, hot, seeds) == pytest.approx(1 / (1 - 1 / 16), rel=1e-12)


def test_lacey_of_random_labels_is_near_one():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 1, (20000, 3))
    hot = rng.random(20000) < 0.5
    seeds = x[rng.choice(len(x), 100, replace=False)]
    assert ob.lacey(x, hot, seeds) == pytest.approx(1.0, abs=0.1)
    assert ob.lacey(x, x[:, 0] < 0.5, seeds) < 0.3      # the same cells, segregated


def test_fall_times_of_an_exponential():
    tau = 3.0
    t = np.linspace(0, 20, 20001)
    got = ob.fall_times(t, 7.0 * np.exp(-t / tau))
    for f, when in got.items():
        assert when == pytest.approx(tau * np.log(1 / f), rel=1e-6)
    assert np.isnan(ob.fall_times(t[:10], np.ones(10), (0.5,))[0.5])


def test_cycles_of_a_permutation():
    rng = np.random.default_rng(0)
    lengths = [7, 5, 5, 2, 1]
    labels = rng.permutation(sum(lengths))
    f = np.empty(sum(lengths), int)
    a = 0
    for n in lengths:                                  # each cycle a -> a+1 -> ... -> a
        c = labels[a:a + n]
        f[c] = np.roll(c, -1)
        a += n
    assert ob.cycles(f) == lengths
    assert ob.cycles(np.arange(4)) == [1, 1, 1, 1]


def test_decay_per_period_of_a_two_mode_field():
    k = np.arange(40)
    v = 5.0 * 0.5 ** k + 2.0 * 0.9 ** k          # the fast mode dies out, the slow one stays
    assert ob.decay_per_period(v) == pytest.approx(0.9, rel=1e-4)
    assert np.isnan(ob.decay_per_period([1.0, 0.5]))


def test_second_eigenvalue_of_a_known_map():
    """Relaxation towards the mean at rate a, then a cyclic shift: the
    eigenvalues are 1 (the uniform field) and (1 - a) for every other mode."""
    n, a = 12, 0.3
    period = lambda T: np.roll(T.mean() + (1 - a) * (T - T.mean()), 1)  # noqa: E731
    assert ob.second_eigenvalue(period, n) == pytest.approx(1 - a, rel=1e-10)


def test_segregation_of_size_classes():
    """Labels mixed at random over a disc: each class at the bed's mean
    distance from its centroid (within 5 %); the small ones inside r < 0.5
    and the large outside: their distances over the bed's, known in closed
    form for a uniform disc (mean distance 2/3 R; inner disc of radius R/2:
    1/3 R; the annulus: 7/9 R)."""
    from extrapolate.observables import class_means, segregation, size_labels
    rng = np.random.default_rng(4)
    n = 200000
    rho, phi = np.sqrt(rng.uniform(size=n)), rng.uniform(0, 2 * np.pi, n)
    x = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), rng.uniform(size=n)])
    mixed = size_labels(rng.choice([0.002, 0.004], n))
    assert np.allclose(segregation(x, mixed), 1.0, atol=0.01)
    inner = size_labels(np.where(rho < 0.5, 0.002, 0.004))
    share = 0.25                                      # of a uniform disc inside R/2
    assert segregation(x, inner) == pytest.approx(
        [(1 / 3) / (2 / 3), (7 / 9) / (2 / 3)], rel=0.01)
    assert share * segregation(x, inner)[0] + (1 - share) * segregation(x, inner)[1] \
        == pytest.approx(1.0, rel=0.01)
    T = np.where(inner == 0, 300.0, 280.0)
    assert class_means(T, inner) == [300.0, 280.0]


def test_the_spread_counts_each_particle_as_its_heat_capacity():
    """spread(T, C): a particle of three times the heat capacity counts as
    three (T = 0, 10 K with C = 1, 3 J/K: mean 7.5 K, variance 18.75 K^2);
    a bed of one size is np.std(T) to round-off; boundaries at once."""
    assert ob.spread(np.array([0.0, 10.0]), np.array([1.0, 3.0])) == pytest.approx(
        np.sqrt(18.75), rel=1e-15)
    assert ob.spread(np.array([0.0, 0.0, 0.0, 10.0]), np.ones(4)) == pytest.approx(
        ob.spread(np.array([0.0, 10.0]), np.array([3.0, 1.0])), rel=1e-15)
    rng = np.random.default_rng(5)
    T = rng.uniform(280, 360, (7, 50))
    np.testing.assert_allclose(ob.spread(T, np.full(50, 0.4)), T.std(1), rtol=1e-14)
    C = rng.uniform(0.1, 2.0, 50)
    np.testing.assert_allclose(ob.spread(T, C), [ob.spread(t, C) for t in T], rtol=1e-15)
    assert ob.bed_mean(np.array([0.0, 10.0]), np.array([1.0, 3.0])) == pytest.approx(7.5)


def test_the_gap_is_of_the_group_means_counted_alike():
    T = np.array([[10.0, 20.0, 30.0, 40.0], [12.0, 18.0, 35.0, 35.0]])
    hot = np.array([False, False, True, True])
    np.testing.assert_array_equal(ob.gap(T, hot), [20.0, 20.0])
    assert ob.group_means(T[1], hot) == (35.0, 15.0) and ob.gap(T[1], hot) == 20.0
