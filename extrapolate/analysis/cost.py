"""What accuracy costs on a drum: the DEM seconds of a recording long
enough for an answer within a tolerance (its recorded periods at the
recording's own pace), against the full DEM over a horizon, from the
recording's timings; and on K workers, those periods recorded by K
replicates side by side (``extrapolate replicates``): the wall clock and
the DEM seconds.  Units: s.

The model of K replicates (docs/trust.md section 19): the bed is made
once; each replicate but the first loads it and runs DECORRELATE plain
periods before its t0; the needed periods are shared out, ceil(needed / K)
each, recorded at this recording's pace.  Wall clock: until t0, the
decorrelation, ceil(needed / K) recorded periods.  DEM seconds: until t0,
(K - 1) replicates' start and decorrelation, the needed periods.  The full
DEM runs on one core (a drum below some 10,000 spheres is barely faster
on more: x1.03 at 1,000 spheres with -j2, docs/trust.md section 12).
"""
from __future__ import annotations

import dataclasses

import numpy as np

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
    On `workers` K replicates side by side (the module's model): each
    records `per_worker` periods; `wall_recorded`, s of wall clock until
    the last reaches its t1; `dem_recorded`, s of DEM they all take;
    `gain_wall`, the full DEM's seconds over that wall clock (K = 1: the
    one recording's seconds, and gain).  Seconds NaN where the recording
    has no timings."""
    horizon: int
    tolerance: float
    needed: int
    seconds_recorded: float
    seconds_full: float
    gain: float
    plain: bool
    workers: int = 1
    per_worker: int = 0
    wall_recorded: float = float("nan")
    dem_recorded: float = float("nan")
    gain_wall: float = float("nan")


def cost(attrs, recorded_periods, sampling, horizon, tolerance=TOLERANCE, workers=1):
    """What an answer within `tolerance` (relative: the interval, one
    widened standard error, of the least known heating time) costs over
    `horizon` periods on the drum whose recording has the root attributes
    `attrs`: a :class:`Cost`, its recorded periods from :func:`periods_for`
    (at least R), its DEM seconds until t0 and the recorded periods at this
    recording's pace a period, the full DEM's until t0 and R + horizon
    plain periods (the reference periods' median, or the recorded pace
    where there are none); and on `workers` replicates side by side."""
    until, record, plain, R = timing.dem_seconds(attrs)
    per_recorded = record / R
    measured = bool(np.isfinite(plain))
    plain = plain if measured else per_recorded
    needed = periods_for(sampling, recorded_periods, tolerance)
    spent = until + needed * per_recorded
    full = until + (needed + horizon) * plain
    each = -(-needed // workers)
    # a replicate's own start: loading the bed and setting t0 (the bed's making is paid once)
    start = float(attrs.get("seconds_until_t0", float("nan"))) if workers > 1 else 0.0
    apart = (start + DECORRELATE * plain) if workers > 1 else 0.0
    wall = until + apart + each * per_recorded
    dem = until + (workers - 1) * apart + needed * per_recorded
    return Cost(horizon, tolerance, needed, spent, full, full / spent, measured, workers, each,
                wall, dem, full / wall)
