"""The accuracy/cost study's own logic: grid points, Pareto front, advice."""
import numpy as np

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


def test_points_grouped_by_table_build_the_same_table(tmp_path):
    """Every member of a group, extrapolated on its own, builds the same
    table, and it is the table its settings ask for: pieces no longer than
    the maximum duration (one slot at least; one slot for dem), whole
    collisions without one.  Every point of the grid is in one group."""
    from extrapolate import synthetic
    from extrapolate.extrapolation import Settings, run
    import h5py
    rec = tmp_path / "rec.h5"
    synthetic.recording(rec, n=200, samples=60, rng=2)
    with h5py.File(rec) as f:
        every = int(f.attrs["sample_every"])
    grid = {"sample_factor": (1, 2, 5), "max_duration": (1, 2, 5, 10, None),
            "scheme": ("exact", "dem")}
    groups = study.by_table(study.points(grid), every)
    flat = [p for _, m in groups for p in m]
    assert len(flat) == len(set(flat)) and set(flat) == set(study.points(grid))
    assert len({key for key, _ in groups}) == len(groups) < len(study.points(grid))
    for key, members in groups:
        tables = []
        for k, (n, d, s) in enumerate(members):
            out = tmp_path / f"{k}.h5"
            run(rec, out, Settings(periods=0, sample_factor=n, max_duration=d, scheme=s),
                progress=False)
            with h5py.File(out) as f:
                tables.append({c: f[f"/table/{c}"][()] for c in ("i", "j", "start", "slots",
                                                                  "conductance")})
            longest = tables[-1]["slots"].max() * every * n      # DEM steps
            if s == "dem":
                assert longest == every * n
            elif d is not None:
                assert longest <= max(d, every * n)
            else:
                assert longest > 10 * every * n     # the recording has long collisions
        for t in tables[1:]:
            for c in t:
                np.testing.assert_array_equal(t[c], tables[0][c])
