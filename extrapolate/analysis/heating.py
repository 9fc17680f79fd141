"""A bed heated through its shell: the observables chaos does not scramble.

For a drum whose shell is held at T_w (scene effect ``wall_conduction``) and
whose bed starts uniform, what a user asks is how fast the bed heats: its
mean temperature and spread against time, and the times the mean takes to
cover 50 and 90 % of the way from its start to T_w.  These are compared
between the full DEM, its twins and extrapolations of its recording, each
series from t0 (the DEM's own boundaries up to t1, then its reference
periods or the extrapolated periods).  Units: s, K.
"""
from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np

from ..errors import FileError
from ..observables import REACH_FRACTIONS, bed_mean, inside, reach_times, spread
from . import timing
from .jackknife import interval
from .trust import no_interval


#: what the heating report's times are measured from
TIME_AXIS = "s of the DEM's clock: the wall heats the bed from t0"


@dataclasses.dataclass
class Heating:
    """What :func:`report` measured: the wall's and the bed's start
    temperature (K, the bed's heat-capacity-weighted mean at t0), the
    fractions of the way to the wall whose times are given, t0 and t1 (s),
    and {label: series} (``full_dem``, ``twin1``..., ``extrapolated
    (CHAIN)``), each JSON-ready but its ``cost`` (a
    :class:`~extrapolate.analysis.timing.Timing` or None): its file, time
    (s), mean and spread (K) at each boundary from t0, its ``reach`` times
    (s, NaN: not reached), its peak spread; the others' largest distance of
    the mean from the DEM's; each extrapolation's ``inside`` and
    ``interval``.  ``as_json()``: what ``heating --report`` writes."""
    recording: str
    wall_temperature: float
    start_temperature: float
    fractions: list
    series: dict
    t0: float
    t1: float

    def as_json(self):
        """The report as ``heating --report`` writes it."""
        series = {k: {**v, "cost": v["cost"].as_json()} if v.get("cost") is not None else v
                  for k, v in self.series.items()}
        return {"recording": self.recording, "wall_temperature": self.wall_temperature,
                "start_temperature": self.start_temperature, "fractions": self.fractions,
                "series": series, "time_axis": TIME_AXIS, "t0": self.t0, "t1": self.t1}

    @classmethod
    def from_json(cls, d):
        """The Heating of a report as :meth:`as_json` made it (loaded)."""
        series = {k: {**v, "cost": timing.Timing(**v["cost"])} if v.get("cost") is not None
                  else v for k, v in d["series"].items()}
        return cls(d["recording"], d["wall_temperature"], d["start_temperature"],
                   d["fractions"], series, d["t0"], d["t1"])


def curves(T, heat_capacity):
    """(mean, spread): the bed's mean temperature and spread at each
    boundary (observables.bed_mean and spread, heat-capacity weighted);
    T (B, N) K."""
    return bed_mean(T, heat_capacity), spread(T, heat_capacity)


def _prefix(rec):
    """The DEM's boundaries from t0 to before t1: (times, T)."""
    R = rec.recorded_periods
    return (rec.t0 + rec.tau * np.arange(R),
            np.array([rec.boundary_temperature(r) for r in range(R)]))


def report(inputs, periods=100):
    """The heating of the DEM (inputs.recording, with its reference
    periods), its twins and each extrapolation of it (loaded files,
    :func:`~extrapolate.files.inputs.open_inputs`): curves, times to
    REACH_FRACTIONS of the wall temperature, whether each extrapolation's time
    lies within the range of the DEM and its twins, and the cost table of
    each."""
    rec = inputs.recording
    if rec.wall_temperature is None:
        raise FileError(f"{rec.path}: no wall temperature (a scene without "
                        "wall_conduction): nothing heats the bed")
    start = float(bed_mean(rec.own_T0, rec.heat_capacity))
    t_pre, T_pre = _prefix(rec)
    out = Heating(rec.path, rec.wall_temperature, start, list(REACH_FRACTIONS), {}, rec.t0,
                  rec.t1)
    twins = list(inputs.twins.values())
    extrapolated = list(inputs.extrapolations.values())
    dem_labels = ["full_dem"] + [f"twin{k + 1}" for k in range(len(twins))]
    ext_labels = []
    for e in extrapolated:
        label = f"extrapolated ({e.attrs.get('chain', 'none')})"
        ext_labels.append(label if label not in ext_labels else f"{label} {len(ext_labels) + 1}")
    series = [inputs.reference, *twins, *(e.boundaries for e in extrapolated)]
    for label, s in zip(dem_labels + ext_labels, series):
        t = np.concatenate([t_pre, s.time])
        mean, spread = curves(np.vstack([T_pre, s.temperature]), rec.heat_capacity)
        out.series[label] = {"file": s.path, "time": t.tolist(), "mean": mean.tolist(),
                             "spread": spread.tolist(),
                             "reach": reach_times(t, mean, rec.wall_temperature, REACH_FRACTIONS),
                             "peak_spread_K": float(spread.max()),
                             "peak_spread_time": float(t[np.argmax(spread)])}
    ref = out.series["full_dem"]
    for label in dem_labels[1:] + ext_labels:
        d = out.series[label]
        n = min(len(ref["mean"]), len(d["mean"]))
        # the mean's largest distance from the DEM's over the common boundaries
        d["max_mean_error_K"] = float(np.max(np.abs(np.subtract(d["mean"][:n], ref["mean"][:n]))))
    later = (lambda v: np.inf if np.isnan(v) else v)    # not reached: after the series' end
    the_interval = functools.cache(lambda: interval(rec))   # the recording's: one for all
    for label, x in zip(ext_labels, extrapolated):
        e = out.series[label]
        got = {f: [later(out.series[k]["reach"][f]) for k in dem_labels] for f in REACH_FRACTIONS}
        e["inside"] = {f: bool(inside(later(e["reach"][f]), got[f])) for f in REACH_FRACTIONS}
        e["interval"] = _interval(the_interval, x, rec, e["reach"], got)
        try:
            e["cost"] = timing.table(inputs.attrs, x.attrs, periods, (rec.path, x.path),
                                     inputs.replicates)
        except timing.NoTiming as err:           # optional in the data contract
            e["cost"] = None
            warnings.warn(f"no cost table for {label}: {err}", stacklevel=2)
    return out


def _interval(recording_interval, extrapolated, rec, reach, dem):
    """{"sampling": relative (None: not measured, see "why"), "half": {f:
    s, one widened standard error of the reach time after t1}, "mean_inside":
    {f: whether the DEM and twins' mean reach time is inside +-2 sigma
    widened by its standard error}}.  reach: the extrapolation's reach
    times (s from t0); dem: {f: the DEM's and twins' (inf: not reached)};
    recording_interval(): jackknife.interval of the recording."""
    why = no_interval(rec, extrapolated.attrs, extrapolated.tables)
    iv = recording_interval() if why is None else None
    # the mean covers the fraction f of the way when its distance to the wall falls to 1 - f
    sigma = {f: (iv or {}).get(f"wall {1 - f:.0%}", (None, None))[1] for f in REACH_FRACTIONS}
    if all(v is None for v in sigma.values()):
        return {"sampling": None, "why": why or "the interval's cycles reach no heating time",
                "half": {}, "mean_inside": {}}
    half = {f: sigma[f] * (reach[f] - rec.t1) for f in REACH_FRACTIONS
            if np.isfinite(reach[f]) and sigma[f] is not None}
    inside_ = {}
    for f, h in half.items():
        times = np.array(dem[f], float)
        if np.isfinite(times).all() and len(times) > 1:
            se = times.std(ddof=1) / np.sqrt(len(times))
            inside_[f] = bool(abs(reach[f] - times.mean()) <= 2 * np.hypot(h, se))
    return {"sampling": sigma, "why": None, "half": half, "mean_inside": inside_}


def summary(out):
    """The report in words and a table: times to each fraction, the mean's
    largest error, the cost."""
    f = out.fractions
    lines = [f"bed from {out.start_temperature:.4g} K towards the wall at "
             f"{out.wall_temperature:.4g} K; times in s of the DEM's clock (the wall heats "
             f"from t0 = {out.t0:.4g} s; the extrapolation starts at t1 = {out.t1:.4g} s)",
             f"{'series':<26}" + "".join(f"{f'to {int(100 * x)} % (s)':>13}" for x in f)
             + f"{'max |mean - DEM| K':>20}{'peak std K':>12}{'inside':>9}"]
    for label, d in out.series.items():
        inside = d.get("inside")
        lines.append(f"{label:<26}" + "".join(
            f"{'after end':>13}" if np.isnan(d["reach"][x]) else f"{d['reach'][x]:>13.3f}"
            for x in f)
                     + f"{d.get('max_mean_error_K', 0.0):>20.4f}{d['peak_spread_K']:>12.3f}"
                     + f"{'' if inside is None else ' '.join('yes' if inside[x] else 'no' for x in f):>9}")
        iv = d.get("interval")
        if iv and iv["sampling"]:
            lines.append(f"{'':<26}interval (of the time after t1; twice it is 95 %): "
                         + "; ".join(
                             f"to {int(100 * x)} % {d['reach'][x]:.3f} +- {iv['half'][x]:.2g} s"
                             + ("" if x not in iv["mean_inside"] else
                                " (DEM and twins' mean " + ("inside" if iv["mean_inside"][x]
                                                            else "OUTSIDE") + " 2 sigma)")
                             for x in f if x in iv["half"]))
        cost = d.get("cost")
        if cost:
            lines.append(f"{'':<26}cost for {cost.periods} periods: full DEM "
                         f"{cost.full_dem['total']:.0f} s, extrapolated "
                         f"{cost.extrapolated['total']:.1f} s "
                         f"({cost.gain_total:.1f}x; {cost.gain_per_period:.0f}x a period), "
                         f"counting the DEM until t1 ({cost.recorded_periods} recorded "
                         "periods: the interval needs no more)")
    return "\n".join(lines)
