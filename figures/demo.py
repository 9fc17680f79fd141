"""Figures of the demo (the paper's Figs. 5-8 and Table 6), from its output
folder alone:

    /usr/bin/python3 figures/demo.py out/demo [--to figures]

reads recording.h5, twin.h5 (or twin1.h5), extrapolation.h5 and report.json (written by
``make demo``) and writes demo_cross_section.png, demo_group_means.png,
demo_errors.png and demo_timing.png.
"""
import argparse
import json
import os

import matplotlib.ticker
from style import COLD, DEM, EXT, HOT, TWIN, save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt
import numpy as np

from extrapolate.analysis.compare import Comparison, compare_series
from extrapolate.files.inputs import open_inputs
from extrapolate.observables import hot_labels


def cross_section(inputs, rec, twin, ext, report, to):
    """Drum cross-section coloured by temperature: full DEM, twin DEM and
    extrapolated, at a few period boundaries (and the extrapolation's last)."""
    ks = sorted({1, len(rec.time) // 2, len(rec.time) - 1})
    last = len(ext.time) - 1
    cols = ks + ([last] if last > ks[-1] else [])
    scene = inputs.attrs.get("scene")
    # a drum of this project's scenes, or of a user's script: its bed's reach
    radius = (json.loads(scene)["drum"]["radius"] if scene else
              float(np.hypot(*rec.position[0][:, :2].T).max()
                    + (0.0 if rec.radius is None else rec.radius.max())))
    rows = [("full DEM", rec)] + ([("twin DEM", twin)] if twin is not None else []) \
        + [("extrapolated", ext)]
    lo, hi = rec.temperature.min(), rec.temperature.max()
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.1 * len(cols), 3.1 * len(rows)),
                             squeeze=False)
    for c, k in enumerate(cols):
        for r, (name, s) in enumerate(rows):
            ax = axes[r, c]
            if k >= len(s.time):
                ax.axis("off")
                ax.text(0.5, 0.5, f"no {name}\nthis far", ha="center", va="center",
                        color="0.4", transform=ax.transAxes)
                continue
            ax.add_patch(plt.Circle((0, 0), 100 * radius, fill=False, color="0.6"))
            x = s.position[k]
            order = np.argsort(x[:, 2])
            sc = ax.scatter(100 * x[order, 0], 100 * x[order, 1], c=s.temperature[k][order],
                            s=7, cmap="coolwarm", vmin=lo, vmax=hi, linewidths=0)
            ax.set_title(f"{name}, k = {k}, t = {s.time[k]:.1f} s", fontsize=9)
            ax.set_xlim(-105 * radius, 105 * radius)
            ax.set_ylim(-105 * radius, 105 * radius)
            ax.set_aspect("equal")
            ax.set_xlabel("x (cm)")
            if c == 0:
                ax.set_ylabel("y (cm)")
    fig.colorbar(sc, ax=axes, shrink=0.8, label="temperature (K)")
    fig.suptitle("Drum cross-section (all particles projected on the end cap); "
                 f"k = periods of {report.tau:.2f} s after t1", fontsize=10)
    save_figure(fig, os.path.join(to, "demo_cross_section.png"), dpi=100)
    plt.close(fig)


def group_means(dem, rec, ext, twin, report, to):
    """Mean temperature of the initially hot and cold particles against time."""
    hot = np.array([b["full_dem"]["hot"] for b in report.boundaries])
    cold = np.array([b["full_dem"]["cold"] for b in report.boundaries])
    T0, t0 = dem.T0, dem.t0
    is_hot = hot_labels(T0)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, upto in zip(axes, (len(rec.time), len(ext.time))):
        e = ext.temperature[:upto]
        te = ext.time[:upto]
        ax.plot(te, e[:, is_hot].mean(1), color=HOT, lw=1.5)
        ax.plot(te, e[:, ~is_hot].mean(1), color=COLD, lw=1.5)
        ax.plot(rec.time, hot, "o", color=HOT, mfc="none")
        ax.plot(rec.time, cold, "o", color=COLD, mfc="none")
        if twin is not None:
            ax.plot(twin.time, twin.temperature[:, is_hot].mean(1), "x", color=TWIN)
            ax.plot(twin.time, twin.temperature[:, ~is_hot].mean(1), "x", color=TWIN)
        ax.plot([t0], [T0[is_hot].mean()], "s", color=HOT)
        ax.plot([t0], [T0[~is_hot].mean()], "s", color=COLD)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("mean temperature (K)")
        ax.grid(alpha=0.3)
    axes[0].set_title("reference periods: lines extrapolated, circles full DEM,\n"
                      "crosses twin DEM, squares t0", fontsize=9)
    axes[1].set_title(f"all {len(ext.time) - 1} extrapolated periods", fontsize=9)
    for ax in axes:
        ax.annotate("initially hot", (ext.time[0], hot[0]), xytext=(8, 6),
                    textcoords="offset points", color=HOT)
        ax.annotate("initially cold", (ext.time[0], cold[0]), xytext=(8, -14),
                    textcoords="offset points", color=COLD)
    fig.tight_layout()
    save_figure(fig, os.path.join(to, "demo_group_means.png"), dpi=110)
    plt.close(fig)


def errors(report, recording, ref, series, to, tw="twin"):
    """epsilon_rel of the paper's Eq. 9 against period, extrapolated and the
    twin labelled `tw`; and its mean over the reference periods against
    particles per cell."""
    rows = [b for b in report.boundaries if b["k"] > 0]
    k = [b["k"] for b in rows]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.4))
    names = {"extrapolated": "extrapolation vs DEM", tw: "twin DEM vs DEM (chaos)"}
    for label, color, marker in (("extrapolated", EXT, "o"), (tw, TWIN, "x")):
        y = [100 * b[label]["eps_rel"] for b in rows if label in b]
        if y:
            ax.plot(k[:len(y)], y, marker=marker, color=color)
            ax.annotate(names[label], (k[0], y[0]), xytext=(4, 10 if label == tw else -16),
                        textcoords="offset points", color=color)
    rp = report.recorded_period
    if rp:
        ax.plot([0], [100 * rp["eps_rel"]], "D", color=EXT)
        ax.annotate("recorded period replayed\n(sampling + splitting)", (0, 100 * rp["eps_rel"]),
                    xytext=(8, 4), textcoords="offset points", color=EXT, fontsize=8)
    for level in (1, 3):
        ax.axhline(level, color="0.7", ls="--", lw=0.8)
        ax.text(k[-1], level, f" {level} %", va="center", color="0.5", fontsize=8)
    ax.set_xlabel(f"period boundary k (t1 + k x {report.tau:.2f} s)")
    ax.set_ylabel(r"$\varepsilon_{rel}$ (%), Eq. 9")
    ax.set_title(f"{report.cells} Voronoi cells, "
                 f"{report.particles_per_cell['mean']:.0f} particles per cell", fontsize=9)
    ax.set_ylim(bottom=0)
    ax.xaxis.set_major_locator(matplotlib.ticker.MaxNLocator(integer=True))
    ax.grid(alpha=0.3)
    # the same error for other cell counts: how much of it is cell size
    others = {lab: series[lab] for lab in ("extrapolated", tw) if series.get(lab)}
    n = report.particles
    counts = [c for c in (5, 10, 20, 40, 100, 200) if c <= n // 2]
    sweep = {lab: [] for lab in others}
    for c in counts:
        r = compare_series(recording, ref, others, cells=c, seed=report.seed)
        for lab in others:
            sweep[lab].append(100 * np.mean([b[lab]["eps_rel"] for b in r.boundaries
                                             if b["k"] > 0 and lab in b]))
    per_cell = n / np.array(counts)
    for lab, color, marker in (("extrapolated", EXT, "o"), (tw, TWIN, "x")):
        if lab in sweep:
            bx.plot(per_cell, sweep[lab], marker=marker, color=color)
            bx.annotate(names[lab], (per_cell[0], sweep[lab][0]), xytext=(-4, 6),
                        textcoords="offset points", ha="right", color=color)
    bx.axvline(n / report.cells, color="0.7", ls=":", lw=0.8)
    bx.set_xscale("log")
    bx.set_xlabel("particles per Voronoi cell (mean)")
    bx.set_ylabel(r"mean $\varepsilon_{rel}$ over the reference periods (%)")
    bx.set_title(f"cell counts {', '.join(map(str, counts))}; dotted: the report's", fontsize=9)
    bx.set_ylim(bottom=0)
    bx.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, os.path.join(to, "demo_errors.png"), dpi=110)
    plt.close(fig)
    return dict(zip(counts, zip(*sweep.values())))


def timing(report, to):
    """The paper's Table 6 as bars, both ways, log scale."""
    t = report.timing                       # a Timing
    names = [("until_t1", "until t1"), ("pairing", "pairing"), ("table", "collision table"),
             ("one_period", "one period"), ("total", f"total, {t.periods} periods")]
    y = np.arange(len(names))
    fig, ax = plt.subplots(figsize=(7, 3.8))
    for off, (key, color, label) in zip((-0.2, 0.2), (("full_dem", DEM, "full DEM"),
                                                      ("extrapolated", EXT, "extrapolated"))):
        v = [max(getattr(t, key)[n], 1e-4) for n, _ in names]
        ax.barh(y + off, v, height=0.38, color=color)
        for yi, (n, _), vi in zip(y, names, v):
            if getattr(t, key)[n] > 0:
                ax.text(vi, yi + off, f" {getattr(t, key)[n]:.3g} s ({label})", va="center", fontsize=8)
    ax.set_yticks(y, [n for _, n in names])
    ax.invert_yaxis()
    ax.set_xscale("log")
    ax.set_xlim(1e-3, 1e3 * max(t.full_dem["total"], t.extrapolated["total"]))
    ax.set_xlabel("wall-clock seconds (one core each)")
    ax.set_title(f"gain {t.gain_per_period:.0f}x per period, "
                 f"{t.gain_total:.1f}x over {t.periods} periods", fontsize=9)
    fig.tight_layout()
    save_figure(fig, os.path.join(to, "demo_timing.png"), dpi=110)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("out", help="the demo's output folder")
    p.add_argument("--to", default=os.path.dirname(os.path.abspath(__file__)),
                   help="folder for the figures (default: this one)")
    a = p.parse_args()
    with open(os.path.join(a.out, "report.json")) as f:
        report = Comparison.from_json(json.load(f))
    # the first twin of the report: twin.h5 (one twin, labelled twin) or twin1.h5
    tw = next((lab for lab in report.others if lab.startswith("twin")), "twin")
    twin_path = os.path.join(a.out, f"{tw}.h5")
    inputs = open_inputs(os.path.join(a.out, "recording.h5"),
                         [os.path.join(a.out, "extrapolation.h5")],
                         {tw: twin_path} if os.path.exists(twin_path) else {})
    rec, ext, twin = inputs.reference, inputs.extrapolation.boundaries, inputs.twins.get(tw)
    cross_section(inputs, rec, twin, ext, report, a.to)
    group_means(inputs.recording, rec, ext, twin, report, a.to)
    sweep = errors(report, inputs.recording, rec, {"extrapolated": ext, tw: twin}, a.to, tw)
    print("mean eps_rel (%) over the reference periods by cell count "
          f"(extrapolated, {tw}):")
    for c, v in sweep.items():
        print(f"  {c:>4} cells, {report.particles / c:6.1f} per cell: " + "  ".join(f"{x:5.1f}" for x in v))
    if report.timing is not None:
        timing(report, a.to)
    print(f"figures written to {a.to}")


if __name__ == "__main__":
    main()
