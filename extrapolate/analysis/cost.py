"""What accuracy costs on a drum: the DEM seconds of a recording long
enough for an answer within a tolerance (its recorded periods at the
recording's own pace), against the full DEM over a horizon, from the
recording's timings.  Units: s.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import timing
from .estimators import TOLERANCE, periods_for


@dataclasses.dataclass
class Cost:
    """What an answer within `tolerance` costs over `horizon` periods
    (:func:`cost`): the recorded periods `needed`; `seconds_recorded`, s of
    DEM until t0 and through them; `seconds_full`, s of the full DEM over
    the horizon; `gain`, the second over the first; `plain`, whether a
    plain period was measured (else the recorded pace stands for it).
    Seconds NaN where the recording has no timings."""
    horizon: int
    tolerance: float
    needed: int
    seconds_recorded: float
    seconds_full: float
    gain: float
    plain: bool


def cost(attrs, recorded_periods, sampling, horizon, tolerance=TOLERANCE):
    """What an answer within `tolerance` (relative: the interval, one
    widened standard error, of the least known heating time) costs over
    `horizon` periods on the drum whose recording has the root attributes
    `attrs`: a :class:`Cost`, its recorded periods from :func:`periods_for`
    (at least R), its DEM seconds until t0 and the recorded periods at this
    recording's pace a period, the full DEM's until t0 and R + horizon
    plain periods (the reference periods' median, or the recorded pace
    where there are none)."""
    until, record, plain, R = timing.dem_seconds(attrs)
    per_recorded = record / R
    measured = bool(np.isfinite(plain))
    plain = plain if measured else per_recorded
    needed = periods_for(sampling, recorded_periods, tolerance)
    spent = until + needed * per_recorded
    full = until + (needed + horizon) * plain
    return Cost(horizon, tolerance, needed, spent, full, full / spent, measured)
