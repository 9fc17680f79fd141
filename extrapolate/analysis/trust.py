"""Whether the extrapolation of a recording can be trusted: a check a
user can afford, from one DEM run.

The extrapolation assumes that the recorded periods, replayed on the bed
as it is after t1 (each particle in the role of the one the pairing gives
it), conduct heat as the flow after t1 does.  The check measures that on
the DEM's own fields: the DEM's field at each reference boundary
t1 + k tau (a few reference periods of plain DEM, no twins), paired onto
the start of every recorded period and replayed through it, against the
DEM's own next period from that field.  The observable is the bed's
temperature variance (heat-capacity weighted): the log of its ratio over
one period is the period's decay.  The bias is relative, (replayed / own
- 1), with its standard error from the spread over the fields.  A bias
says that the assumption does not hold; it does not say by how much, nor
in which direction, the extrapolation's heating times are off (measured:
docs/trust.md).

The same reference periods give the size of the error that remains where
the assumption holds on average: the flow's decay fluctuates from period
to period, and slowly (a period's decay is correlated with the next
few), so R recorded periods are a sample of it whose mean decay is off
the flow's by about s / sqrt(R), s the relative standard deviation of the
decay of one period, counted over batches of periods long enough to hold
the correlation (:func:`sampling_error`).  The extrapolation repeats that
sample: its late heating times carry that relative error, early or late.
"""
from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np

from ..files.recording import read_recording
from ..files.series import load_series
from ..files.table_store import TableStore, scratch
from ..method.extrapolation import Settings, slot_seconds, write_table
from ..method.pairing import groups_of, pair
from ..method.replay import scheme

#: fewest reference periods the check runs on
MIN_FIELDS = 6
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
    """log of the heat-capacity weighted variance of T1 over that of T0 (K)."""
    def var(T):
        m = C @ T / C.sum()
        return C @ (T - m) ** 2
    return float(np.log(var(T1) / var(T0)))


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


class _Tables:
    """The collision table of each recorded period of `rec` (the
    extrapolation's default settings), in the HDF5 file `file`, and the
    scheme that replays them."""

    def __init__(self, rec, file, scheme_name="exact"):
        self.rec = rec
        self.scheme = scheme(scheme_name, rec.heat_capacity, slot_seconds(rec, 1),
                             rec.wall_temperature)
        key = Settings(scheme=scheme_name).table_key(rec.sample_every)
        self.stores = []
        for q in range(rec.recorded_periods):
            g = file.create_group(f"t{q}")
            write_table(rec, g, *key, span=(q, q + 1))
            self.stores.append(TableStore(g, self.scheme))
        self.groups = groups_of(rec.radius, rec.material)

    def through(self, x, T, q):
        """The field T (K) of particles at x (m), paired onto the start of
        recorded period q and replayed through it: the log decay."""
        f = pair(x, self.rec.boundary_position(q), self.groups)
        start = T[f]                    # role j played by particle f[j]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            end = self.scheme.replay(start, self.stores[q])
        return log_decay(start, end, self.rec.heat_capacity)


def check(recording, scheme_name="exact", max_reference=None):
    """The check of `recording` (a path): {"reference": Bias, "sampling":
    the sampling error of its recorded periods (relative, one standard
    deviation; None with fewer than 2 x BATCH reference periods), "verdict":
    text}.  Needs the DEM's temperatures and at least MIN_FIELDS + 1
    reference boundaries (max_reference: use at most that many)."""
    rec = read_recording(recording)
    if not rec.complete:
        raise ValueError(f"{recording}: incomplete: nothing to check")
    if not rec.thermal or rec.T1 is None:
        raise ValueError(f"{recording}: no temperatures of the DEM after t0 (a recording "
                         "without heat engine): the check compares with the DEM's")
    if rec.wall_temperature is not None:
        raise ValueError(f"{recording}: a wall held at a temperature: the check measures the "
                         "decay of the bed's spread, which the wall feeds (not done yet)")
    ref = load_series(recording) if rec.reference_time is not None else None
    n_ref = 0 if ref is None else min(len(ref.time), max_reference or len(ref.time))
    if n_ref < MIN_FIELDS + 1:
        raise ValueError(f"{recording}: {max(n_ref - 1, 0)} reference periods: the check "
                         f"needs at least {MIN_FIELDS} (time.reference_periods; plain DEM, "
                         "no twins), 20 to resolve a few per cent")
    ref_x, ref_T = ref.position[:n_ref], ref.temperature[:n_ref]
    if not np.ptp(ref_T[0]) > 1e-12 * ref_T[0].max():
        raise ValueError(f"{recording}: the bed is at one temperature at t1 "
                         f"({ref_T[0].max():g} K): its spread has nothing to decay, nothing to check")
    with scratch() as file:
        tables = _Tables(rec, file, scheme_name)
        C = rec.heat_capacity
        own = [log_decay(ref_T[k], ref_T[k + 1], C) for k in range(n_ref - 1)]
        reference = bias([[tables.through(ref_x[k], ref_T[k], q)
                           for q in range(rec.recorded_periods)] for k in range(n_ref - 1)], own)
    sampling = sampling_error(own, rec.recorded_periods)
    return {"reference": reference, "sampling": sampling,
            "verdict": verdict(reference) + "\n" + sampling_verdict(sampling, rec.recorded_periods)}


def sampling_verdict(error, recorded_periods, target=TOLERANCE):
    """One line: how far the heating times can be off from the recorded
    periods' sampling of the flow alone, and how many recorded periods
    would bring that to `target` (relative)."""
    if error is None:
        return (f"the sampling error of the {recorded_periods} recorded periods needs at least "
                f"{2 * BATCH} reference periods")
    needed = math.ceil(recorded_periods * (error / target) ** 2)
    more = (f"about {needed} recorded periods would bring it to {target:.0%}" if needed >
            recorded_periods else f"within {target:.0%}")
    return (f"the {recorded_periods} recorded periods sample the flow's decay to +-{error:.1%} "
            "(one standard deviation, from the reference periods): the extrapolation's late "
            "heating times can be off by about that much, early or late, on top of any bias "
            f"(docs/trust.md, ten recordings: up to 2.2 times it); {more}")


def verdict(b):
    """One line: whether the extrapolation's assumption holds on this drum."""
    v = b.verdict()
    said = {"consistent": f"the assumption holds to within {TOLERANCE:.0%}",
            "undecided": "not resolved: more reference periods would tell"}.get(
        v, f"the recorded periods conduct {v} than the flow after them: the "
           "extrapolation's assumption does not hold here, and its heating times can be off "
           "by more than that, early or late: check them against twins")
    return (f"the DEM's fields after t1, replayed through the recorded periods, decay "
            f"{b.bias:+.1%} +- {b.error:.1%} against the DEM's own next period ({b.count} "
            f"reference periods): {said}")
