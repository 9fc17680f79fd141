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

from .recording import RecordingWriter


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
              conductance=None, thermal=True, rng=0, dtype=np.float64):
    """Write a synthetic recording to path and return the written arrays.

    n particles, samples contact samples of sample_every DEM steps of dt (s);
    conductance: W/K per contact (default YADE's law for touching spheres,
    2 (k1 + k2) r1 r2 / (r1 + r2) = 2 k r); jitter: random displacement at t1,
    in radii, on top of a random exchange of places.
    dtype: float type of the stored arrays (float32 to test conversion).
    """
    rng = np.random.default_rng(rng)
    x0, R = drum_bed(n, radius, rng)
    mass = np.full(n, density * 4 / 3 * np.pi * radius**3)
    C = mass * specific_heat
    h0 = 2 * conductivity * radius if conductance is None else conductance
    # x1: the same bed one period later: particles have swapped places
    # (a permutation) and moved a little (jitter, in radii)
    x1 = x0[rng.permutation(n)] + jitter * radius * rng.standard_normal((n, 3))
    tree = cKDTree(x0)
    pairs = tree.query_pairs(2.2 * radius, output_type="ndarray")
    want = int(coordination * n / 2)
    pairs = pairs[rng.permutation(len(pairs))[:want]]
    # per pair, alternating gaps and collisions with geometric lengths (samples)
    m = int(samples / mean_duration) + 8
    gap = rng.geometric(1.0 / mean_duration, (len(pairs), m))
    gap[:, 0] = rng.integers(0, samples, len(pairs))        # first contact anywhere
    dur = rng.geometric(1.0 / mean_duration, (len(pairs), m))
    start = np.cumsum(gap + np.hstack([np.zeros((len(pairs), 1), int), dur[:, :-1]]), axis=1)
    stop = np.minimum(start + dur, samples)
    ok = start < samples
    pid, start, length = np.nonzero(ok)[0], start[ok], (stop - start)[ok]
    # expand each collision into one row per sample
    row_pair = np.repeat(pid, length)
    offset = np.arange(length.sum()) - np.repeat(np.cumsum(length) - length, length)
    sample = np.repeat(start, length) + offset
    order = np.argsort(sample, kind="stable")
    sample, row_pair = sample[order], row_pair[order]
    ci, cj = pairs[row_pair, 0].astype(np.int64), pairs[row_pair, 1].astype(np.int64)
    ch = h0 * (1 + 0.01 * rng.standard_normal(len(sample)))
    T0 = np.where(x0[:, 0] < 0, 30.0, 10.0)
    t0 = 1.0
    t1 = t0 + samples * sample_every * dt
    attrs = {"dt": dt, "t0": t0, "t1": t1, "sample_every": sample_every,
             "scene": '{"synthetic": true}'}
    particles = {"radius": np.full(n, radius, dtype), "mass": mass.astype(dtype),
                 "body_id": np.arange(n) + 1}
    if thermal:
        from .collisions import build_table
        from .replay import replay
        particles["heat_capacity"] = C.astype(dtype)
        particles["conductivity"] = np.full(n, conductivity, dtype)
        table = build_table(sample, ci, cj, ch, max_slots=1)
        T1, _ = replay(T0, C, table, sample_every * dt, "dem")
    w = RecordingWriter(path, particles, attrs, x0.astype(dtype),
                        T0.astype(dtype) if thermal else None)
    if thermal:
        w.add_samples(t0 + np.arange(samples) * sample_every * dt, sample, ci, cj, ch,
                      np.zeros(len(ch)))
        w.set_t1(x1.astype(dtype), T1.astype(dtype))
    else:
        w.set_t1(x1.astype(dtype))
    w.close()
    out = dict(x0=x0, x1=x1, C=C, sample=sample, i=ci, j=cj, H=ch, T0=T0)
    if thermal:
        out["T1"] = T1
    return out
