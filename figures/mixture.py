"""Figures of a size mixture, from a comparison report and its recording:

    /usr/bin/python3 figures/mixture.py out/mixture/report-cycle.json [--to figures] [--name mixture]

reads the report of ``extrapolate compare --report`` on a recording of
several sizes (``scenes/mixture.toml``) and the recording it names, and
writes NAME_classes.png (each size class's mean temperature, K, against time
after t1, s, and the small class's segregation, for the full DEM, its twins
and the extrapolation) and NAME_cross_section.png (the DEM's bed at t0 and
t1 in the drum's cross-section, coloured by size class: the small spheres
gathered in the core).
"""
import argparse
import json
import os

from style import DEM, EXT, TWIN, save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt
import numpy as np

from extrapolate.analysis.compare import Comparison
from extrapolate.observables import segregation, size_labels
from extrapolate.files.recording import read_recording


def classes(report, to, name):
    rows = [b for b in report.boundaries if "class_means" in b["full_dem"]]
    if not rows:
        raise SystemExit(f"{report.recording}: one size only: no classes to draw")
    labels = ["full_dem"] + [k for k in report.others if k.startswith("twin")] + \
        [k for k in report.others if not k.startswith("twin")]
    t = {lab: np.array([b["time"] for b in rows if lab in b]) for lab in labels}
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2))
    for lab in labels:
        style = (dict(color=DEM, lw=2) if lab == "full_dem" else dict(color=TWIN, lw=1)
                 if lab.startswith("twin") else dict(color=EXT, lw=1.5, ls="--"))
        means = np.array([b[lab]["class_means"] for b in rows if lab in b])
        for k, mark in zip(range(means.shape[1]), ("o", "s", "^", "v")):
            a.plot(t[lab] - t[lab][0], means[:, k], marker=mark, ms=3,
                   label=f"{lab}, class {k + 1}",
                   **style)
        seg = [b[lab]["segregation"][0] for b in rows if lab in b]
        b.plot(t[lab] - t[lab][0], seg, label=lab, **style)
    a.set_xlabel("time after t1 (s)")
    a.set_ylabel("mean temperature of the class (K)")
    a.set_title("each size class's mean temperature (class 1: the smallest)", fontsize=9)
    a.legend(fontsize=6, ncol=2)
    b.axhline(1.0, color="0.7", lw=0.8)
    b.set_xlabel("time after t1 (s)")
    b.set_ylabel("segregation of the smallest class")
    b.set_title("its mean distance from the bed's centroid over the bed's (1: mixed)",
                fontsize=9)
    b.legend(fontsize=7)
    save_figure(fig, os.path.join(to, f"{name}_classes.png"), dpi=100)
    plt.close(fig)


def cross_section(report, to, name):
    rec = read_recording(report.recording, rows=False)
    labels = size_labels(rec.radius)
    drum = json.loads(rec.scene)["drum"]["radius"] if rec.scene else None    # m
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.4))
    for ax, (when, x) in zip(axes, (("t0", rec.x0), ("t1", rec.x1))):
        if drum:
            ax.add_patch(plt.Circle((0, 0), 100 * drum, fill=False, color="0.6"))
        for k in range(labels.max() + 1):
            on = labels == k
            ax.scatter(100 * x[on, 0], 100 * x[on, 1], s=4 if k == 0 else 14,
                       color=("#e6550d", "#3182bd", "#31a354", "#756bb1")[k % 4],
                       label=f"r = {1000 * rec.radius[on][0]:.1f} mm", linewidths=0)
        seg = segregation(x, labels)
        ax.set_title(f"the DEM at {when} ({getattr(rec, when):.2f} s): segregation "
                     + ", ".join(f"{s:.3f}" for s in seg), fontsize=8)
        ax.set_aspect("equal")
        ax.set_xlabel("x (cm)")
        ax.set_ylabel("y (cm)")
        ax.legend(fontsize=7, loc="upper right")
    save_figure(fig, os.path.join(to, f"{name}_cross_section.png"), dpi=100)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("report", help="comparison report (JSON) of extrapolate compare --report")
    p.add_argument("--to", default=os.path.dirname(os.path.abspath(__file__)),
                   help="folder for the figures (default: this one)")
    p.add_argument("--name", default="mixture", help="file name prefix (default mixture)")
    a = p.parse_args()
    with open(a.report) as f:
        report = Comparison.from_json(json.load(f))
    classes(report, a.to, a.name)
    cross_section(report, a.to, a.name)


if __name__ == "__main__":
    main()
