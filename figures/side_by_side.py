"""What a trusted answer costs recorded side by side: the wall clock and DEM
seconds of K replicates (K = 1, 2, 8, 16, 64) for an answer within 3 and 1 %
on three drums, against the full DEM over 100 and 1,000 periods
(docs/trust.md section 19).

    /usr/bin/python3 figures/side_by_side.py figures/side_by_side_inputs.json
        [--to figures] [--name side_by_side]

The inputs (each drum's paces, interval and pairing bias, each marked
measured or projected, with its source) are a JSON file; every number the
table and figure give from them is the model's (extrapolate.analysis.cost:
projected), but where the inputs hold a measured one (`measured`: {K:
{"wall_s", "dem_s"}} at one tolerance's periods), printed beside it.
Writes NAME.png and NAME.md (the table) into --to.
"""
import argparse
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import style  # noqa: E402  (before pyplot: the file backend)
import matplotlib.pyplot as plt  # noqa: E402

from extrapolate.analysis import cost  # noqa: E402
from extrapolate.analysis.cross_validation import Debiased  # noqa: E402
from extrapolate.files.outputs import write_text  # noqa: E402

WORKERS = (1, 2, 8, 16, 64)
TOLERANCES = (0.03, 0.01)
HORIZONS = (100, 1000)


def costs(d, tolerance, horizon, workers=WORKERS, periods=None, until=None):
    """{K: Cost} of the drum `d` (the inputs' entry); periods: in all,
    given; until: s to t0 instead of the drum's."""
    p = d["pairing"]
    pairing = None if p is None else Debiased(1.0, None, p["tables"], p["per_pairing"],
                                               p["per_pairing_error"], 0.0, False)
    return {K: cost.model(d["until_s"] if until is None else until, d["recorded_s"],
                          d["plain_s"], d["start_s"], d["sampling"], d["recorded_periods"],
                          horizon, tolerance, K, pairing, periods)
            for K in workers}


def measured(d, K):
    """The note of a measured wall clock beside the model's at its periods
    (the bed made before: until t0 without it)."""
    m = d.get("measured", {}).get(str(K))
    if m is None:
        return ""
    c = costs(d, TOLERANCES[0], HORIZONS[0], [K], m["periods"], d["until_s"] - m["bed_s"])[K]
    return (f" (measured {m['wall_s']:.0f} s for {m['periods']} periods from a bed made "
            f"before; the model {c.wall_recorded:.0f} s)")


def table(inputs):
    """The markdown table: per drum, tolerance and K, the periods needed,
    the wall clock and DEM seconds (projected), the full DEM over each
    horizon, and what was measured."""
    lines = ["| drum | within | K | periods needed | each replicate | wall clock to t1 | "
             "DEM seconds to t1 | full DEM to t1 + 100 periods | full DEM to t1 + 1,000 periods |",
             "|---|---|---|---|---|---|---|---|---|"]
    for name, d in inputs["drums"].items():
        for tol in TOLERANCES:
            by_h = {h: costs(d, tol, h) for h in HORIZONS}
            for K in WORKERS:
                c = by_h[HORIZONS[0]][K]
                if c.needed_workers is None:
                    lines.append(f"| {name} | {tol:.0%} | {K} | out of reach (the pairing "
                                 "bias of K pairings a round) | | | | | |")
                    continue
                full = [by_h[h][K].gain_wall * by_h[h][K].wall_recorded for h in HORIZONS]
                seen = measured(d, K) if tol == TOLERANCES[0] else ""
                lines.append(f"| {name} | {tol:.0%} | {K} | {c.needed_workers} p | "
                             f"{c.per_worker} p | {c.wall_recorded:,.0f} s p{seen} | "
                             f"{c.dem_recorded:,.0f} s p | {full[0]:,.0f} s p | "
                             f"{full[1]:,.0f} s p |")
    return "\n".join(lines)


def figure(inputs, path):
    drums = inputs["drums"]
    fig, axes = plt.subplots(1, len(drums), figsize=(4.2 * len(drums), 3.6), squeeze=False)
    for ax, (name, d) in zip(axes[0], drums.items()):
        for tol, style_ in zip(TOLERANCES, ("-", "--")):
            c = costs(d, tol, HORIZONS[0])
            ks = [K for K in WORKERS if c[K].needed_workers is not None]
            ax.plot(ks, [c[K].wall_recorded for K in ks], style_, color=style.EXT, marker="o",
                    label=f"within {tol:.0%}, wall clock (projected)")
            ax.plot(ks, [c[K].dem_recorded for K in ks], style_, color=style.TWIN, marker=".",
                    label=f"within {tol:.0%}, DEM seconds (projected)")
        for h, ls in zip(HORIZONS, (":", "-.")):        # to the answer's t1 and h periods on
            c = costs(d, TOLERANCES[0], h)
            ks = [K for K in WORKERS if c[K].needed_workers is not None]
            ax.plot(ks, [c[K].gain_wall * c[K].wall_recorded for K in ks], ls, color=style.DEM,
                    lw=1, label=f"full DEM, t1 + {h:,} periods")
        seen = d.get("measured", {})
        for n, (K, m) in enumerate(sorted(seen.items())):
            at = costs(d, TOLERANCES[0], HORIZONS[0], [int(K)], m["periods"],
                       d["until_s"] - m["bed_s"])[int(K)]
            ax.plot([int(K)], [m["wall_s"]], "s", color="k", mfc="none",
                    label=None if n else f"measured wall clock, {m['periods']} periods")
            ax.plot([int(K)], [at.wall_recorded], "x", color="k",
                    label=None if n else "the model there")
        ax.set(xscale="log", yscale="log", xlabel="replicates side by side, K",
               ylabel="s to the answer's t1", title=name)
        ax.set_xticks(WORKERS, [str(K) for K in WORKERS])
    axes[0][0].legend(fontsize=6, loc="upper right")
    fig.tight_layout()
    style.save_figure(fig, path, dpi=130)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("inputs")
    ap.add_argument("--to", default=os.path.join(ROOT, "figures"))
    ap.add_argument("--name", default="side_by_side")
    a = ap.parse_args()
    with open(a.inputs) as f:
        inputs = json.load(f)
    text = table(inputs)
    print(text)
    os.makedirs(a.to, exist_ok=True)
    write_text(os.path.join(a.to, a.name + ".md"), text + "\n")
    figure(inputs, os.path.join(a.to, a.name + ".png"))


if __name__ == "__main__":
    main()
