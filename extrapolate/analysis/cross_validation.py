"""Whether the recorded periods conduct as the flow after them, measured
on the DEM's own fields (docs/trust.md).

The extrapolation assumes that the recorded periods, replayed on the bed
as it is after t1 (each particle in the role of the one the pairing gives
it), conduct heat as the flow after t1 does.  The DEM's field at a
boundary (a recorded one, or a reference one after t1), paired onto the
start of a recorded period and replayed through it, is set against the
DEM's own next period from that field.  The observable is the bed's
temperature variance (heat-capacity weighted): the log of its ratio over
one period is the period's decay.  The bias is relative, (replayed / own
- 1), with its standard error from the spread over the fields.  Fields
replayed through their own table (no pairing) split that bias into the
tables' own part and what a pairing adds (section 17): the conductance
scale that removes the default cycle's share, and what an extrapolation at
a scale keeps of it.
"""
from __future__ import annotations

import copy
import dataclasses
import warnings

import numpy as np

from ..files.pooled import recording_of
from ..files.table_store import scratch
from ..method.extrapolation import Settings
from ..method.pairing import groups_of, pair
from ..observables import has_spread
from ..pipeline.tables import Tables
from .estimators import SIGNIFICANCE, Bias, bias, log_decay, table_effects, table_sampling_error


class PeriodTables:
    """The collision table of each recorded period of `rec` (the
    extrapolation's default settings with the scheme `scheme_name`), built
    in the HDF5 file `file`, the scheme that replays them and their stores,
    and the pairing's groups of the bed."""

    def __init__(self, rec, file, scheme_name="exact", scale=1.0):
        self.rec = rec
        self.tables = Tables(rec, file, key=Settings(scheme=scheme_name).table_key(rec.sample_every))
        self.scheme = self.tables.scheme(scheme_name, scale)
        self.stores = self.tables.stores(self.scheme)
        self.groups = groups_of(rec.radius, rec.material)

    def scaled(self, scale):
        """These tables replayed with every conductance times `scale` (the
        same tables; their scheme and stores anew)."""
        out = copy.copy(self)
        out.scheme = self.tables.scheme(self.scheme.name, scale)
        out.stores = self.tables.stores(out.scheme)
        return out

    def through(self, x, T, q):
        """The field T (K) of particles at x (m), paired onto the start of
        recorded period q and replayed through it: the log decay."""
        f = pair(x, self.rec.boundary_position(q), self.groups)
        start = T[f]                    # role j played by particle f[j]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            end = self.scheme.replay(start, self.stores[q])
        return log_decay(start, end, self.rec.heat_capacity)


#: fewest recorded periods the check from the recording alone runs on
MIN_RECORDED = 4


@dataclasses.dataclass
class CrossCheck:
    """The check from the recorded periods alone (a cross-validation): the
    DEM's field at the start of each recorded period b, paired onto the
    start of every other recorded period q and replayed through it.

    decays : (R, R) log decays of field b through table q (nan for q = b);
    own : (R,) the DEM's own decay of period b, from its field at b.
    bias : the Bias of the replays against the DEM's own periods;
    effects : (R,) each table's decay relative to the mean of the tables,
        on common fields (table q's mean of decays[b, q] / mean_q' decays[b, q'] - 1);
    sampling : the relative standard error of the mean decay of the R
        tables, from their effects (batch means of RECORDED_BATCH tables:
        the correlation of neighbouring periods counted); None below
        2 x RECORDED_BATCH recorded periods."""
    decays: np.ndarray
    own: np.ndarray
    bias: Bias
    effects: np.ndarray
    sampling: float | None


def cross_check(rec, tables, window=None):
    """The CrossCheck of the Recording `rec` (with the DEM's temperatures at
    its boundaries) over the recorded periods `window` (a range; default
    all), `tables` a PeriodTables of rec."""
    window = range(rec.recorded_periods) if window is None else window
    C, R = rec.heat_capacity, len(window)
    decays = np.full((R, R), np.nan)
    own = np.empty(R)
    for a, b in enumerate(window):
        x, T = rec.boundary_position(b), rec.boundary_temperature(b)
        own[a] = log_decay(T, rec.end_temperature(b + 1), C)
        for c, q in enumerate(window):
            if q != b:
                decays[a, c] = tables.through(x, T, q)
    effects = table_effects(decays)
    return CrossCheck(decays, own, bias([row[~np.isnan(row)] for row in decays], own),
                      effects, table_sampling_error(effects))


#: a bias of the cross-validation this large (relative, and significant) is removed by
#: `run --conductance-scale auto`
DEBIAS = 0.10


@dataclasses.dataclass
class Debiased:
    """The conductance scale that removes the default chain's bias, as the
    recording measures it (docs/trust.md section 17): `before`, the Bias of
    the cross-validation (every replay after a pairing); `tables`, the
    replays through their own tables (no pairing) against the DEM's own
    periods, relative (the tables' own part); `pairing`, what a pairing
    adds (the cross replays against the own-table replays, relative to the
    DEM's own decay) and its standard error; `chain`, the default cycle's
    bias a period, tables + pairing x pairings / R (it pairs once a round of
    R periods, and again at each seam of a pooled recording: `pairings`
    a round); `scale`, 1 / (1 + chain) (a decay about proportional to the
    conductances) where `applied` (the cross-validation's bias at least
    DEBIAS and significant), else 1."""
    scale: float
    before: Bias
    tables: float
    pairing: float
    pairing_error: float
    chain: float
    applied: bool
    pairings: int = 1


def debiased(rec, tables):
    """The :class:`Debiased` of the Recording `rec` (its DEM temperatures at
    the recorded boundaries), `tables` its PeriodTables."""
    cc = cross_check(rec, tables)
    R = rec.recorded_periods
    fields = [(rec.boundary_position(b), rec.boundary_temperature(b)) for b in range(R)]
    through_own = np.array([tables.through(x, T, b) for b, (x, T) in enumerate(fields)])
    extra = np.nanmean(cc.decays, axis=1) - through_own        # a pairing's, per field
    own = cc.own.mean()
    pairing = float(extra.mean() / own)
    error = float(extra.std(ddof=1) / np.sqrt(R) / abs(own))
    table_part = float(through_own.mean() / own - 1)
    pairings = 1 + len(rec.seams)             # the wrap, and each seam
    chain = table_part + pairing * pairings / R
    b = cc.bias
    applied = abs(b.bias) >= DEBIAS and abs(b.bias) >= SIGNIFICANCE * b.error
    return Debiased(1 / (1 + chain) if applied else 1.0, b, table_part, pairing, error, chain,
                    applied, pairings)


def debias(recording, scheme_name="exact"):
    """:func:`debiased` of `recording` (a path, paths to pool, or a Recording
    read with its rows); None where it cannot be measured (:func:`bias_measurable`)."""
    rec = recording_of(recording)
    if not bias_measurable(rec):
        return None
    with scratch() as file:
        return debiased(rec, PeriodTables(rec, file, scheme_name))


def bias_measurable(rec):
    """Whether the Recording `rec` gives the pairing's bias: complete,
    MIN_RECORDED recorded periods or more with the DEM's temperatures at
    their boundaries, no wall, a spread at every recorded boundary."""
    if (not rec.complete or rec.T1 is None or rec.inner_T is None or not rec.thermal
            or rec.wall_temperature is not None or rec.recorded_periods < MIN_RECORDED):
        return False
    return all(has_spread(rec.boundary_temperature(r)) for r in range(rec.recorded_periods + 1))


def pairing_bias(rec, tables, scale=1.0, d=None):
    """The default cycle's bias a period as the recording measures it
    (:func:`debiased`; d: it, if known), and what of it an extrapolation at
    conductance `scale` keeps: {"per_pairing", "per_pairing_error",
    "tables", "chain", "chain_error" (relative decays a period; the chain's
    error is a pairing's times the pairings over the R periods of a round), "scale",
    "remaining": (1 + chain) x scale - 1 (a decay about proportional to the
    conductances)}; None where it cannot be measured.  `tables`: rec's
    PeriodTables at scale 1."""
    if not bias_measurable(rec):
        return None
    d = debiased(rec, tables) if d is None else d
    R = rec.recorded_periods
    return {"per_pairing": d.pairing, "per_pairing_error": d.pairing_error, "tables": d.tables,
            "chain": d.chain, "chain_error": d.pairing_error * d.pairings / R,
            "scale": float(scale),
            "remaining": (1 + d.chain) * float(scale) - 1}


#: the numbers of a kept pairing bias (:func:`pairing_bias`)
BIAS_KEYS = ("per_pairing", "per_pairing_error", "tables", "chain", "chain_error", "scale",
             "remaining")


def bias_sigma(b):
    """The relative error a pairing bias (:func:`pairing_bias`) adds to the
    late heating times, one standard deviation: what the scale left of the
    chain's bias and the error of its measure, in quadrature (0 for None)."""
    return 0.0 if b is None else float(np.hypot(b["remaining"], b["chain_error"]))


def measured_bias(recording, scheme_name="exact", scale=1.0):
    """:func:`pairing_bias` of the recording at `recording` (None where it
    cannot be measured)."""
    rec = recording_of(recording)
    if not bias_measurable(rec):
        return None
    with scratch() as file:
        return pairing_bias(rec, PeriodTables(rec, file, scheme_name), scale)
