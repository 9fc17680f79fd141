"""Synthetic drum-like recordings, for tests and benchmarks (no DEM needed).

Particles sit in the lower part of a drum slab; after the period the bed
fills the same region, its particles having exchanged places at random and
moved a little.  Contacts are
pairs of neighbours closer than a contact distance at t0, each lasting a
random number of samples (geometric durations with a given mean, several
collisions per pair); T(t1) is obtained by replaying the contacts with the DEM
scheme, so the file is self-consistent like a real recording.
"""
from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .recording_writer import RecordingWriter


def drum_bed(n, radius=0.005, rng=None, fill=0.4, length_over_radius=10.0):
    """(n, 3) positions, m, of a loose random bed in the lower part of a drum
    (axis z); returns (x, drum_radius)."""
    rng = np.random.default_rng(rng)
    length = length_over_radius * radius
    # bed volume at packing 0.55 equals fill x drum volume
    volume = n * 4 / 3 * np.pi * radius**3 / 0.55
    R = np.sqrt(volume / (fill * np.pi * length))
    x = np.empty((0, 3))
    while len(x) < n:
        m = 3 * n
        p = np.column_stack([rng.uniform(-R, R, m), rng.uniform(-R, R, m),
                             rng.uniform(0, length, m)])
        x = np.vstack([x, p[np.hypot(p[:, 0], p[:, 1]) < R - radius]])
    x = x[np.argsort(x[:, 1])[:n]]          # the lowest n: a bed under gravity
    return x, R


def recording(path, n=500, samples=200, dt=1e-4, sample_every=1, radius=0.005,
              density=2500.0, specific_heat=840.0, conductivity=100.0,
              mean_duration=15.0, coordination=4.0, jitter=0.3,
              conductance=None, thermal=True, rng=0, dtype=np.float64, periods=1,
              wall_temperature=None, wall_conductivity=50.0):
    """Write a synthetic recording to path and return the written arrays.

    n particles, samples contact samples of sample_every DEM steps of dt (s);
    conductance: W/K per contact (default YADE's law for touching spheres,
    2 (k1 + k2) r1 r2 / (r1 + r2) = 2 k r); jitter: random displacement at t1,
    in radii, on top of a random exchange of places.
    dtype: float type of the stored arrays (float32 to test conversion).
    periods: R recorded periods of samples / R samples each, the bed
    exchanging places (and jittering) again at every boundary.
    wall_temperature: K, a wall held at it (None: adiabatic): the particles
    within a radius of the drum's shell touch it at every sample, with the
    conductance of YADE's law against a wall, 2 (k + k_wall) r.
    """
    if samples % periods:
        raise ValueError(f"samples ({samples}) must be a multiple of periods ({periods})")
    rng = np.random.default_rng(rng)
    x0, R = drum_bed(n, radius, rng)
    mass = np.full(n, density * 4 / 3 * np.pi * radius**3)
    C = mass * specific_heat
    h0 = 2 * conductivity * radius if conductance is None else conductance
    # x1: the same bed one period later: particles have swapped places
    # (a permutation) and moved a little (jitter, in radii)
    x1 = x0[rng.permutation(n)] + jitter * radius * rng.standard_normal((n, 3))
    pairs = cKDTree(x0).query_pairs(2.2 * radius, output_type="ndarray")
    pairs = pairs[rng.permutation(len(pairs))[:int(coordination * n / 2)]]
    sample, row_pair = _collision_rows(rng, len(pairs), samples, mean_duration)
    ci, cj = pairs[row_pair, 0].astype(np.int64), pairs[row_pair, 1].astype(np.int64)
    ch = h0 * (1 + 0.01 * rng.standard_normal(len(sample)))
    T0 = np.where(x0[:, 0] < 0, 30.0, 10.0)
    t0 = 1.0
    t1 = t0 + samples * sample_every * dt
    attrs = {"dt": dt, "t0": t0, "t1": t1, "sample_every": sample_every,
             "scene": '{"synthetic": true}', "recorded_periods": periods}
    wall, rows = None, (sample, ci, cj, ch)
    if wall_temperature is not None:
        attrs.update(wall_temperature=float(wall_temperature),
                     wall_conductivity=float(wall_conductivity))
        wall, rows = _wall_rows(x0, R, radius, samples, 2 * (conductivity + wall_conductivity)
                                * radius, rows)
    xb = [x0, x1]          # the state at boundaries 0..R
    for _ in range(periods - 1):
        xb.append(xb[-1][rng.permutation(n)] + jitter * radius * rng.standard_normal((n, 3)))
    x1 = xb[-1]
    particles = {"radius": np.full(n, radius, dtype), "mass": mass.astype(dtype),
                 "body_id": np.arange(n) + 1}
    if thermal:
        particles["heat_capacity"] = C.astype(dtype)
        particles["conductivity"] = np.full(n, conductivity, dtype)
        Tb = _boundary_temperatures(T0, C, rows, samples, periods, sample_every * dt,
                                    wall_temperature)
    _write(path, particles, attrs, xb, samples, (sample, ci, cj, ch), wall,
           Tb if thermal else None, dtype)
    return dict(x0=x0, x1=x1, C=C, sample=sample, i=ci, j=cj, H=ch, T0=T0, xb=xb, wall=wall,
                **({"T1": Tb[-1], "Tb": Tb} if thermal else {}))


def _wall_rows(x0, R, radius, samples, h, rows):
    """The wall's rows (sample, sphere, conductance h W/K, overlap) of the
    spheres of x0 (m) within two radii of the shell of radius R (m), at
    every sample, and the sphere rows `rows` with them: each sample's
    sphere rows, then its wall rows (j = N: the wall's node)."""
    sample, ci, cj, ch = rows
    near = np.flatnonzero(np.hypot(x0[:, 0], x0[:, 1]) > R - 2 * radius)
    ws = np.repeat(np.arange(samples), len(near))
    wh = np.full(len(ws), h)
    wall = (ws, np.tile(near, samples), wh, np.zeros(len(ws)))
    order = np.argsort(np.concatenate([sample, ws]), kind="stable")
    return wall, tuple(np.concatenate(v)[order] for v in (
        (sample, ws), (ci, wall[1]), (cj, np.full(len(ws), len(x0))), (ch, wh)))


def _write(path, particles, attrs, xb, samples, rows, wall, Tb, dtype):
    """The recording at `path`: positions xb (m) and temperatures Tb (K;
    None: motion only) at the boundaries 0..R, the contact rows (sample, i,
    j, conductance W/K) of `samples` samples and the wall rows, in `dtype`."""
    t0, t1, periods = attrs["t0"], attrs["t1"], len(xb) - 1
    w = RecordingWriter(path, particles, attrs, xb[0].astype(dtype),
                        None if Tb is None else Tb[0].astype(dtype), wall=wall is not None)
    if Tb is not None:
        w.add_samples(t0 + np.arange(samples) * attrs["sample_every"] * attrs["dt"], *rows,
                      np.zeros(len(rows[0])), wall)
    for r in range(1, periods):
        w.add_boundary(t0 + r * (t1 - t0) / periods, xb[r].astype(dtype),
                       None if Tb is None else Tb[r].astype(dtype))
    if Tb is not None:
        w.set_t1(xb[-1].astype(dtype), Tb[-1].astype(dtype))
    else:
        w.set_t1(xb[-1].astype(dtype))
    w.close()


def _collision_rows(rng, pairs, samples, mean_duration):
    """(sample, pair) of every contact row of `pairs` pairs over `samples`
    samples, sorted by sample: per pair, alternating gaps and collisions
    with geometric lengths (mean `mean_duration` samples)."""
    m = int(samples / mean_duration) + 8
    gap = rng.geometric(1.0 / mean_duration, (pairs, m))
    gap[:, 0] = rng.integers(0, samples, pairs)        # first contact anywhere
    dur = rng.geometric(1.0 / mean_duration, (pairs, m))
    start = np.cumsum(gap + np.hstack([np.zeros((pairs, 1), int), dur[:, :-1]]), axis=1)
    stop = np.minimum(start + dur, samples)
    ok = start < samples
    pid, start, length = np.nonzero(ok)[0], start[ok], (stop - start)[ok]
    # expand each collision into one row per sample
    row_pair = np.repeat(pid, length)
    offset = np.arange(length.sum()) - np.repeat(np.cumsum(length) - length, length)
    sample = np.repeat(start, length) + offset
    order = np.argsort(sample, kind="stable")
    return sample[order], row_pair[order]


def _boundary_temperatures(T0, C, rows, samples, periods, slot, wall_temperature):
    """[T (K) at boundary r = 0..R]: the rows (sample, i, j, conductance
    W/K) of the first r periods replayed from T0 with the dem scheme, slot
    seconds a sample."""
    from ..method.collisions import build_table
    from ..method.replay import replay
    t_sample, t_i, t_j, t_h = rows
    Tb = [T0]
    for r in range(1, periods + 1):
        kept = t_sample < r * samples // periods
        table = build_table(t_sample[kept], t_i[kept], t_j[kept], t_h[kept], max_slots=1)
        Tb.append(replay(T0, C, table, slot, "dem", wall_temperature)[0])
    return Tb


def _neighbour_pairs(x0, r, want, rng):
    """(P, 2) int, i < j: the pairs of centres x0 (m) closer than the
    distance that gives `want` pairs per particle."""
    # neighbours within d: about 0.55 (d/r)^3 of them in a bed of packing
    # 0.55, fewer near its edges; d tuned on a sample of particles
    n = len(x0)
    tree = cKDTree(x0)
    probe = x0[rng.choice(n, min(n, 5000), replace=False)]
    d = r * (want / 0.55) ** (1 / 3)
    for _ in range(4):
        got = tree.query_ball_point(probe, d, return_length=True).mean() - 1
        d *= (want / got) ** (1 / 3)
    pairs = tree.query_pairs(d, output_type="ndarray").astype(np.int64)
    pairs.sort(axis=1)
    return pairs


def _placed_collisions(stats, P, S, rng):
    """(start, duration, pair) of each collision, sorted by start (samples
    of S): a Poisson count per pair of the measured mean, the measured
    durations scaled to S, one after another with random gaps."""
    k = rng.poisson(stats["collisions_per_pair"], P)
    pid = np.repeat(np.arange(P), k)
    scale = S / stats["samples"]
    dur = np.maximum(1, np.round(rng.choice(stats["durations"], len(pid)) * scale)).astype(np.int64)
    dur = np.minimum(dur, S)
    # keep, per pair, the collisions that fit the period one after another
    first = np.concatenate([[0], np.cumsum(k)[:-1]])
    used = np.cumsum(dur) - np.repeat(np.cumsum(dur)[first - 1] * (first > 0)
                                      if len(dur) else np.zeros(0, np.int64), k)
    fits = used <= S
    pid, dur = pid[fits], dur[fits]
    k = np.bincount(pid, minlength=P)
    free = S - np.bincount(pid, weights=dur, minlength=P).astype(np.int64)
    # the free time of each pair cut into k + 1 random gaps, the first before
    # its first collision
    w = rng.exponential(size=len(pid))
    wsum = np.bincount(pid, weights=w, minlength=P) + rng.exponential(size=P)
    gap = np.floor(free[pid] * w / wsum[pid]).astype(np.int64)
    step = gap + dur
    c = np.cumsum(step)
    first = np.concatenate([[0], np.cumsum(k)[:-1]])
    before = np.repeat(np.where(k > 0, c[np.maximum(first - 1, 0)] * (first > 0), 0), k)
    start = c - before - dur
    order = np.argsort(start, kind="stable")
    return start[order], dur[order], pid[order]


def _block_rows(st, du, pp, s0, s1):
    """(sample, pair) of the rows in samples [s0, s1) of the collisions
    starting at st and lasting du samples (pairs pp), sorted by sample then
    pair."""
    lo, hi = np.maximum(st, s0), np.minimum(st + du, s1)
    live = hi > lo
    lo, hi, pp = lo[live], hi[live], pp[live]
    length = hi - lo
    rp = np.repeat(pp, length)
    sample = np.repeat(lo, length) + np.arange(length.sum()) - np.repeat(
        np.cumsum(length) - length, length)
    o = np.lexsort((rp, sample))
    return sample[o], rp[o]


def contact_statistics(path):
    """What :func:`measured_like` takes from a measured recording: samples
    per period, contacts per particle per sample (coordination), distinct
    pairs met per particle in the period, whole-collision durations
    (samples), and the conductance's mean (W/K) and relative spread."""
    from ..method.collisions import build_table
    from .recording import read_recording
    rec = read_recording(path)
    sample, i, j, h = rec.contacts()
    S = len(rec.sample_time)
    whole = build_table(sample, i, j, h)
    pairs = len(np.unique(i * rec.n + j))
    return {"samples": S, "coordination": 2 * len(sample) / S / rec.n,
            "pairs_per_particle": 2 * pairs / rec.n, "collisions_per_pair": len(whole["i"]) / pairs,
            "durations": whole["slots"].astype(np.int64),
            "conductance": float(h.mean()), "conductance_spread": float(h.std() / h.mean()),
            "radius": float(rec.radius.mean()), "heat_capacity": float(rec.heat_capacity.mean()),
            "dt": rec.dt, "sample_every": rec.sample_every}


def measured_like(path, n, stats, samples=None, rng=0, block_samples=50, progress=None):
    """Write a recording of n particles whose contacts follow a measured
    recording's statistics (:func:`contact_statistics`), without a DEM.

    The bed is :func:`drum_bed`'s; each particle is paired with its
    neighbours out to the distance that gives the measured pairs per
    particle; each pair gets a Poisson number of collisions (the measured
    mean) with durations drawn from the measured ones, placed at random in
    the period without overlapping.  samples: the period's contact samples
    (default the measured count; fewer samples scale the durations, i.e. a
    coarser sampling of the same period).  Rows are generated and written
    `block_samples` samples at a time, so memory holds the collisions, not
    the rows.  T(t1) is set to T(t0) (no DEM to give it): the file serves
    timing and memory, not accuracy.  Returns {rows, pairs, collisions}.
    """
    rng = np.random.default_rng(rng)
    S = int(samples or stats["samples"])
    r = stats["radius"]
    x0, _ = drum_bed(n, r, rng, length_over_radius=max(10.0, n / 400.0))
    pairs = _neighbour_pairs(x0, r, stats["pairs_per_particle"], rng)
    P = len(pairs)
    start, dur, pid = _placed_collisions(stats, P, S, rng)
    longest = int(dur.max()) if len(dur) else 1
    C = np.full(n, stats["heat_capacity"])
    T0 = np.where(x0[:, 0] < np.median(x0[:, 0]), 30.0, 10.0)
    # the same period, sampled every `every` DEM steps
    dt, every = stats["dt"], max(1, round(stats["sample_every"] * stats["samples"] / S))
    t0 = 1.0
    attrs = {"dt": dt, "t0": t0, "t1": t0 + S * every * dt, "sample_every": every,
             "scene": '{"synthetic": "measured_like"}'}
    mass = C / 840.0
    w = RecordingWriter(path, {"radius": np.full(n, r), "mass": mass, "heat_capacity": C,
                               "conductivity": np.full(n, 1.0), "body_id": np.arange(n)},
                        attrs, x0, T0)
    rows = 0
    for s0 in range(0, S, block_samples):
        s1 = min(S, s0 + block_samples)
        a = np.searchsorted(start, s0 - longest, side="left")
        b = np.searchsorted(start, s1, side="left")
        sample, rp = _block_rows(start[a:b], dur[a:b], pid[a:b], s0, s1)
        h = stats["conductance"] * (1 + stats["conductance_spread"] * rng.standard_normal(len(rp)))
        w.add_samples(t0 + np.arange(s0, s1) * every * dt, sample, pairs[rp, 0], pairs[rp, 1],
                      h, np.zeros(len(rp)))
        rows += len(rp)
        if progress:
            progress(s1, S)
    w.set_t1(x0[rng.permutation(n)] + 0.3 * r * rng.standard_normal((n, 3)), T0)
    w.close()
    return {"rows": rows, "pairs": P, "collisions": len(pid)}
