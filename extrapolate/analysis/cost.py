"""What accuracy costs on a drum: the DEM seconds of a recording long
enough for an answer within a tolerance (its recorded periods at the
recording's own pace), against the full DEM over a horizon, from the
recording's timings; and on K workers, those periods recorded by K
replicates side by side (``extrapolate replicates``): the wall clock and
the DEM seconds.  Units: s.

The model (docs/trust.md section 19).  Recorded periods needed: the fewest
whose interval, the jackknife's (falling as 1 / sqrt(R), widened for its
blocks) and the default cycle's pairing bias in quadrature, is within the
tolerance; the cycle pairs once a round and again at each seam, so K
replicates bring K pairings a round: a bias a period of tables + pairing x
K / R (and its error likewise), which sets how far K can go.  Seconds: the
bed is made once; each replicate but the first loads it and runs
DECORRELATE plain periods before its t0 (more with lifters: whole lifter
spacings, dem.bed_geometry.decorrelation); the needed periods are shared
out, ceil(needed / K) each, at the recording's pace.  Wall clock: until
t0, the decorrelation, ceil(needed / K) recorded periods.  DEM seconds:
until t0, (K - 1) replicates' start and decorrelation, the needed periods.
The full DEM runs on one core (a drum below some 10,000 spheres is barely
faster on more: x1.03 at 1,000 spheres with -j2, docs/results.md) from t0
through the answer's t1 and the horizon.
"""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np

from ..dem import bed_geometry
from ..pipeline.replicates import DECORRELATE
from . import timing
from .estimators import TOLERANCE, periods_for


@dataclasses.dataclass
class Cost:
    """What an answer within `tolerance` costs over `horizon` periods
    (:func:`cost`): the recorded periods `needed`; `seconds_recorded`, s of
    DEM until t0 and through them; `seconds_full`, s of the full DEM over
    the horizon; `gain`, the second over the first; `plain`, whether a
    plain period was measured (else the recorded pace stands for it).
    On `workers` K replicates side by side (the module's model): the
    recorded periods `needed_workers`, `per_worker` each; `wall_recorded`,
    s of wall clock until the last reaches its t1; `dem_recorded`, s of DEM
    they all take; `gain_wall`, the full DEM's seconds through the answer's
    t1 and the horizon over that wall clock.  needed None: not within
    reach (the pairing's bias alone is more than the tolerance); seconds
    NaN where the recording has no timings."""
    horizon: int
    tolerance: float
    needed: int | None
    seconds_recorded: float
    seconds_full: float
    gain: float
    plain: bool
    workers: int = 1
    needed_workers: int | None = None
    per_worker: int = 0
    wall_recorded: float = float("nan")
    dem_recorded: float = float("nan")
    gain_wall: float = float("nan")
    decorrelate: int = DECORRELATE


def pairing_error(pairing, workers):
    """A function of R: the relative error the default cycle's pairing bias
    adds to the heating times at R recorded periods made by `workers`
    replicates (pairing: a cross_validation.Debiased, or None: 0), at
    conductance scale 1: its bias a period, tables + pairing x K / R, and
    the error of that, in quadrature (cross_validation.bias_sigma)."""
    if pairing is None:
        return None
    return lambda R: math.hypot(pairing.tables + pairing.pairing * workers / R,
                                pairing.pairing_error * workers / R)


def model(until, per_recorded, plain, start, sampling, recorded_periods, horizon,
          tolerance=TOLERANCE, workers=1, pairing=None, periods=None, decorrelate=DECORRELATE):
    """A :class:`Cost` from numbers: until, s of DEM to t0 (the bed's making
    in it); per_recorded, s a recorded period; plain, s a plain period (NaN:
    per_recorded stands for it); start, s of a replicate's own start from
    the bed (its load and t0); sampling, the relative interval (one widened
    standard error) of the least known heating time from recorded_periods;
    pairing: a cross_validation.Debiased, or None; periods: recorded
    periods in all, given (None: the fewest for the tolerance); decorrelate:
    the plain periods a replicate runs before its t0."""
    measured = bool(np.isfinite(plain))
    plain = plain if measured else per_recorded

    def seconds(K):
        needed = (periods_for(sampling, recorded_periods, tolerance, pairing_error(pairing, K))
                  if periods is None else periods)
        if needed is None:
            return None, 0, float("nan"), float("nan"), float("nan")
        each = -(-needed // K)
        apart = (start + decorrelate * plain) if K > 1 else 0.0
        wall = until + apart + each * per_recorded
        full = until + (each + horizon) * plain
        return needed, each, wall, until + (K - 1) * apart + needed * per_recorded, full
    needed, _, spent, _, full = seconds(1)
    out = Cost(horizon, tolerance, needed, spent, full, full / spent, measured)
    out.workers, out.decorrelate = workers, decorrelate
    out.needed_workers, out.per_worker, out.wall_recorded, out.dem_recorded, full_k = \
        seconds(workers)
    out.gain_wall = full_k / out.wall_recorded
    return out


def cost(attrs, recorded_periods, sampling, horizon, tolerance=TOLERANCE, workers=1,
         pairing=None):
    """What an answer within `tolerance` costs over `horizon` periods on the
    drum whose recording has the root attributes `attrs` (recorded_periods
    of it, pooled or not, give the relative interval `sampling` of the least
    known heating time; pairing, their cross_validation.Debiased or None),
    alone and on `workers` replicates side by side: :func:`model` at this
    recording's pace (its DEM until t0, its recorded periods with their
    recorder, the median of its reference periods)."""
    until, record, plain, R = timing.dem_seconds(attrs)
    start = float(attrs.get("seconds_until_t0", float("nan")))
    try:                        # drum.py's scene: its lifters set the decorrelation
        decorrelate = bed_geometry.decorrelation(json.loads(str(attrs["scene"])), DECORRELATE)
    except (KeyError, TypeError, ValueError):
        decorrelate = DECORRELATE
    return model(until, record / R, plain, start, sampling, recorded_periods, horizon,
                 tolerance, workers, pairing, decorrelate=decorrelate or DECORRELATE)
