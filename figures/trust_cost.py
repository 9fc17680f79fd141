"""What accuracy costs in DEM seconds, per drum, from the JSON that
evidence/trust_recorded.py writes (--json):

    /usr/bin/python3 figures/trust_cost.py out/trust_recorded.json [--to figures] [--name trust_cost]

One panel per drum: for windows of L = 4, 8, 16 recorded periods (the
recording cut into disjoint windows, each extrapolated by its own cycle),
the error of the late decay of std(T) against the DEM ensemble's (points:
each window; circles: their RMS), the jackknife's estimate of it from the
window alone (crosses: their RMS), against the DEM seconds the window cost
(until t0 and its L recorded periods); the spread of one DEM run's late
decay (the twins': the full DEM's own spread, grey band); the full DEM's
cost over 100 and 1,000 periods (dotted lines).  From a JSON with the
heating times (written since they were added), a row per drum: that
panel, and beside it the heating times (gap and std(T) to 50 and 25 %) of
the window ending at t1 against the DEM and twins' mean (points), each
one's interval sigma from the window alone (crosses), and one DEM run's
own spread of them (grey band).
"""
import argparse
import json
import os

from style import save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt
import numpy as np


def panel(ax, d):
    s = d["seconds"]
    plain = s["plain_period"] if s["plain_period"] == s["plain_period"] else s["recorded_period"]
    for L, w in sorted(d["windows"].items(), key=lambda kv: int(kv[0])):
        cost = s["until_t0"] + int(L) * s["recorded_period"]
        err = 100 * np.abs(w["errors"])
        ax.plot(np.full(len(err), cost), err, ".", color="C0", alpha=0.6)
        rms = np.sqrt(np.mean(err ** 2))
        ax.plot(cost, rms, "o", mfc="none", color="C0", ms=9)
        jk = [100 * v for v in w["jackknife"] if v is not None]
        if jk:
            ax.plot(cost, np.sqrt(np.mean(np.square(jk))), "x", color="C3", ms=9, mew=2)
        ax.annotate(f"R = {L}", (cost, rms), textcoords="offset points", xytext=(7, 0),
                    va="center", fontsize=7, color="C0")
    ax.axhspan(0, 100 * d["ensemble_late_spread"], color="0.85", zorder=0)
    for periods, style in ((100, ":"), (1000, "-.")):
        ax.axvline(s["until_t0"] + (d["R"] + periods) * plain, color="0.4", ls=style, lw=1)
    ax.set_xscale("log")
    ax.set_title(os.path.basename(d["folder"].rstrip("/")), fontsize=9)
    ax.set_xlabel("DEM seconds spent (until t0 + R recorded periods)")
    ax.set_ylabel("late decay error, %")


def heating_panel(ax, d):
    """The heating times of the windows ending at t1 against the DEM and
    twins' mean: |error| (points), the interval's sigma (crosses), the
    ensemble's own spread (grey band: its widest heating time's)."""
    s = d["seconds"]
    plain = s["plain_period"] if s["plain_period"] == s["plain_period"] else s["recorded_period"]
    spread = []
    for L, times in sorted(d.get("heating", {}).items(), key=lambda kv: int(kv[0])):
        cost = s["until_t0"] + int(L) * s["recorded_period"]
        err = [100 * abs(t["error"]) for t in times]
        ax.plot(np.full(len(err), cost), err, ".", color="C0", alpha=0.7)
        sig = [100 * t["sigma"] for t in times if t["sigma"] is not None]
        ax.plot(np.full(len(sig), cost), sig, "x", color="C3", ms=6)
        spread += [100 * t["spread"] for t in times]
        if err:
            ax.annotate(f"R = {L}", (cost, max(err)), textcoords="offset points",
                        xytext=(7, 0), va="center", fontsize=7, color="C0")
    if spread:
        ax.axhspan(0, max(spread), color="0.85", zorder=0)
    for periods, style in ((100, ":"), (1000, "-.")):
        ax.axvline(s["until_t0"] + (d["R"] + periods) * plain, color="0.4", ls=style, lw=1)
    ax.set_xscale("log")
    ax.set_title(os.path.basename(d["folder"].rstrip("/")) + ": heating times", fontsize=9)
    ax.set_xlabel("DEM seconds spent (until t0 + R recorded periods)")
    ax.set_ylabel("heating time error, %")


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("data", help="the JSON of evidence/trust_recorded.py --json")
    p.add_argument("--to", default="figures", help="folder of the figure (default figures)")
    p.add_argument("--name", default="trust_cost", help="file name stem (default trust_cost)")
    a = p.parse_args()
    data = json.load(open(a.data))
    heating = all("heating" in d for d in data)       # JSONs written before have none
    cols = 2 if heating else min(3, len(data))
    rows = len(data) if heating else -(-len(data) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.4 * rows), squeeze=False)
    if heating:                       # a row per drum: late decay, heating times
        for (a1, a2), d in zip(axes, data):
            panel(a1, d)
            heating_panel(a2, d)
    else:
        for ax, d in zip(axes.flat, data):
            panel(ax, d)
        for ax in list(axes.flat)[len(data):]:
            ax.axis("off")
    axes.flat[0].legend(handles=[
        plt.Line2D([], [], marker=".", ls="", color="C0", label="a window, against the DEM"),
        plt.Line2D([], [], marker="o", mfc="none", ls="", color="C0", label="their RMS"),
        plt.Line2D([], [], marker="x", ls="", color="C3", label="the jackknife's estimate"),
        plt.Rectangle((0, 0), 1, 1, color="0.85", label="one DEM's own spread"),
        plt.Line2D([], [], ls=":", color="0.4", label="full DEM, 100 periods"),
        plt.Line2D([], [], ls="-.", color="0.4", label="full DEM, 1,000 periods")],
        fontsize=6, loc="upper right")
    if heating:
        axes[0, 1].legend(handles=[
            plt.Line2D([], [], marker=".", ls="", color="C0",
                       label="a heating time from t1, against the DEM and twins"),
            plt.Line2D([], [], marker="x", ls="", color="C3", label="its interval's sigma"),
            plt.Rectangle((0, 0), 1, 1, color="0.85", label="one DEM's own spread")],
            fontsize=6, loc="upper right")
    fig.tight_layout()
    out = os.path.join(a.to, f"{a.name}.png")
    save_figure(fig, out, dpi=130)
    print(out)


if __name__ == "__main__":
    main()
