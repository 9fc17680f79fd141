"""Cumulative distribution of collision durations (the paper's Fig. 9).

    /usr/bin/python3 figures/collision_durations.py RECORDING.h5 -o figures/collision_durations.png

The fraction of recorded collisions (whole, unsplit) lasting at most d DEM
steps: the sampling factor n can be chosen where few collisions are shorter
than n x the recording's sample interval.  Reads the recording only.
"""
import argparse

from style import save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt
import numpy as np

from extrapolate.method.collisions import build_table, duration_cdf
from extrapolate.files.recording import read_recording


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("recording")
    ap.add_argument("-o", "--output", default="figures/collision_durations.png")
    args = ap.parse_args()
    rec = read_recording(args.recording)
    table = build_table(*rec.contacts())
    steps, F = duration_cdf(table["slots"] * rec.sample_every)
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.step(steps, 100 * F, where="post", color="C0")
    lines = []
    for n in (10, 20):
        below = 100 * F[np.searchsorted(steps, n, side="right") - 1] if steps[0] <= n else 0.0
        ax.axvline(n, color="0.6", lw=0.8, ls="--")
        lines.append(f"{below:.1f} % last at most {n} steps")
    ax.text(0.03, 0.95, "\n".join(lines), transform=ax.transAxes, va="top", fontsize=9,
            bbox=dict(facecolor="white", edgecolor="0.8"))
    ax.set_xscale("log")
    ax.set_xlabel(f"collision duration (DEM steps of {rec.dt:g} s)")
    ax.set_ylabel("collisions lasting at most that long (%)")
    ax.set_title(f"{len(table['slots'])} collisions in [t0, t1], contacts sampled every "
                 f"{rec.sample_every} steps", fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, args.output, dpi=120)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
