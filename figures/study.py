"""Figures of an accuracy/cost study (`python3 -m extrapolate study`), from
its CSV alone:

    /usr/bin/python3 figures/study.py STUDY.csv [--to figures] [--name study]

writes NAME_time.png (errors against replay seconds per drum rotation, the
Pareto fronts drawn, the paper's settings n = 10, maximum 10 steps ringed)
and NAME_size.png (the same errors against the table's size on disk); the
errors: mean eps_rel against the full DEM, and the recorded period's own
error (sampling and splitting alone).
"""
import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from extrapolate.outputs import save_figure, write_text  # noqa: E402
from extrapolate.study import PAPER, pareto  # noqa: E402

MARKERS = {"paper": "o", "exact": "s", "dem": "^"}


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("pairing_period_s", "tau_rotations", "eps_rel_mean", "eps_rel_worst",
                  "recorded_max_error_K", "seconds_per_period", "seconds_per_rotation",
                  "table_bytes", "sample_factor"):
            r[k] = float(r[k])
    return rows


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


def summary(rows, cost):
    """Markdown: the Pareto points, the recommendation, and the paper's
    Table 8 question (table size and time per rotation against the pairing
    period, at the paper's settings), all from the measured rows."""
    from extrapolate.study import recommend
    x = np.array([r[cost] for r in rows])
    lines = ["| pairing period s | n | max duration (steps) | scheme | replay s per "
             + ("rotation" if cost == "seconds_per_rotation" else "period")
             + " | mean eps_rel | worst eps_rel | recorded period max error K | table MiB |",
             "|---|---|---|---|---|---|---|---|---|"]
    for key in ("eps_rel_mean", "recorded_max_error_K"):
        front = pareto(x, [r[key] for r in rows])
        lines.append(f"| **Pareto on {key}** | | | | | | | | |")
        for r in sorted((r for r, k in zip(rows, front) if k), key=lambda r: r[cost]):
            lines.append(f"| {r['pairing_period_s']:.3g} | {int(r['sample_factor'])} | "
                         f"{r['max_duration']} | {r['scheme']} | {r[cost]:.3g} | "
                         f"{r['eps_rel_mean']:.2%} | {r['eps_rel_worst']:.2%} | "
                         f"{r['recorded_max_error_K']:.3g} | {r['table_bytes'] / 2**20:.1f} |")
    lines += ["", *("- " + t for t in recommend(rows, cost=cost)),
              *("- " + t for t in recommend(rows, levels=(1e-3, 1e-2), error="recorded_max_error_K",
                                            cost=cost)), ""]
    lines += ["Table 8's question, at the paper's settings (n = 10, maximum 10 steps, exact):", "",
              "| pairing period s | rotations | table rows | table MiB | replay s per rotation | "
              "mean eps_rel |", "|---|---|---|---|---|---|"]
    for r in sorted((r for r in rows if r["sample_factor"] == PAPER["sample_factor"]
                     and r["max_duration"] == str(PAPER["max_duration"])
                     and r["scheme"] == "exact"), key=lambda r: r["pairing_period_s"]):
        lines.append(f"| {r['pairing_period_s']:.3g} | {r['tau_rotations']:.3g} | {r['rows']} | "
                     f"{r['table_bytes'] / 2**20:.1f} | {r['seconds_per_rotation']:.3g} | "
                     f"{r['eps_rel_mean']:.2%} |")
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
    write_text(os.path.join(a.to, f"{a.name}_summary.md"),
               summary(rows, "seconds_per_rotation" if per_rotation else "seconds_per_period"))
    print(f"wrote {a.name}_time.png, {a.name}_size.png and {a.name}_summary.md in {a.to}")


if __name__ == "__main__":
    main()
