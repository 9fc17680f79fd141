"""Figures of an accuracy/cost study (`extrapolate study`), from
its CSV alone:

    /usr/bin/python3 figures/study.py STUDY.csv [--to figures] [--name study]

writes NAME_time.png (errors against replay seconds per drum rotation, the
Pareto fronts drawn, the paper's settings n = 10, maximum 10 steps ringed)
and NAME_size.png (the same errors against the table's size on disk); the
errors: mean eps_rel against the full DEM, and the recorded period's own
error (sampling and splitting alone).  A study with twins also gets
NAME_spread.png: against the seconds the user pays (DEM for the recording
plus extrapolation), the largest error in the times to 50 and 25 % of the
gap and of std(T), and std(T)'s distance from the DEM in twin spreads, each
beside the twins' own.
"""
import argparse
import csv
import os

from style import save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt
import numpy as np

from extrapolate.files.outputs import write_text
from extrapolate.analysis.study import FALLS, PAPER, pareto

MARKERS = {"paper": "o", "exact": "s", "dem": "^"}
CHAIN_MARKERS = {"none": "o", "random": "*", "cycle": "D"}
NUMBERS = ("seconds_user", "dem_seconds_recording", "seconds_full_dem", "gain_user",
           "spread_mean_spreads", "spread_twins_mean_spreads", "twins_worst_time_error",
           *(f"{n}_t{int(100 * f)}_error" for n, f in FALLS))


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("pairing_period_s", "tau_rotations", "eps_rel_mean", "eps_rel_worst",
                  "recorded_max_error_K", "seconds_per_period", "seconds_per_rotation",
                  "table_bytes", "sample_factor"):
            r[k] = float(r[k])
        for k in NUMBERS:
            if k in r:
                r[k] = float(r[k]) if r[k] != "" else float("nan")
        r.setdefault("chain", "none")
        r["worst_time_error"] = max((abs(r.get(f"{n}_t{int(100 * f)}_error", float("nan")))
                                     for n, f in FALLS), default=float("nan"))
    return rows


def spread_figure(rows, path):
    """Against the seconds the user pays: the largest time error and
    std(T)'s distance in twin spreads; the twins' own as dashed lines, one
    per pairing period (its colour); filled markers inside the DEM's spread."""
    taus = sorted({r["pairing_period_s"] for r in rows})
    colors = dict(zip(taus, plt.cm.viridis(np.linspace(0.1, 0.85, len(taus)))))
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    panels = (("worst_time_error", 100, "twins_worst_time_error",
               "largest error in the times to 50 and 25 % of gap and std(T) (%)"),
              ("spread_mean_spreads", 1, "spread_twins_mean_spreads",
               "std(T) from the DEM's, mean over boundaries (twin spreads)"))
    for ax, (key, scale, twin_key, label) in zip(axes, panels):
        for r in rows:
            inside = r.get("within_spread") == "True"
            ax.scatter(r["seconds_user"], scale * r[key], s=40 if inside else 28,
                       marker=CHAIN_MARKERS.get(r["chain"], "x"), alpha=0.8,
                       color=colors[r["pairing_period_s"]] if inside else "none",
                       edgecolors=colors[r["pairing_period_s"]], linewidths=0.8)
        for t in taus:
            v = [r[twin_key] for r in rows if r["pairing_period_s"] == t]
            ax.axhline(scale * np.nanmax(v), color=colors[t], ls="--", lw=1)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("seconds the user pays: DEM to make the recording + extrapolation")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3, which="both")
    full = np.nanmedian([r["seconds_full_dem"] for r in rows])
    axes[0].set_title(f"full DEM to the same horizon: {full:.0f} s; dashed: the twins' own",
                      fontsize=9)
    handles = [plt.Line2D([], [], ls="", marker=m, color="0.4", label=f"chain {c}")
               for c, m in CHAIN_MARKERS.items() if any(r["chain"] == c for r in rows)]
    handles += [plt.Line2D([], [], ls="", marker="o", color=c, label=f"pairing period {t:.3g} s")
                for t, c in colors.items()]
    handles += [plt.Line2D([], [], ls="", marker="o", mfc="none", mec="0.4",
                           label="hollow: outside the DEM's spread")]
    axes[1].legend(handles=handles, fontsize=7, loc="best")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


ERRORS = (("eps_rel_mean", 100, r"mean $\varepsilon_{rel}$ over the reference periods (%)",
           "against the full DEM (pairing and chaos included)"),
          ("recorded_max_error_K", 1, "recorded period replayed: max |T - T_DEM(t1)| (K)",
           "what sampling and splitting alone cost"))


def figure(rows, x_key, x_label, path):
    x = np.array([r[x_key] for r in rows])
    taus = sorted({r["pairing_period_s"] for r in rows})
    colors = dict(zip(taus, plt.cm.viridis(np.linspace(0.1, 0.85, len(taus)))))
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8))
    for ax, (key, scale, label, title) in zip(axes, ERRORS):
        y = scale * np.array([r[key] for r in rows])
        for r, xi, yi in zip(rows, x, y):
            ax.scatter(xi, yi, marker=MARKERS.get(r["scheme"], "x"), s=28,
                       color=colors[r["pairing_period_s"]], alpha=0.8, linewidths=0)
        front = pareto(x, y)
        order = np.argsort(x[front])
        ax.plot(x[front][order], y[front][order], "-", color="0.3", lw=1)
        for r, xi, yi in zip(rows, x, y):
            if r["sample_factor"] == PAPER["sample_factor"] and \
                    r["max_duration"] == str(PAPER["max_duration"]):
                ax.scatter(xi, yi, s=140, facecolors="none", edgecolors="crimson", linewidths=1.2)
        ax.set_xscale("log")
        if key == "recorded_max_error_K":
            ax.set_yscale("symlog", linthresh=1e-6)
            ax.set_ylim(bottom=0)
        ax.set_xlabel(x_label)
        ax.set_ylabel(label)
        ax.set_title(title, fontsize=9)
        ax.grid(alpha=0.3, which="both")
    handles = [plt.Line2D([], [], ls="", marker=m, color="0.4", label=f"scheme {s}")
               for s, m in MARKERS.items()]
    handles += [plt.Line2D([], [], ls="", marker="o", color=c, label=f"pairing period {t:.3g} s")
                for t, c in colors.items()]
    handles += [plt.Line2D([], [], color="0.3", label="Pareto front"),
                plt.Line2D([], [], ls="", marker="o", mfc="none", mec="crimson",
                           label="paper's settings (n 10, max 10 steps)")]
    axes[1].legend(handles=handles, fontsize=7, loc="best")
    fig.tight_layout()
    save_figure(fig, path, dpi=110)
    plt.close(fig)


def chain(r):
    return f"{r['chain']} ({r.get('tables', 1)})"


def summary(rows, cost):
    """Markdown: the Pareto points, the recommendation, and the paper's
    Table 8 question (table size and time per rotation against the pairing
    period, at the paper's settings), all from the measured rows."""
    from extrapolate.analysis.study import recommend, recommend_within_spread
    x = np.array([r[cost] for r in rows])
    lines = ["| pairing period s | chain (tables) | n | max duration (steps) | scheme | replay s per "
             + ("rotation" if cost == "seconds_per_rotation" else "period")
             + " | mean eps_rel | worst eps_rel | recorded period max error K | table MiB |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for key in ("eps_rel_mean", "recorded_max_error_K"):
        front = pareto(x, [r[key] for r in rows])
        lines.append(f"| **Pareto on {key}** | | | | | | | | | |")
        for r in sorted((r for r, k in zip(rows, front) if k), key=lambda r: r[cost]):
            lines.append(f"| {r['pairing_period_s']:.3g} | {chain(r)} | {int(r['sample_factor'])} | "
                         f"{r['max_duration']} | {r['scheme']} | {r[cost]:.3g} | "
                         f"{r['eps_rel_mean']:.2%} | {r['eps_rel_worst']:.2%} | "
                         f"{r['recorded_max_error_K']:.3g} | {r['table_bytes'] / 2**20:.1f} |")
    lines += ["", *("- " + t for t in recommend(rows, cost=cost)),
              *("- " + t for t in recommend(rows, levels=(1e-3, 1e-2), error="recorded_max_error_K",
                                            cost=cost)), ""]
    lines += ["Table 8's question, at the paper's settings (n = 10, maximum 10 steps, exact):", "",
              "| pairing period s | chain (tables) | rotations | table rows | table MiB | "
              "replay s per rotation | mean eps_rel |", "|---|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r["sample_factor"] == PAPER["sample_factor"]
                     and r["max_duration"] == str(PAPER["max_duration"])
                     and r["scheme"] == "exact"), key=lambda r: r["pairing_period_s"]):
        lines.append(f"| {r['pairing_period_s']:.3g} | {chain(r)} | {r['tau_rotations']:.3g} | "
                     f"{r['rows']} | "
                     f"{r['table_bytes'] / 2**20:.1f} | {r['seconds_per_rotation']:.3g} | "
                     f"{r['eps_rel_mean']:.2%} |")
    if any(r.get("within_spread") in ("True", "False") for r in rows):
        lines += ["", "Against the DEM's own spread (its twins), per recording and chain "
                  "(pairing period, chain, tables; medians over its n, maximum durations and "
                  "schemes):", "",
                  "| pairing period s | chain | tables | points inside | DEM s of the recording "
                  "| user s | full DEM s | worst time error | twins' worst | std(T) in twin "
                  "spreads | twins' | mean eps_rel | twins' median |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        configs = {}
        for r in rows:
            configs.setdefault((r["pairing_period_s"], r["chain"], int(r.get("tables", 1))),
                               []).append(r)
        for (t, c, L), group in sorted(configs.items()):
            med = (lambda k: np.median([r[k] for r in group]))
            lines.append(f"| {t:.3g} | {c} | {L} | "
                         f"{sum(r['within_spread'] == 'True' for r in group)} of {len(group)} | "
                         f"{med('dem_seconds_recording'):.4g} | {med('seconds_user'):.4g} | "
                         f"{med('seconds_full_dem'):.4g} | {med('worst_time_error'):.2%} | "
                         f"{med('twins_worst_time_error'):.2%} | {med('spread_mean_spreads'):.2f} | "
                         f"{med('spread_twins_mean_spreads'):.2f} | {med('eps_rel_mean'):.2%} | "
                         f"{float(group[0]['eps_rel_twins_median']):.2%} |")
        lines += ["", "- " + recommend_within_spread(rows)]
    return "\n".join(lines) + "\n"


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("csv")
    p.add_argument("--to", default=os.path.dirname(os.path.abspath(__file__)))
    p.add_argument("--name", default="study")
    a = p.parse_args()
    rows = load(a.csv)
    per_rotation = all(np.isfinite(r["seconds_per_rotation"]) for r in rows)
    figure(rows, "seconds_per_rotation" if per_rotation else "seconds_per_period",
           f"replay seconds per {'drum rotation' if per_rotation else 'period'}",
           os.path.join(a.to, f"{a.name}_time.png"))
    for r in rows:
        r["table_mib"] = r["table_bytes"] / 2**20
    figure(rows, "table_mib", "collision table on disk (MiB)",
           os.path.join(a.to, f"{a.name}_size.png"))
    made = [f"{a.name}_time.png", f"{a.name}_size.png"]
    if any(r.get("within_spread") in ("True", "False") for r in rows):
        spread_figure(rows, os.path.join(a.to, f"{a.name}_spread.png"))
        made.append(f"{a.name}_spread.png")
    write_text(os.path.join(a.to, f"{a.name}_summary.md"),
               summary(rows, "seconds_per_rotation" if per_rotation else "seconds_per_period"))
    print(f"wrote {', '.join(made)} and {a.name}_summary.md in {a.to}")


if __name__ == "__main__":
    main()
