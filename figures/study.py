"""Figures of an accuracy/cost study (`python3 -m extrapolate study`), from
its CSV alone:

    /usr/bin/python3 figures/study.py STUDY.csv [--to figures] [--name study]

writes NAME_time.png (mean eps_rel against replay seconds per period, the
Pareto front drawn, the paper's settings n = 10, maximum 10 steps ringed)
and NAME_size.png (the same error against the table's size on disk).
"""
import argparse
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from extrapolate.study import PAPER, pareto  # noqa: E402

MARKERS = {"paper": "o", "exact": "s", "dem": "^"}


def load(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("pairing_period_s", "eps_rel_mean", "eps_rel_worst", "seconds_per_period",
                  "table_bytes", "sample_factor"):
            r[k] = float(r[k])
    return rows


def panel(rows, x_key, x_label, path, title):
    x = np.array([r[x_key] for r in rows])
    y = 100 * np.array([r["eps_rel_mean"] for r in rows])
    taus = sorted({r["pairing_period_s"] for r in rows})
    colors = dict(zip(taus, plt.cm.viridis(np.linspace(0.1, 0.85, len(taus)))))
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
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
    ax.set_xlabel(x_label)
    ax.set_ylabel(r"mean $\varepsilon_{rel}$ over the reference periods (%)")
    handles = [plt.Line2D([], [], ls="", marker=m, color="0.4", label=f"scheme {s}")
               for s, m in MARKERS.items()]
    handles += [plt.Line2D([], [], ls="", marker="o", color=c, label=f"pairing period {t:.3g} s")
                for t, c in colors.items()]
    handles += [plt.Line2D([], [], color="0.3", label="Pareto front"),
                plt.Line2D([], [], ls="", marker="o", mfc="none", mec="crimson",
                           label="paper's settings (n 10, max 10 steps)")]
    ax.legend(handles=handles, fontsize=7, loc="best")
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("csv")
    p.add_argument("--to", default=os.path.dirname(os.path.abspath(__file__)))
    p.add_argument("--name", default="study")
    a = p.parse_args()
    rows = load(a.csv)
    panel(rows, "seconds_per_period", "replay seconds per period",
          os.path.join(a.to, f"{a.name}_time.png"), "Error against time")
    for r in rows:
        r["table_mib"] = r["table_bytes"] / 2**20
    panel(rows, "table_mib", "collision table on disk (MiB)",
          os.path.join(a.to, f"{a.name}_size.png"), "Error against table size")
    print(f"wrote {a.name}_time.png and {a.name}_size.png in {a.to}")


if __name__ == "__main__":
    main()
