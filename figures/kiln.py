"""Figure of a bed heated through its shell, from its heating report alone:

    /usr/bin/python3 figures/kiln.py out/kiln/heating.json [--to figures] [--name kiln]

reads the report of ``extrapolate heating`` (written by ``make kiln``) and
writes NAME_heating.png: the bed's mean temperature and its spread (K)
against time (s) for the full DEM, its twins and each extrapolation, with
the wall temperature and the 50 and 90 % marks.
"""
import argparse
import json
import os

from style import CHAINS, DEM, TWIN, WALL, save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt

from extrapolate.analysis.heating import Heating


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("report", help="heating report (JSON) of extrapolate heating")
    p.add_argument("--to", default=os.path.dirname(os.path.abspath(__file__)),
                   help="folder for the figure (default: this one)")
    p.add_argument("--name", default="kiln", help="file name prefix (default kiln)")
    a = p.parse_args()
    with open(a.report) as f:
        rep = Heating.from_json(json.load(f))
    Tw, T0 = rep.wall_temperature, rep.start_temperature
    fig, (ax_m, ax_s) = plt.subplots(1, 2, figsize=(11, 4.2))
    styles = iter(CHAINS.values())
    for label, d in rep.series.items():
        if label.startswith("twin"):
            kw = dict(color=TWIN, lw=0.8, label="twins" if label == "twin1" else None)
        elif label == "full_dem":
            kw = dict(color=DEM, lw=1.6, label="full DEM")
        else:
            colour, ls = next(styles)
            kw = dict(color=colour, ls=ls, lw=1.4, label=label)
        ax_m.plot(d["time"], d["mean"], **kw)
        ax_s.plot(d["time"], d["spread"], **kw)
    for frac in rep.fractions:
        ax_m.axhline(T0 + frac * (Tw - T0), color="k", lw=0.5, ls=":")
        ax_m.text(ax_m.get_xlim()[0], T0 + frac * (Tw - T0), f" {int(100 * frac)} %",
                  va="bottom", fontsize=8)
    ax_m.axhline(Tw, color=WALL, lw=0.8)
    ax_m.set(xlabel="time (s)", ylabel="mean bed temperature (K)",
             title=f"bed from {T0:.0f} K, shell at {Tw:.0f} K")
    ax_s.set(xlabel="time (s)", ylabel="std of the bed's temperatures (K)", title="spread")
    ax_m.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    path = os.path.join(a.to, f"{a.name}_heating.png")
    save_figure(fig, path)
    print(f"figure written to {path}")


if __name__ == "__main__":
    main()
