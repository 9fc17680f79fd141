"""The lifter drum's cross-section, from its recording:

    /usr/bin/python3 figures/lifters.py out/lifters/recording.h5 [--to figures] [--name lifters]

reads the recording (the scene it stores gives the shell and the lifters)
and writes NAME_cross_section.png: the DEM's bed at t0, at t1 and at the
last reference boundary in the drum's cross-section, each sphere coloured
by its temperature (K), the shell and the lifter plates where they were
then (the plates turn with the shell from the start of the spin-up, which
is spin_up_steps x dt before t0).
"""
import argparse
import json
import math
import os

from style import save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt
import numpy as np

from extrapolate.dem.bed_geometry import lifter_plates
from extrapolate.files.recording import read_recording
from extrapolate.files.series import load_series


def plates_at(scene, t, t0):
    """[(2, 2) m]: each plate's ends in the cross-section at time t (s)."""
    d = scene["derived"]
    start = t0 - d["spin_up_steps"] * scene["time"]["dt"]
    a = d["angular_velocity"] * (t - start)                     # rad, about +z
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    return [p[:2, :2] @ rot.T for p in lifter_plates(scene)]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("recording", help="recording of a scene with drum.lifters")
    p.add_argument("--to", default=os.path.dirname(os.path.abspath(__file__)),
                   help="folder for the figure (default: this one)")
    p.add_argument("--name", default="lifters", help="file name prefix (default lifters)")
    a = p.parse_args()
    rec = read_recording(a.recording, rows=False)
    scene = json.loads(rec.scene) if rec.scene else {}
    if not scene.get("drum", {}).get("lifters"):
        raise SystemExit(f"{a.recording}: no lifters in its scene")
    states = [("t0", rec.t0, rec.x0, rec.T0), ("t1", rec.t1, rec.x1, rec.T1)]
    if rec.reference_time is not None:
        ref = load_series(a.recording)
        states.append(("the last reference boundary", ref.time[-1], ref.position[-1],
                       ref.temperature[-1]))
    lo, hi = min(s[3].min() for s in states), max(s[3].max() for s in states)
    R = scene["drum"]["radius"]
    fig, axes = plt.subplots(1, len(states), figsize=(4.3 * len(states), 4.4))
    for ax, (when, t, x, T) in zip(axes, states):
        ax.add_patch(plt.Circle((0, 0), 100 * R, fill=False, color="0.5"))
        for plate in plates_at(scene, t, rec.t0):
            ax.plot(100 * plate[:, 0], 100 * plate[:, 1], color="k", lw=2.5)
        # the spheres' true size in the cross-section (points: the axes' scale)
        sc = ax.scatter(100 * x[:, 0], 100 * x[:, 1], c=T, cmap="coolwarm", vmin=lo, vmax=hi,
                        s=(72 * 4.0 / (2.4 * R * 100) * 100 * rec.radius) ** 2, linewidths=0)
        ax.set_title(f"the DEM at {when} ({t:.2f} s)", fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlim(-110 * R, 110 * R)
        ax.set_ylim(-110 * R, 110 * R)
        ax.set_xlabel("x (cm)")
    axes[0].set_ylabel("y (cm)")
    fig.colorbar(sc, ax=list(axes), label="temperature (K)", shrink=0.8)
    save_figure(fig, os.path.join(a.to, f"{a.name}_cross_section.png"), dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
