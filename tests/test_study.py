"""The accuracy/cost study's own logic: grid points, Pareto front, advice."""
import numpy as np
import pytest

from extrapolate import study


def test_points_give_dem_one_point_per_sampling_factor():
    pts = study.points({"sample_factor": (1, 5), "max_duration": (1, 10, None),
                        "scheme": ("exact", "dem")})
    assert len(pts) == len(set(pts)) == 2 * 3 + 2
    assert {(n, d) for n, d, s in pts if s == "dem"} == {(1, None), (5, None)}


def test_pareto_front_against_brute_force():
    rng = np.random.default_rng(4)
    cost, err = rng.random(300), rng.random(300)
    cost[:20] = cost[20:40]                       # ties in cost
    front = study.pareto(cost, err)
    for k in range(len(cost)):
        dominated = any(cost[m] <= cost[k] and err[m] <= err[k] and
                        (cost[m] < cost[k] or err[m] < err[k]) for m in range(len(cost)))
        assert front[k] == (not dominated)
    assert front.sum() >= 1


def test_recommendation_is_the_cheapest_point_reaching_each_level():
    rows = [{"sample_factor": n, "max_duration": 10, "scheme": "exact", "pairing_period_s": 2.5,
             "eps_rel_mean": e, "seconds_per_rotation": c}
            for n, e, c in ((1, 0.005, 3.0), (2, 0.009, 2.0), (5, 0.02, 1.0), (10, 0.05, 0.5))]
    one, three = study.recommend(rows)
    assert "cheapest: n = 2," in one and "0.90%" in one
    assert "n = 5," in three
    never = study.recommend(rows, levels=(0.001,))[0]
    assert "no measured point" in never and "n = 1," in never
