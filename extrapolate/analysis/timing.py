"""The cost of the full DEM against the extrapolation (the paper's Table 6).

Every figure is a wall-clock time measured in the run that wrote the files:
the YADE recording (time until t0, the recorded period with its recorder,
each reference period of plain DEM) and the extrapolation (pairing, table,
replay seconds per period), read from their root attributes (dicts, as
:class:`~extrapolate.files.inputs.Inputs` holds them).  Units: s.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import NoTiming


def _attrs(a, names, path):
    """{name: a[name]} of the root attributes `a` of the file at `path`;
    NoTiming naming the file where one is missing."""
    missing = [n for n in names if n not in a]
    if missing:
        raise NoTiming(f"{path}: no timing attribute {', '.join(missing)} "
                       "(written by this project's YADE script and `extrapolate run`)")
    return {n: np.asarray(a[n]) for n in names}


def until_t0(attrs):
    """Seconds the DEM took to reach t0 (fill, settle, spin up), from a
    recording's attributes: a run that loaded a saved bed adds the bed's
    making (`seconds_bed`, paid once for every run of the scene)."""
    seconds = float(attrs["seconds_until_t0"])
    if attrs.get("bed_loaded", False):
        seconds += float(attrs["seconds_bed"])
    return seconds


def dem_seconds(a):
    """(until t0, the R recorded periods with their recorder, one plain
    period: the median of the reference periods), s, of the DEM that made
    a recording (its root attributes `a`, drum.py's), and R; NaN where not
    recorded."""
    until = until_t0(a) if "seconds_until_t0" in a else float("nan")
    record = float(a["seconds_record"]) if "seconds_record" in a else float("nan")
    plain = (float(np.median(a["seconds_reference_periods"]))
             if "seconds_reference_periods" in a else float("nan"))
    return until, record, plain, int(a.get("recorded_periods", 1))


@dataclasses.dataclass
class Timing:
    """The cost table (:func:`table`): seconds of each stage (``until_t1``,
    ``pairing``, ``table``, ``one_period``, ``total``) of the full DEM and
    of the extrapolation over `periods` periods; the reference periods
    measured, the recorded periods, and the gains (full DEM over
    extrapolation: one period, the totals, and the totals with the
    reference check's plain periods counted)."""
    periods: int
    full_dem: dict
    extrapolated: dict
    dem_periods_measured: int
    recorded_periods: int
    gain_per_period: float
    gain_total: float
    gain_with_reference_check: float
    # a pooled recording's: its replicates (recordings) side by side, the
    # extrapolation's until_t1 the wall clock until the last reaches its t1,
    # and the DEM seconds they took (one recording: until_t1)
    replicates: int = 1
    dem_until_t1: float = float("nan")

    def as_json(self):
        """The table as the reports write it."""
        return dataclasses.asdict(self)


def side_by_side(replicates):
    """(wall clock, DEM seconds), s, until the last of recordings made side
    by side (their root attributes) reaches its t1: the spun-up bed made once
    (seconds_bed), then each its own start and recorded periods."""
    own = [float(a["seconds_until_t0"]) + float(a["seconds_record"])
           - (0.0 if a.get("bed_loaded", False) else float(a.get("seconds_bed", 0.0)))
           for a in replicates]
    bed = max(float(a.get("seconds_bed", 0.0)) for a in replicates)
    return bed + max(own), bed + sum(own)


def table(recording, extrapolation, periods=100, paths=("the recording", "the extrapolation"),
          replicates=()):
    """Seconds of each stage, both ways, and the totals for `periods` periods.

    A :class:`Timing`.  Full DEM: until t1 = until t0 (:func:`until_t0`) +
    R plain periods (the median of the
    reference periods; R recorded periods, 1 unless the recording says),
    then `periods` plain periods.  Extrapolation: until t1 = until t0 + the
    recorded periods (with the recorder's overhead), then pairing, the
    collision tables and `periods` replayed periods.  recording,
    extrapolation: their root attributes ({name: value}); paths: their
    names, for the errors; replicates: (path, root attributes) of the
    recordings pooled with it (:func:`side_by_side`: the extrapolation's
    until t1 the wall clock of them all beside it).
    """
    r = _attrs(recording, ["seconds_until_t0", "seconds_record", "seconds_reference_periods"],
               paths[0])
    e = _attrs(extrapolation, ["seconds_pairing", "seconds_table", "seconds_per_period"],
               paths[1])
    until, record, dem_period, R = dem_seconds(recording)
    dem = {"until_t1": until + R * dem_period, "pairing": 0.0, "table": 0.0,
           "one_period": dem_period}
    for path, a in replicates:
        _attrs(a, ["seconds_until_t0", "seconds_record"], path)
    wall, spent = (until + record,) * 2 if not replicates else side_by_side(
        [recording, *(a for _, a in replicates)])
    ext = {"until_t1": wall, "pairing": float(e["seconds_pairing"]),
           "table": float(e["seconds_table"]), "one_period": float(e["seconds_per_period"])}
    for d in (dem, ext):
        d["total"] = d["until_t1"] + d["pairing"] + d["table"] + periods * d["one_period"]
    measured = len(np.atleast_1d(r["seconds_reference_periods"]))
    # with the reference check, its plain periods are DEM the answer needed too
    checked = ext["total"] + float(np.sum(r["seconds_reference_periods"]))
    return Timing(periods, dem, ext, measured, R, dem["one_period"] / ext["one_period"],
                  dem["total"] / ext["total"], dem["total"] / checked, 1 + len(replicates),
                  spent)
