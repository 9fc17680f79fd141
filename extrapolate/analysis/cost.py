"""What accuracy costs on a drum: the DEM seconds of a recording long
enough for an answer within a tolerance (its recorded periods at the
recording's own pace), against the full DEM over a horizon, from the
recording's timings.  Units: s.
"""
from __future__ import annotations

import numpy as np

from . import timing
from .estimators import TOLERANCE, periods_for


def cost(attrs, recorded_periods, sampling, horizon, tolerance=TOLERANCE):
    """What an answer within `tolerance` (relative: the interval, one
    widened standard error, of the least known heating time) costs over
    `horizon` periods on the drum whose recording has the root attributes
    `attrs`: {"needed": recorded periods
    (:func:`periods_for`, at least R),
    "seconds_recorded": s of DEM (until t0, and the recorded periods at this
    recording's pace a period), "seconds_full": s of the full DEM over the
    horizon (until t0, R + horizon plain periods: the reference periods'
    median, or the recorded pace where there are none), "gain", "plain":
    whether the plain period was measured}; seconds NaN without timings."""
    until, record, plain, R = timing.dem_seconds(attrs)
    per_recorded = record / R
    measured = bool(np.isfinite(plain))
    plain = plain if measured else per_recorded
    needed = periods_for(sampling, recorded_periods, tolerance)
    spent = until + needed * per_recorded
    full = until + (needed + horizon) * plain
    return {"horizon": horizon, "tolerance": tolerance, "needed": needed,
            "seconds_recorded": spent, "seconds_full": full, "gain": full / spent,
            "plain": measured}
