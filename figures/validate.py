"""Figures of the long-horizon validation, from its output folder alone:

    /usr/bin/python3 figures/validate.py out/validate random cycle none [--to figures] [--name validate]

reads report-<chain>.json for each chain mode named (written by ``make
validate``: the full DEM, its twins perturbed at t1 and the extrapolation
in that mode, compared at every boundary) and writes
NAME_observables.png: the hot/cold gap, std(T) and Lacey's mixing
index against time, the twins as a band around the DEM, one line per
chain mode, and Eq. 9 of the extrapolations against the twins'.
"""
import argparse
import json
import os

from style import CHAINS, DEM, TWIN, save_figure  # first: matplotlib's file backend
import matplotlib.pyplot as plt
import numpy as np

from extrapolate.analysis.compare import Comparison


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("out", help="the validation's output folder")
    p.add_argument("chains", nargs="+", help="chain modes whose reports to draw")
    p.add_argument("--to", default=os.path.dirname(os.path.abspath(__file__)),
                   help="folder for the figure (default: this one)")
    p.add_argument("--name", default="validate", help="file name prefix (default validate)")
    a = p.parse_args()
    reports = {}
    for c in a.chains:
        with open(os.path.join(a.out, f"report-{c}.json")) as f:
            reports[c] = Comparison.from_json(json.load(f))
    first = next(iter(reports.values()))
    env = first.envelope
    rows = env["boundaries"]
    t = np.array([r["time"] for r in rows])
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5))
    for ax, (name, what) in zip(axes.flat, (("gap", "hot-cold gap (K)"),
                                            ("spread", "std(T) (K)"),
                                            ("lacey", "Lacey mixing index of the t0 labels"))):
        ax.fill_between(t, [r[name]["lo"] for r in rows], [r[name]["hi"] for r in rows],
                        color=TWIN, alpha=0.35, lw=0, label=f"DEM and {len(env['twins'])} twins")
        ax.plot(t, [r[name]["full_dem"] for r in rows], color=DEM, lw=1.2, label="full DEM")
        inside = []
        for c, rep in reports.items():
            er = rep.envelope["boundaries"]
            ax.plot(t, [r[name]["value"] for r in er], color=CHAINS.get(c, ("k", "-"))[0],
                    ls=CHAINS.get(c, ("k", "-"))[1], lw=1.2, label=f"extrapolated, chain {c}")
            inside.append(f"{c} {sum(r[name]['inside'] for r in er)}")
        ax.set_title(f"{what}\ninside the band (of {len(rows)}): {', '.join(inside)}",
                     fontsize=9)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
        if name == "spread":
            ax.set_yscale("log")
    axes[0, 0].legend(fontsize=8)
    ax = axes[1, 1]
    k = [b for b in first.boundaries if b["k"] > 0]
    tk = [b["time"] for b in k]
    for lab in env["twins"]:
        ax.plot(tk, [100 * b[lab]["eps_rel"] for b in k], color=TWIN, lw=0.8)
    for c, rep in reports.items():
        kb = [b for b in rep.boundaries if b["k"] > 0 and "extrapolated" in b]
        ax.plot([b["time"] for b in kb], [100 * b["extrapolated"]["eps_rel"] for b in kb], lw=1.2,
                color=CHAINS.get(c, ("k", "-"))[0], ls=CHAINS.get(c, ("k", "-"))[1],
                label=f"chain {c}")
    ax.plot([], [], color=TWIN, lw=0.8, label="twins")
    ax.set_title(f"Eq. 9, {first.cells} Voronoi cells", fontsize=9)
    ax.set_ylabel(r"$\varepsilon_{rel}$ (%)")
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, os.path.join(a.to, f"{a.name}_observables.png"), dpi=110)
    plt.close(fig)
    print(f"wrote {a.name}_observables.png in {a.to}")


if __name__ == "__main__":
    main()
