"""f_ext is the exact optimum: equal to a dense solver, whatever the input order."""
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from extrapolate.method.pairing import cost, groups_of, pair
from extrapolate.files.synthetic import drum_bed


def dense_optimum(x_t1, x_t0):
    r, c = linear_sum_assignment(cdist(x_t0, x_t1))
    f = np.empty(len(r), np.int64)
    f[r] = c
    return f


def case(n, spread, seed):
    """A drum bed at t0 and, at t1, the same bed reshuffled by `spread` radii."""
    rng = np.random.default_rng(seed)
    x0, _ = drum_bed(n, rng=rng)
    x1 = x0 + spread * 0.005 * rng.standard_normal(x0.shape)
    return x1[rng.permutation(n)], x0


@pytest.mark.parametrize("n,spread", [(2000, 0.5), (2000, 3.0), (3000, 1.0)])
def test_equals_dense_assignment(n, spread):
    x1, x0 = case(n, spread, seed=n)
    f = pair(x1, x0)
    ref = dense_optimum(x1, x0)
    np.testing.assert_allclose(cost(f, x1, x0), cost(ref, x1, x0), rtol=1e-12)
    np.testing.assert_array_equal(f, ref)       # no ties in random data


def test_far_moves_still_optimal():
    # whole-bed displacements far beyond the first neighbour lists
    rng = np.random.default_rng(3)
    x0 = rng.random((800, 3))
    x1 = rng.random((800, 3))
    np.testing.assert_allclose(cost(pair(x1, x0), x1, x0),
                               cost(dense_optimum(x1, x0), x1, x0), rtol=1e-12)


def test_shuffled_input_same_pairing():
    x1, x0 = case(1000, 1.0, seed=7)
    f = pair(x1, x0)
    perm = np.random.default_rng(8).permutation(len(x1))
    g = pair(x1[perm], x0)                     # particle perm[q] is row q
    np.testing.assert_array_equal(perm[g], f)


def test_is_permutation_and_identity_when_nothing_moved():
    x1, x0 = case(500, 1.0, seed=1)
    f = pair(x1, x0)
    assert sorted(f) == list(range(500))
    np.testing.assert_array_equal(pair(x0, x0), np.arange(500))


def test_pairs_only_within_groups():
    rng = np.random.default_rng(5)
    x0 = rng.random((400, 3))
    x1 = rng.random((400, 3))
    radius = np.where(np.arange(400) % 3 == 0, 0.004, 0.005)
    material = np.arange(400) % 2
    g = groups_of(radius, material)
    f = pair(x1, x0, groups=g)
    np.testing.assert_array_equal(g[f], g)
    for label in np.unique(g):                 # each group's own optimum
        idx = np.flatnonzero(g == label)
        ref = dense_optimum(x1[idx], x0[idx])
        np.testing.assert_array_equal(f[idx], idx[ref])


def test_coincident_points():
    x = np.zeros((5, 3))
    f = pair(x, x)
    assert sorted(f) == list(range(5))


@pytest.mark.parametrize("x1,x0,match", [
    (np.zeros((3, 2)), np.zeros((3, 3)), "shape"),
    (np.zeros((3, 3)), np.zeros((4, 3)), "differ in shape"),
    (np.full((3, 3), np.nan), np.zeros((3, 3)), "NaN"),
    (np.zeros((3, 3)), np.full((3, 3), np.inf), "NaN or inf"),
])
def test_bad_input(x1, x0, match):
    with pytest.raises(ValueError, match=match):
        pair(x1, x0)
