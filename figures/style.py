"""The figures' one look: the palette every figure script draws with (the
full DEM, its twins, the extrapolation, the hot and cold groups, the chains)
and the one way they are saved (whole or not at all).  Imported by every
script here before pyplot: it selects matplotlib's file backend (Agg)."""
import os

import matplotlib

matplotlib.use("Agg")

from extrapolate.files.outputs import replacing  # noqa: E402

DEM = "#1f3b73"         # the full DEM
TWIN = "#7f7f7f"        # its twins (perturbed at t1)
EXT = "#d95f02"         # the extrapolation
HOT, COLD = "#c0392b", "#2471a3"
WALL = "#b2182b"        # a heated wall's temperature
#: colour and line style of each chain mode, in the order the CLI lists them
CHAINS = {"random": ("#d95f02", "--"), "cycle": ("#1b9e77", "-."), "none": ("#7570b3", ":")}


def save_figure(fig, path, **options):
    """matplotlib's ``fig.savefig(path, **options)``, appearing under `path`
    only when complete (written beside it, then renamed); its folder made
    if it is not there."""
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with replacing(path) as tmp:
        fig.savefig(tmp, format=os.path.splitext(path)[1][1:] or None, **options)
