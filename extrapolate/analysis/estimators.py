"""Statistics on arrays that the trust measures are made of: the decay of
the bed's temperature variance over a period, the bias of replayed decays
against the DEM's own with its standard error, the sampling error of a
mean decay from batch means (the correlation between neighbouring periods
counted), the late decay of a cycle, the block jackknife and its widening
for few blocks, and the recorded periods an interval asks for.  Arrays
in, numbers out: no file, no table, no pairing.  Temperatures in K, heat
capacities in J/K; decays are log ratios a period, biases and errors
relative (pure numbers).
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..observables import spread


#: a bias below this (relative, of the decay rate) is taken as none
TOLERANCE = 0.03


#: and one is taken as measured when it is this many standard errors from 0
SIGNIFICANCE = 2.0


#: reference periods per batch in the sampling error
BATCH = 5


@dataclasses.dataclass
class Bias:
    """The decay of the field's variance per period replayed through the
    recorded periods (`replayed`, mean log ratio) against the DEM's own
    (`own`), from `count` fields; bias = replayed / own - 1 and its
    standard error."""
    replayed: float
    own: float
    bias: float
    error: float
    count: int

    def verdict(self):
        """'faster', 'slower', 'consistent' or 'undecided'."""
        if abs(self.bias) >= TOLERANCE and abs(self.bias) >= SIGNIFICANCE * self.error:
            return "faster" if self.bias > 0 else "slower"
        if SIGNIFICANCE * self.error < TOLERANCE:
            return "consistent"
        return "undecided"


def log_decay(T0, T1, C):
    """log of the bed's variance (observables.spread squared) at T1 over that
    at T0 (K), heat capacities C (N,) J/K."""
    return float(2 * np.log(spread(T1, C) / spread(T0, C)))


def bias(replayed, own):
    """A Bias from the decays of the replays of each field (replayed[i]: a
    list, the replays of field i through the recorded periods) and the
    field's own decay own[i]: the mean over the fields of (mean replay -
    own), relative to the mean own decay; its standard error from the
    spread of those differences (a field's replays and its own period
    share the field: their difference is what varies less)."""
    own = np.asarray(own, float)
    per_field = np.array([np.mean(r) for r in replayed])
    d = per_field - own
    o_mean = own.mean()
    err = (d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else np.inf) / abs(o_mean)
    return Bias(float(per_field.mean()), float(o_mean), float(d.mean() / o_mean), float(err),
                len(own))


def sampling_error(own, recorded_periods, batch=BATCH):
    """The relative standard error of the mean decay of `recorded_periods`
    consecutive periods of a flow whose periods decay by `own` (log ratios,
    one per period, consecutive): s / sqrt(R), with s the standard deviation
    of the means of batches of `batch` consecutive periods, times
    sqrt(batch), over the mean decay (batch means: the correlation between
    periods closer than a batch counted).  None with fewer than two batches."""
    own = np.asarray(own, float)
    n = len(own) // batch
    if n < 2:
        return None
    means = own[:n * batch].reshape(n, batch).mean(1)
    s = means.std(ddof=1) * np.sqrt(batch) / abs(own.mean())
    return float(s / np.sqrt(recorded_periods))


#: recorded periods per batch of its sampling error
RECORDED_BATCH = 2


def table_effects(decays):
    """(R,) each table's decay relative to the tables' mean on common
    fields: decays (R, R), field b (rows) through table q (columns), nan
    where a field is not replayed (its own table)."""
    field_mean = np.nanmean(decays, axis=1, keepdims=True)
    return np.nanmean(decays / field_mean - 1, axis=0)


def table_sampling_error(effects, batch=RECORDED_BATCH):
    """The relative standard error of the mean decay of the tables whose
    effects (relative, in recorded order) are `effects`: the standard
    deviation of batch means of `batch` consecutive tables times
    sqrt(batch), over sqrt(R); None with fewer than two batches."""
    effects = np.asarray(effects, float)
    n = len(effects) // batch
    if n < 2:
        return None
    means = effects[:n * batch].reshape(n, batch).mean(1)
    return float(means.std(ddof=1) * np.sqrt(batch) / np.sqrt(len(effects)))


#: the first periods of a cycle left out of its late decay
JACKKNIFE_SKIP = 8


def late_decay(y, skip=JACKKNIFE_SKIP, cycle=None):
    """The decay rate of log y per boundary (y: an observable, one value a
    period boundary) after the first `skip`: over whole rounds of a cycle
    of `cycle` periods (as many as fit), or fitted by a line (cycle None,
    or not one round)."""
    y = np.log(np.asarray(y, float))
    rounds = 0 if cycle is None else (len(y) - 1 - skip) // cycle
    if rounds:
        end = skip + rounds * cycle
        return float((y[end] - y[skip]) / (end - skip))
    return float(np.polyfit(np.arange(skip, len(y)), y[skip:], 1)[0])


#: recorded periods per block left out by the jackknife of the interval
JACKKNIFE_BLOCK = 2


def block_jackknife(window, block, statistic):
    """The jackknife of statistic(kept) ((M,) values of the recorded
    periods `kept`) over blocks of `block` consecutive periods of `window`
    left out in turn: (whole (M,), relative standard errors (M,), NaN where
    a left-out value is NaN; None with fewer than two blocks)."""
    window = list(window)
    whole = np.asarray(statistic(window), float)
    n = len(window) // block
    if n < 2:
        return whole, None
    left = np.array([statistic(window[:k * block] + window[(k + 1) * block:]) for k in range(n)])
    se = np.sqrt((n - 1) / n * np.sum((left - left.mean(0)) ** 2, axis=0))
    return whole, se / np.abs(whole)


#: the most recorded periods :func:`periods_for` looks for
MAX_PERIODS_FOR = 10 ** 6


def periods_for(sigma, recorded_periods, target, bias=None):
    """The recorded periods (at least `recorded_periods`) whose interval
    would be `target` (relative), from the interval `sigma` of
    `recorded_periods` (widened, :func:`widening`): the standard error
    falls as 1 / sqrt(R), the widening with the blocks' number.  bias: a
    function of R, the relative error the pairing's bias adds there (in
    quadrature, as the answer's interval holds it), or None; None where no
    R up to MAX_PERIODS_FOR reaches the target."""
    raw = sigma / widening(recorded_periods // JACKKNIFE_BLOCK)

    def interval(R):
        jack = raw * math.sqrt(recorded_periods / R) * widening(R // JACKKNIFE_BLOCK)
        return jack if bias is None else math.hypot(jack, bias(R))
    R = max(recorded_periods, math.ceil(recorded_periods * (raw / target) ** 2))
    while interval(R) > target:
        if R > MAX_PERIODS_FOR:
            return None
        R = math.ceil(R * 1.05) + 1
    return R


def widening(blocks):
    """The factor on a jackknife's standard error from `blocks` blocks that
    makes twice it the 95 % interval of Student's t with blocks - 1 degrees
    of freedom (1.18 with 8 blocks, 1.59 with 4, 6.4 with 2): an error
    estimated from few blocks is itself uncertain."""
    from scipy.stats import t
    return float(t.ppf(0.975, blocks - 1) / 2)
