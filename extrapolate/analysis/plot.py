"""The figure of an answer (``extrapolate plot``): the heating curves of an
extrapolation against time after t1, with its interval as a band, and the
full DEM and its twins where they are given.  Any recording of the data
contract and any extrapolation of it: nothing of a shipped scene is read.

Two panels.  Temperatures (K): the initially hot and cold particles' means
(or, with a heated wall, the bed's heat-capacity-weighted mean and the
wall's temperature).  The observables whose heating times every answer
prints (:func:`extrapolate.analysis.jackknife.observable`: std(T) and the
hot-cold gap, or the bed's distance to the wall), each over its value at
t1, on a log axis; around the extrapolation's curve, the band where its
heating times lie within twice their interval (about 95 %), between the
fractions the interval is measured at.  matplotlib is imported only here.
"""
from __future__ import annotations

import dataclasses
import json
import os

import numpy as np

from ..errors import FileError
from ..files.outputs import refuse_overwrite, replacing
from ..files.inputs import open_inputs
from ..files.pooled import paths_of
from ..files.recording import root_attributes
from ..observables import (TIMED_FRACTIONS, bed_mean, fall_times, group_means, has_spread,
                           hot_labels)
from . import jackknife, trust

#: what each observable is called on the figure
NAMES = {"std": "std(T)", "gap": "hot - cold gap", "wall": "distance to the wall"}
#: file types the figure is written as (by the output's extension)
FORMATS = ("png", "pdf", "svg")
#: the band's half width, in intervals: about 95 % (docs/trust.md)
BAND = 2.0


@dataclasses.dataclass
class Curve:
    """One run's curves at its period boundaries."""
    label: str
    kind: str                    # "extrapolation", "dem" or "twin"
    time: np.ndarray             # (K,) s after t1
    temperatures: dict           # {name: (K,) K}
    observables: dict            # {name: (K,) over its value at t1}


@dataclasses.dataclass
class HeatingPlot:
    """What the figure draws (s after t1, K)."""
    curves: list                 # [Curve]: the extrapolation first
    band: dict                   # {name: (levels, earliest, latest)}: (L,) each, s after t1
    sampling: dict               # {"NAME F%": relative interval} (empty: none)
    why: str | None              # why there is no interval, or None
    title: str


def _temperatures(T, rec):
    """{name: (K,) K}: the hot and cold means (observables.group_means), or
    the bed's mean (observables.bed_mean) and the wall's temperature."""
    if rec.wall_temperature is not None:
        return {"bed mean": bed_mean(T, rec.heat_capacity),
                "wall": np.full(len(T), float(rec.wall_temperature))}
    hot = hot_labels(rec.own_T0)
    if hot.all() or not hot.any():
        return {"bed mean": bed_mean(T, rec.heat_capacity)}
    h, c = group_means(T, hot)
    return {"hot mean": h, "cold mean": c}


def _curve(series, rec, label, kind):
    T = series.temperature
    hot = hot_labels(rec.own_T0)
    observed = {}
    for name in jackknife.observables_of(rec):
        if name == "gap" and (hot.all() or not hot.any()):    # no groups to part
            continue
        if name == "std" and not has_spread(T[0]):            # one temperature: round-off
            continue
        y = jackknife.observable(T, rec, name)
        if y[0] > 0:                              # nothing that falls otherwise
            observed[name] = y / y[0]
    return Curve(label, kind, series.time - rec.t1, _temperatures(T, rec), observed)


def band(time, relative, sampling, name, half=BAND):
    """(levels, earliest, latest): for each level of the observable `name`
    (its curve `relative`, over its value at t1, at `time` s after t1),
    the time it falls to that level, minus and plus `half` times its
    interval; the relative interval is interpolated in log level between
    the fractions ``sampling`` has ({"NAME F%": relative}), and the band
    spans only those.  Empty arrays where no fraction has an interval."""
    known = sorted((float(k.split()[1].rstrip("%")) / 100, s) for k, s in sampling.items()
                   if k.split()[0] == name and s is not None)
    empty = np.zeros(0)
    if not known:
        return empty, empty, empty
    f, s = np.array(known).T
    levels = np.geomspace(f.max(), f.min(), 60) if len(f) > 1 else f
    t = np.array(list(fall_times(time, relative, tuple(levels)).values()))
    reached = np.isfinite(t)
    levels, t = levels[reached], t[reached]
    sigma = np.interp(np.log(levels), np.log(f), s)       # f ascending
    return levels, t * (1 - half * sigma), t * (1 + half * sigma)


def heating_plot(inputs):
    """The :class:`HeatingPlot` of the one extrapolation of the loaded
    files `inputs` (:func:`~extrapolate.files.inputs.open_inputs`, the
    reference optional), with the recording's full DEM (its reference
    periods, where it has some) and each twin."""
    rec, e = inputs.recording, inputs.extrapolation
    if not rec.thermal:
        raise FileError(f"{rec.path}: a recording of the motion only (no heat engine): no "
                        "temperatures to plot")
    curves = [_curve(e.boundaries, rec, "extrapolated", "extrapolation")]
    if inputs.reference is not None and len(inputs.reference.time) > 1:
        curves.append(_curve(inputs.reference, rec, "full DEM", "dem"))
    for k, s in enumerate(inputs.twins.values()):
        curves.append(_curve(s, rec, f"twin {k + 1}", "twin"))
    a = trust.answer(rec, e)
    ext = curves[0]
    bands = {name: band(ext.time, y, a.sampling, name) for name, y in ext.observables.items()}
    title = (f"{os.path.basename(e.path)}: {ext.time[-1]:.4g} s after t1 "
             f"(t1 = {rec.t1:.4g} s of the DEM)")
    return HeatingPlot(curves, bands, a.sampling, a.why, title)


STYLE = {"extrapolation": dict(color="#d95f02", lw=1.8),     # the figures' palette
         "dem": dict(color="#1f3b73", lw=1.5, ls="--"),
         "twin": dict(color="#7f7f7f", lw=0.9, ls=":")}
SHADES = {"hot mean": "#c0392b", "cold mean": "#2471a3", "bed mean": "#d95f02",
          "wall": "#b2182b"}
COLOURS = {"std": "#d95f02", "gap": "#7570b3", "wall": "#d95f02"}


def figure_format(path):
    """The file type of the figure `path` ("png", "pdf", "svg"), from its
    extension; ValueError for any other."""
    fmt = os.path.splitext(str(path))[1][1:].lower()
    if fmt not in FORMATS:
        raise ValueError(f"{path}: a figure's file name ends in "
                         f"{', '.join('.' + f for f in FORMATS)}")
    return fmt


def draw(p, path):
    """Write the figure of the HeatingPlot `p` to `path` (.png, .pdf or
    .svg), whole or not at all; returns the path."""
    fmt = figure_format(path)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(7.5, 7.5), sharex=True,
                                      gridspec_kw={"height_ratios": [1, 1.2]})
    named = set()

    def once(c, what):
        """A run's label the first time its kind draws `what`, else None."""
        key = (c.kind, what)
        if key in named:
            return None
        named.add(key)
        return f"{c.label}: {what}" if c.kind == "extrapolation" else \
            {"dem": "full DEM", "twin": "twin DEMs"}[c.kind]
    for c in p.curves:
        style = STYLE[c.kind]
        for name, y in c.temperatures.items():
            colour = SHADES[name] if c.kind == "extrapolation" else style["color"]
            top.plot(c.time, y, **{**style, "color": colour},
                     label=once(c, name if c.kind == "extrapolation" else "T"))
        for name, y in c.observables.items():
            colour = COLOURS[name] if c.kind == "extrapolation" else style["color"]
            bottom.plot(c.time, y, **{**style, "color": colour},
                        label=once(c, NAMES[name] if c.kind == "extrapolation" else "o"))
    for name, (levels, lo, hi) in p.band.items():
        if len(levels) > 1:
            bottom.fill_betweenx(levels, lo, hi, color=COLOURS[name], alpha=0.18, lw=0,
                                 label=f"twice the interval: {NAMES[name]}")
    top.set_ylabel("temperature (K)")
    bottom.set_yscale("log")
    lowest = min((y[y > 0].min() for c in p.curves for y in c.observables.values()
                  if (y > 0).any()), default=1.0)
    bottom.set_ylim(max(lowest, 0.5 * min(TIMED_FRACTIONS)), 1.15)   # the heating times' range
    bottom.set_ylabel("over its value at t1")
    bottom.set_xlabel("time after t1 (s)")
    top.legend(fontsize=7, loc="best")
    bottom.legend(fontsize=7, loc="upper right")
    top.set_title(p.title, fontsize=9)
    if p.why:
        bottom.text(0.99, 0.98, f"no interval: {p.why}", transform=bottom.transAxes,
                    ha="right", va="top", fontsize=7, wrap=True, color="0.3")
    fig.tight_layout()
    with replacing(path) as tmp:
        fig.savefig(tmp, format=fmt, dpi=120)
    plt.close(fig)
    return path


def _named(extrapolation, named):
    """The recording at the path `named` in the extrapolation's attributes:
    as given to run, or from its folder (which may be the extrapolation's)."""
    beside = os.path.join(os.path.dirname(str(extrapolation)), named)
    found = next((p for p in (named, beside) if named and os.path.isfile(p)), named)
    if not os.path.isfile(found):
        raise FileError(f"{extrapolation}: made from {found!r}, which is not a file "
                        "here: give the recording after the extrapolation")
    return found


def plot(extrapolation, recording=None, twins=(), output="heating.png"):
    """``extrapolate plot``: the figure of `extrapolation`, made from
    `recording` (a path, or the paths of recordings pooled; None: those the
    extrapolation names, its ``recording`` and ``pooled_recordings``
    attributes), written to `output`; returns the HeatingPlot."""
    if recording is None:
        attrs = root_attributes(extrapolation)
        recording = [_named(extrapolation, p) for p in [attrs.get("recording") or ""]
                     + json.loads(str(attrs.get("pooled_recordings", "[]")))]
    refuse_overwrite([extrapolation, *paths_of(recording), *twins], [output])
    figure_format(output)
    p = heating_plot(open_inputs(recording, [extrapolation], twins, reference="optional"))
    draw(p, output)
    return p
