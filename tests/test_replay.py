"""Every replay scheme conserves energy, respects the maximum principle and
stays finite, on ordinary and on hard tables; each matches its own oracle."""
import warnings

import numpy as np
import pytest

from extrapolate.method.collisions import build_table
from extrapolate.method.replay import SCHEMES, replay, scheme as make_scheme

RHO, CP, K = 2500.0, 840.0, 100.0


def capacity(r):
    return RHO * CP * 4 / 3 * np.pi * r**3


def random_table(n, samples, rng, h=1.0, per_sample=None, max_slots=None):
    """Random contacts: per_sample rows a sample among n particles."""
    per_sample = per_sample or n
    s = np.repeat(np.arange(samples), per_sample)
    i = rng.integers(0, n - 1, len(s))
    j = i + 1 + rng.integers(0, n - 1 - i)
    h = h * rng.random(len(s))
    # one row per pair and sample
    key = np.unique(np.column_stack([s, i, j]), axis=0)
    s, i, j = key.T
    return build_table(s, i, j, np.interp(np.arange(len(s)), np.arange(len(h)), h),
                       max_slots=max_slots)


def assert_physical(T_before, T_after, C, rtol=1e-12):
    assert np.all(np.isfinite(T_after))
    span = T_before.max() - T_before.min()
    assert T_after.min() >= T_before.min() - 1e-12 * span
    assert T_after.max() <= T_before.max() + 1e-12 * span
    e0, e1 = C @ T_before, C @ T_after
    assert abs(e1 - e0) <= rtol * abs(e0)


@pytest.fixture(params=list(SCHEMES))
def scheme(request):
    return request.param


class TestEveryScheme:
    """The same physics checks, rerun for every scheme."""

    def run(self, scheme, n=50, samples=100, r=0.005, h=1.0, slot=1e-4, per_sample=None,
            periods=1, seed=0, dtype=np.float64):
        rng = np.random.default_rng(seed)
        C = np.full(n, capacity(r)).astype(dtype)
        T0 = np.where(np.arange(n) < n // 2, 30.0, 10.0).astype(dtype)
        t = random_table(n, samples, rng, h=h, per_sample=per_sample,
                         max_slots=1 if scheme == "dem" else None)
        rp = make_scheme(scheme, C, slot)
        T = T0.astype(np.float64)
        perm = rng.permutation(n)
        for _ in range(periods):
            T = T[perm]                       # the pairing: a permutation a period
            rp.apply(T, t)
        return T0.astype(np.float64), T, C.astype(np.float64), rp

    def test_ordinary(self, scheme):
        T0, T, C, rp = self.run(scheme)
        assert_physical(T0, T, C)
        assert rp.unhonoured == 0
        assert np.ptp(T) < np.ptp(T0)          # heat did flow

    def test_explicit_limit_exceeded(self, scheme):
        # slots so long that m H / C >> 1 (the paper's CFL condition broken)
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            T0, T, C, rp = self.run(scheme, slot=10.0)
        assert_physical(T0, T, C)
        if scheme != "exact":
            assert rp.unhonoured > 0           # and it said so

    def test_huge_conductivity(self, scheme):
        T0, T, C, _ = self.run(scheme, h=1e9)
        assert_physical(T0, T, C)

    def test_tiny_particles(self, scheme):
        T0, T, C, _ = self.run(scheme, r=1e-7)   # C ~ 1e-14 J/K against H ~ 1 W/K
        assert_physical(T0, T, C)

    def test_dozens_of_simultaneous_contacts(self, scheme):
        # particle 0 touches 60 others at every sample
        n, samples = 61, 50
        s = np.repeat(np.arange(samples), n - 1)
        i = np.zeros(len(s), int)
        j = np.tile(np.arange(1, n), samples)
        t = build_table(s, i, j, np.full(len(s), 50.0),
                        max_slots=1 if scheme == "dem" else None)
        C = np.full(n, capacity(0.005))
        T0 = np.full(n, 10.0)
        T0[0] = 30.0
        T, sch = replay(T0, C, t, 1e-3, scheme)
        assert_physical(T0, T, C)
        if scheme == "dem":
            assert sch.unhonoured > 0             # 60 H dt / C > 1: sub-stepped

    def test_zero_area_contacts(self, scheme):
        t = build_table(np.arange(10), np.zeros(10, int), np.ones(10, int), np.zeros(10),
                        max_slots=1 if scheme == "dem" else None)
        T0 = np.array([30.0, 10.0])
        T, _ = replay(T0, np.ones(2), t, 1e-4, scheme)
        np.testing.assert_array_equal(T, T0)

    def test_ten_thousand_periods(self, scheme):
        T0, T, C, _ = self.run(scheme, n=20, samples=10, slot=1e-2, periods=10000)
        assert_physical(T0, T, C, rtol=1e-12)
        np.testing.assert_allclose(T, (C @ T0) / C.sum(), atol=1e-9)   # equilibrium

    def test_float32_input(self, scheme):
        T0, T, C, _ = self.run(scheme, dtype=np.float32)
        assert T.dtype == np.float64
        assert_physical(T0, T, C)


def two_body(h, C1, C2, T1, T2, t):
    """Exact temperatures of two bodies joined by a conductance h (W/K)."""
    rate = h * (1 / C1 + 1 / C2)
    Tm = (C1 * T1 + C2 * T2) / (C1 + C2)
    d = (T1 - T2) * np.exp(-rate * t)
    return Tm + d * C2 / (C1 + C2), Tm - d * C1 / (C1 + C2)


def test_exact_scheme_is_the_two_body_solution():
    C = np.array([1.0, 3.0])
    t = build_table(np.arange(40), np.zeros(40, int), np.ones(40, int), np.full(40, 0.7),
                    max_slots=7)
    T, _ = replay(np.array([30.0, 10.0]), C, t, 0.05, "exact")
    np.testing.assert_allclose(T, two_body(0.7, 1.0, 3.0, 30.0, 10.0, 2.0), rtol=1e-13)


def test_paper_scheme_is_eqs_7_8():
    C = np.array([1.0, 3.0])
    t = build_table(np.arange(4), np.zeros(4, int), np.ones(4, int), np.full(4, 0.7))
    T, _ = replay(np.array([30.0, 10.0]), C, t, 0.05, "paper")
    q = 0.7 * 20.0 * 0.2                       # Q_ij m, J
    np.testing.assert_allclose(T, [30.0 - q / 1.0, 10.0 + q / 3.0], rtol=1e-14)


def test_dem_scheme_converges_to_two_body_solution():
    h, C = 0.7, np.array([1.0, 3.0])
    exact = two_body(h, 1.0, 3.0, 30.0, 10.0, 1.0)
    errors = []
    for steps in (100, 1000):
        t = build_table(np.arange(steps), np.zeros(steps, int), np.ones(steps, int),
                        np.full(steps, h), max_slots=1)
        T, _ = replay(np.array([30.0, 10.0]), C, t, 1.0 / steps, "dem")
        errors.append(np.abs(T - exact).max())
    assert errors[1] < errors[0] / 8           # first order in the step


def test_dem_scheme_is_jacobi_not_sequential():
    # a chain 0-1-2 in one sample: all at once, so particle 2 sees T1 before the update
    t = build_table(np.zeros(2, int), np.array([0, 1]), np.array([1, 2]), np.ones(2), max_slots=1)
    T, _ = replay(np.array([30.0, 10.0, 10.0]), np.ones(3), t, 0.1, "dem")
    np.testing.assert_allclose(T, [28.0, 12.0, 10.0])


def test_dem_needs_one_slot_rows():
    t = build_table(np.arange(3), np.zeros(3, int), np.ones(3, int), np.ones(3))
    with pytest.raises(ValueError, match="one-slot"):
        replay(np.zeros(2), np.ones(2), t, 1.0, "dem")


@pytest.mark.parametrize("args,match", [
    ((np.ones(2), 1.0, "euler"), "unknown scheme"),
    ((np.array([1.0, 0.0]), 1.0, "exact"), "> 0 J/K"),
    ((np.array([1.0, np.nan]), 1.0, "exact"), "finite"),
    ((np.ones(2), 0.0, "exact"), "slot"),
])
def test_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        C, slot, name = args
        make_scheme(name, C, slot)


def test_memory_budget_is_half_of_what_is_available():
    """The replay's default cache: half of MemAvailable, never more than the
    machine has."""
    from extrapolate.files.table_store import memory_budget
    info = {line.split(":")[0]: int(line.split()[1]) * 1024 for line in open("/proc/meminfo")}
    budget = memory_budget()
    assert 0 < budget <= info["MemTotal"] // 2
    assert abs(budget - info["MemAvailable"] // 2) < 0.1 * info["MemTotal"]   # memory moves
    assert memory_budget(0.25) < budget


@pytest.mark.parametrize("name", ["paper", "exact", "dem"])
def test_a_prepared_row_takes_the_bytes_the_cache_counts(name):
    """The cache decides from Scheme.row_bytes whether a table fits in
    memory: it is what a prepared chunk holds per row."""
    sch = make_scheme(name, np.ones(10), 1.0)
    rows = 1000
    chunk = {"i": np.zeros(rows, np.int32), "j": np.ones(rows, np.int32),
             "start": np.arange(rows), "slots": np.ones(rows, np.int32),
             "conductance": np.ones(rows)}
    assert sum(a.nbytes for a in sch.prepare(chunk)) == sch.row_bytes * rows
