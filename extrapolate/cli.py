"""Command line: ``python3 -m extrapolate run RECORDING.h5 ... -o OUT.h5``."""
from __future__ import annotations

import argparse
import json
import sys

from .extrapolation import Settings, run
from .recording import RecordingError
from .replay import SCHEMES


def _positive_int(text):
    v = int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"must be a whole number >= 1, got {text}")
    return v


def _duration(text):
    if text.lower() in ("none", "unlimited", "inf"):
        return None
    return _positive_int(text)


def parser():
    p = argparse.ArgumentParser(prog="python3 -m extrapolate",
                                description="Long-time extrapolation of thermal DEM from one "
                                            "recorded period (Haydar, Martin & Bonnefoy 2023).")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run", help="pair, build the collision table, replay K periods",
                       description="Pair the particles at t1 with those at t0, build the "
                                   "collision table, and replay it period after period. "
                                   "All quantities SI: m, s, K, W/K, J/K.")
    r.add_argument("recording", help="recording HDF5 file (see data-contract.md)")
    r.add_argument("-o", "--output", required=True, help="extrapolation HDF5 file to write")
    r.add_argument("--periods", type=int, default=100, metavar="K",
                   help="number of periods tau = t1 - t0 to extrapolate after t1 (default 100)")
    r.add_argument("--sample-every", type=_positive_int, default=1, metavar="N",
                   help="sampling factor n: keep every N-th recorded contact sample; a kept "
                        "contact acts for N x (recording's sample_every) x dt seconds (default 1)")
    r.add_argument("--max-duration", type=_duration, default=10, metavar="STEPS",
                   help="maximum collision duration Delta t_c^max, in DEM steps (dt each); "
                        "longer collisions are split into pieces of at most this many steps, "
                        "rounded down to whole kept samples (at least one); 'none' keeps them "
                        "whole, which ignores that a long contact shares its particles with "
                        "others (default 10, the paper's setting)")
    r.add_argument("--scheme", choices=SCHEMES, default="exact",
                   help="paper: explicit Eqs. 7-8, one collision at a time; exact: each "
                        "collision as the exact two-body solution; dem: the DEM's explicit "
                        "scheme, all contacts of a sample at once (ignores --max-duration) "
                        "(default exact)")
    r.add_argument("--save-every", type=_positive_int, default=1, metavar="S",
                   help="store temperatures and positions every S-th period boundary "
                        "(and the last one) (default 1)")
    r.add_argument("--chunk-rows", type=_positive_int, default=1 << 22, metavar="ROWS",
                   help="collision-table rows read per chunk during replay (default 4194304, "
                        "about 100 MB)")
    r.add_argument("--quiet", action="store_true", help="no progress line")
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    settings = Settings(periods=args.periods, sample_every=args.sample_every,
                        max_duration=args.max_duration, scheme=args.scheme,
                        save_every=args.save_every, chunk_rows=args.chunk_rows)
    try:
        attrs = run(args.recording, args.output, settings, progress=not args.quiet)
    except (RecordingError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    summary = {k: (v.item() if hasattr(v, "item") else v) for k, v in attrs.items()
               if k.startswith(("seconds", "table_rows", "recorded_period", "energy", "unhonoured"))}
    print(json.dumps(summary, indent=1))
    return 0
