"""The accuracy/cost study's own logic: grid points, Pareto front, advice."""
import numpy as np

from extrapolate.analysis import study


def test_points_give_dem_one_point_per_sampling_factor():
    pts = study.points({"sample_factor": (1, 5), "max_duration": (1, 10, None),
                        "scheme": ("exact", "dem")})
    assert len(pts) == len(set(pts)) == 2 * 3 + 2
    assert {(n, d) for g, c, L, n, d, s in pts if s == "dem"} == {(1, None), (5, None)}
    assert {(g, c, L) for g, c, L, *_ in pts} == {(1, "none", 1)}


def test_points_keep_what_the_recording_can_give():
    """Groups longer than the recording, and chains of more tables than
    fit, are left out; a chain over one table is the single-table
    extrapolation."""
    grid = {"sample_factor": (1,), "max_duration": (10,), "scheme": ("exact",),
            "group": (1, 2, 4), "chain": ("none", "random"), "tables": (2, 4)}
    assert {(g, c, L) for g, c, L, *_ in study.points(grid, recorded_periods=4)} == {
        (1, "none", 1), (1, "random", 2), (1, "random", 4), (2, "none", 1), (2, "random", 2),
        (4, "none", 1)}
    assert {(g, c, L) for g, c, L, *_ in study.points(grid, recorded_periods=1)} == {
        (1, "none", 1)}
    del grid["tables"]                 # chains take every table that fits
    assert {(g, c, L) for g, c, L, *_ in study.points(grid, recorded_periods=4)} == {
        (1, "none", 1), (1, "random", 4), (2, "none", 1), (2, "random", 2), (4, "none", 1)}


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
    from extrapolate.files import synthetic
    from extrapolate.method.extrapolation import Settings
    from extrapolate.pipeline.run import run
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
        for k, (_, _, _, n, d, s) in enumerate(members):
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


def _report(dem, ext, twins):
    """A compare_series-like report with std(T) per boundary (k = 0..K)."""
    rows = []
    for k in range(len(dem)):
        b = {"k": k, "full_dem": {"spread": dem[k]}, "e": {"spread": ext[k]}}
        for t, v in twins.items():
            b[t] = {"spread": v[k]}
        rows.append(b)
    return rows


def test_spread_in_twin_spreads_against_a_direct_count():
    """Deviations from the DEM in units of the twins' RMS deviation, the
    twins each measured against the others; inside = within the envelope."""
    rng = np.random.default_rng(1)
    K = 30
    dem = np.linspace(2, 0.2, K + 1)
    twins = {f"twin{k}": dem * (1 + 0.05 * rng.standard_normal(K + 1)) for k in range(1, 5)}
    ext = dem * 1.08
    own, theirs, inside = study.spread_in_twin_spreads(_report(dem, ext, twins), "e",
                                                       list(twins))
    tw = np.array(list(twins.values())).T[1:]
    dev = tw - dem[1:, None]
    assert np.isclose(own, np.mean(np.abs(ext[1:] - dem[1:]) / np.sqrt((dev ** 2).mean(1))))
    loo = [np.mean(np.abs(dev[:, k]) / np.sqrt((np.delete(dev, k, 1) ** 2).mean(1)))
           for k in range(4)]
    assert np.isclose(theirs, max(loo))
    lo, hi = np.minimum(tw.min(1), dem[1:]), np.maximum(tw.max(1), dem[1:])
    assert inside == np.mean((ext[1:] >= lo) & (ext[1:] <= hi))
    assert own > theirs                       # 8 % off, twins 5 % spread
    same, _, _ = study.spread_in_twin_spreads(_report(dem, twins["twin1"], twins), "e",
                                              list(twins))
    assert same < own


def test_recommendation_within_the_dems_spread_is_the_cheapest_inside():
    """The cheapest point of a recording-and-chain inside the spread for
    all its points; a cheaper point inside alone is named as borderline;
    with none inside, the smallest time error."""
    base = {"sample_factor": 1, "max_duration": 10, "scheme": "exact", "dem_seconds_recording": 20.0,
            "seconds_full_dem": 300.0, "spread_mean_spreads": 0.5,
            "spread_twins_mean_spreads": 0.9}
    errors = {f"{n}_t{int(100 * f)}_error": 0.01 for n, f in study.FALLS}
    rows = [dict(base, **errors, pairing_period_s=0.5, chain="random", tables=4, seconds_user=30.0,
                 within_spread=True, sample_factor=1),
            dict(base, **errors, pairing_period_s=0.5, chain="random", tables=4, seconds_user=29.0,
                 within_spread=True, sample_factor=2),
            dict(base, **errors, pairing_period_s=0.25, chain="random", tables=2,
                 seconds_user=21.0, within_spread=True, sample_factor=5),
            dict(base, **errors, pairing_period_s=0.25, chain="random", tables=2,
                 seconds_user=22.0, within_spread=False, sample_factor=10)]
    line = study.recommend_within_spread(rows)
    assert line.startswith("cheapest inside") and "n = 2," in line and "chain random" in line
    assert "borderline" in line and "n = 5," in line
    for r in rows:
        r["within_spread"] = False
    rows[3]["gap_t50_error"] = 0.001
    rows[0]["gap_t25_error"] = rows[1]["gap_t25_error"] = rows[2]["gap_t25_error"] = 0.05
    line = study.recommend_within_spread(rows)
    assert line.startswith("no point") and "n = 10," in line
