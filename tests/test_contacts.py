"""Contacts from positions against every pair, step after step."""
import numpy as np
import pytest

from extrapolate.dem.contacts import ContactFinder


def all_pairs(x, r):
    i, j = np.triu_indices(len(x), 1)
    overlap = r[i] + r[j] - np.linalg.norm(x[j] - x[i], axis=1)
    k = overlap >= 0
    return i[k], j[k], overlap[k]


@pytest.mark.parametrize("skin, move", [(None, 2e-5), (1.0, 1e-4)])
def test_contacts_match_every_pair_while_spheres_wander(skin, move):
    """The default margin with small moves, and the Recorder's at a sample
    every 5 or more steps (one largest radius) with moves five times larger."""
    rng = np.random.default_rng(3)
    n = 400
    r = rng.uniform(0.004, 0.006, n)                   # m, polydisperse
    x = rng.uniform(0, 0.08, (n, 3))                   # dense enough for many contacts
    find = ContactFinder(r, None if skin is None else skin * r.max())
    seen = 0
    for step in range(60):
        # mostly small moves (the list is reused), now and then a jump of one sphere
        x = x + rng.normal(0, move, x.shape)
        if step % 15 == 7:
            x[rng.integers(n)] += 0.01
        got, want = find(x), all_pairs(x, r)
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)
        seen += len(got[0])
    assert seen > 60 * 100                             # contacts were there to find
    assert 1 < find.rebuilds < 60                      # the list was rebuilt, and reused


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="positive"):
        ContactFinder(np.array([0.005, 0.0]))
    with pytest.raises(ValueError, match="skin"):
        ContactFinder(np.full(3, 0.005), skin=0.0)
    with pytest.raises(ValueError, match=r"\(3, 3\)"):
        ContactFinder(np.full(3, 0.005))(np.zeros((2, 3)))


def near_pairs_dense(x, r, skin):
    i, j = np.triu_indices(len(x), 1)
    k = np.linalg.norm(x[j] - x[i], axis=1) <= r[i] + r[j] + skin
    return i[k], j[k]


@pytest.mark.parametrize("n, box", [(1, 0.01), (2, 0.01), (300, 0.05), (300, 50.0),
                                    (3000, 0.2)])
def test_candidate_pairs_are_every_pair_within_reach(n, box):
    """The grid's candidates against every pair, dense and sparse beds (a
    box a thousand times the spheres' reach: the grid's cells widen to stay
    under 8 N + 64), a flat bed, and spheres on a cell's boundary."""
    from extrapolate.dem.contacts import _near_pairs
    rng = np.random.default_rng(n)
    r = rng.uniform(0.004, 0.006, n)
    skin = 0.3 * r.max()
    reach = 2 * r.max() + skin
    beds = [rng.uniform(0, box, (n, 3)), rng.uniform(0, box, (n, 3)) * [1, 1, 0],
            np.round(rng.uniform(0, box, (n, 3)) / reach) * reach]
    for x in beds:
        got, want = _near_pairs(x, r, skin, reach), near_pairs_dense(x, r, skin)
        for a, b in zip(got, want):
            np.testing.assert_array_equal(a, b)
    if n >= 300 and box < 1:                           # pairs were there to find
        assert len(near_pairs_dense(beds[0], r, skin)[0]) > n


def test_positions_that_are_not_finite_are_refused():
    x = np.zeros((3, 3))
    x[1] = [0.1, 0.2, 0.3]
    x[2, 0] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        ContactFinder(np.full(3, 0.005))(x)
