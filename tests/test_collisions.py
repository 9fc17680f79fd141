"""The collision table: merging samples into collisions, splitting, sampling."""
import numpy as np
import pytest

from extrapolate.method import collisions
from extrapolate.method.collisions import (build_table, duration_cdf, max_slots_for, sample_offsets,
                                    stream_table)


def one_collision(length, start=3, h=2.0):
    s = np.arange(start, start + length)
    return s, np.zeros(length, int), np.ones(length, int), np.full(length, h)


@pytest.mark.parametrize("max_slots,pieces", [(10, [10, 10, 5]), (20, [20, 5]),
                                              (None, [25]), (25, [25]), (1, [1] * 25)])
def test_split_like_the_paper(max_slots, pieces):
    t = build_table(*one_collision(25), max_slots=max_slots)
    np.testing.assert_array_equal(t["slots"], pieces)
    np.testing.assert_array_equal(t["start"], 3 + np.cumsum([0] + pieces[:-1]))
    np.testing.assert_allclose(t["conductance"], 2.0)


def test_conductance_is_mean_over_piece():
    s, i, j, _ = one_collision(6)
    h = np.arange(6.0)
    t = build_table(s, i, j, h, max_slots=4)
    np.testing.assert_allclose(t["conductance"], [1.5, 4.5])


def test_gap_makes_two_collisions_and_order_of_appearance():
    # pair (0,1) at samples 0-2 and 5-6; pair (2,3) at 1-4; pair (1,4) at 0
    rows = [(0, 0, 1), (0, 1, 4), (1, 0, 1), (1, 2, 3), (2, 0, 1), (2, 2, 3),
            (3, 2, 3), (4, 2, 3), (5, 0, 1), (6, 0, 1)]
    s, i, j = map(np.array, zip(*rows))
    t = build_table(s, i, j, np.ones(len(s)))
    got = list(zip(t["i"], t["j"], t["start"], t["slots"]))
    assert got == [(0, 1, 0, 3), (1, 4, 0, 1), (2, 3, 1, 4), (0, 1, 5, 2)]


def test_sampling_factor_keeps_every_nth_sample():
    s, i, j, h = one_collision(25, start=0)
    t = build_table(s, i, j, h, sample_factor=5)
    # samples 0,5,...,20 kept: one collision of 5 slots of 5 samples each
    assert list(t["slots"]) == [5] and list(t["start"]) == [0]
    # a contact seen only between kept samples vanishes
    t = build_table(np.array([1, 2, 3]), np.zeros(3, int), np.ones(3, int), np.ones(3), sample_factor=5)
    assert len(t["i"]) == 0


def test_shuffled_pairs_within_a_sample_give_same_collisions():
    rng = np.random.default_rng(0)
    rows = [(q, a, a + 1 + b) for q in range(30) for a in range(5) for b in range(2)
            if rng.random() < 0.6]
    s, i, j = map(np.array, zip(*rows))
    h = rng.random(len(s))
    t = build_table(s, i, j, h, max_slots=4)
    perm = np.lexsort((rng.random(len(s)), s))         # reshuffle inside samples
    u = build_table(s[perm], i[perm], j[perm], h[perm], max_slots=4)
    key = lambda t: sorted(zip(t["i"], t["j"], t["start"], t["slots"], np.round(t["conductance"], 12)))
    assert key(t) == key(u)
    assert t["slots"].sum() == len(s)                  # every sample in exactly one piece


def test_max_slots_for_rounds_down_to_whole_slots():
    assert max_slots_for(None, 10) is None
    assert max_slots_for(10, 1) == 10
    assert max_slots_for(25, 10) == 2
    assert max_slots_for(5, 10) == 1
    with pytest.raises(ValueError, match="> 0"):
        max_slots_for(0, 1)


def test_duration_cdf():
    d, F = duration_cdf([1, 3, 3, 10])
    np.testing.assert_array_equal(d, [1, 3, 10])
    np.testing.assert_allclose(F, [0.25, 0.75, 1.0])


@pytest.mark.parametrize("kwargs,match", [
    (dict(sample_factor=0), "sample_factor"), (dict(max_slots=0), "max_slots"),
])
def test_bad_parameters(kwargs, match):
    with pytest.raises(ValueError, match=match):
        build_table(*one_collision(3), **kwargs)


def test_bad_conductance():
    s, i, j, h = one_collision(3)
    with pytest.raises(ValueError, match="finite"):
        build_table(s, i, j, -h)


@pytest.mark.parametrize("sample_factor,max_slots,window", [
    (1, 1, 1), (1, 4, 1), (1, 4, 7), (2, 3, 5), (5, 10, 50), (3, 1, 2), (1, 50, 30)])
def test_streamed_table_equals_whole(sample_factor, max_slots, window):
    """Window by window, with runs carried across windows, the table is the
    one built in memory, row for row."""
    rng = np.random.default_rng(sample_factor * 100 + max_slots)
    samples, pairs = 120, 40
    on = rng.random((samples, pairs)) < 0.6        # pair p in contact at sample s
    on[:, 0] = True                                # one contact lasting the whole period
    s, p = np.nonzero(on)
    order = np.lexsort((rng.random(len(s)), s))   # by sample, DEM order random within
    s, p = s[order], p[order]
    i, j = p % 7, 7 + p
    h = rng.uniform(0.5, 2.0, len(s))
    whole = build_table(s, i, j, h, sample_factor=sample_factor, max_slots=max_slots)
    off = sample_offsets(s, samples, chunk=17)
    parts = list(stream_table(lambda a, b: (s[a:b], i[a:b], j[a:b], h[a:b]), off,
                              sample_factor=sample_factor, max_slots=max_slots, window_rows=window))
    assert len(parts) > 1
    for name in whole:
        got = np.concatenate([t[name] for t in parts])
        np.testing.assert_array_equal(got, whole[name]) if name != "conductance" else \
            np.testing.assert_allclose(got, whole[name], rtol=1e-14)


def test_particle_with_more_partners_than_tracked(monkeypatch):
    """A particle touching 29 others at once: the builder widens its
    per-particle run table and gives the same pieces."""
    rng = np.random.default_rng(1)
    rows = [(q, 0, b) for q in range(60) for b in range(1, 30) if rng.random() < 0.7]
    s, i, j = map(np.array, zip(*rows))
    h = rng.random(len(s))
    ref = build_table(s, i, j, h, max_slots=4)
    monkeypatch.setattr(collisions, "WIDTH", 2)
    got = build_table(s, i, j, h, max_slots=4)
    for k in ref:
        np.testing.assert_array_equal(got[k], ref[k])
    assert ref["slots"].sum() == len(s)
