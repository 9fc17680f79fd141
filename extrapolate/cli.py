"""Command line: ``extrapolate run|compare|heating|check|plot|study|sweep|merge|compact|vtk``
(also ``python3 -m extrapolate``)."""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import json
import os
import sys
import warnings

import numpy as np

from .analysis import (compare, cross_validation, estimators, heating, plot, study, sweep, trust,
                       verdicts)
from .errors import RecordingError, SettingError
from .files import compact, outputs, parts, vtk
from .files.extrapolation_file import ATTRIBUTE_UNITS, PRINTED
from .files.inputs import open_inputs
from .method import chain as chains
from .method.conductance import LAWS
from .method.extrapolation import Settings
from .method.replay import SCHEMES
from .method.thermal_case import ThermalCase
from .pipeline.run import preflight, run
from .pipeline import replicates
from .progress import Progress

#: fewer particles than this per Voronoi cell on average, and a cell mean is noise
MIN_PER_CELL = 10


def _int(text):
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None


#: the largest count an option takes (what a C int holds)
LARGEST = 2**31 - 1


def _count(low):
    """An option's type: a whole number from `low` to LARGEST."""
    def count(text):
        v = _int(text)
        if not low <= v <= LARGEST:
            raise argparse.ArgumentTypeError(f"must be a whole number from {low} to {LARGEST}, "
                                             f"got {text}")
        return v
    return count


#: option types the evidence scripts share (`_periods` is run's alone)
positive_int, _periods = _count(1), _count(0)


def _gib(text):
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a size in GiB, got {text!r}") from None
    if not 0 <= v < 2**33:
        raise argparse.ArgumentTypeError(f"must be a finite size in GiB >= 0, got {text}")
    return int(v * 2**30)


def _fraction(text):
    """A fraction strictly between 0 and 1."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not 0 < v < 1:
        raise argparse.ArgumentTypeError(f"must be a fraction between 0 and 1, got {text}")
    return v


def seed_number(text):
    """A seed of numpy's generators, stored as a 64-bit attribute."""
    v = _int(text)
    if not 0 <= v < 2**63:
        raise argparse.ArgumentTypeError(f"must be a whole number from 0 to 2**63 - 1, got {text}")
    return v


def _scale(text):
    """A conductance scale: a finite number > 0, or auto."""
    if text == "auto":
        return text
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number > 0 or auto, got {text!r}") from None
    if not (np.isfinite(v) and v > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0 or auto, got {text}")
    return v


def _duration(text):
    if text.lower() in ("none", "unlimited", "inf"):
        return None
    return positive_int(text)


def _twin_option(p, text="recording of a twin DEM (repeat for several)"):
    p.add_argument("--twin", metavar="TWIN.h5", action="append", default=[], help=text)


def _report_options(p, what="report"):
    """--report FILE, --timing-periods P of a command that reports."""
    p.add_argument("--timing-periods", type=positive_int, default=100, metavar="P",
                   help="periods in the timing table's totals (default 100)")
    p.add_argument("--report", metavar="FILE", help=f"also write the {what} as JSON to FILE")


def _scheme_option(p, default):
    p.add_argument("--scheme", choices=SCHEMES, default=default,
                   help="replay scheme (default %(default)s)")


def _quiet_option(p):
    p.add_argument("--quiet", action="store_true", help="no progress line")


def _chain_options(r, D):
    """run's options of the chain of tables."""
    r.add_argument("--chain", choices=("auto",) + chains.MODES, default=D.chain,
                   help="a recording of R >= 2 periods (time.recorded_periods): random: "
                        "each period replays one of them drawn at random (seeded); cycle: "
                        "them in their recorded order; blocks: from one drawn at random "
                        "(seeded) on in their recorded order to the last, again and again; "
                        "none: the last one alone, with its own pairing; auto: cycle with two "
                        "tables or more (default %(default)s)")
    r.add_argument("--group", type=positive_int, default=D.group, metavar="M",
                   help="extrapolated period (pairing period) of M recorded periods: tables "
                        "of M consecutive recorded periods each, cut from the recording's "
                        "end (default %(default)s)")
    r.add_argument("--tables", type=positive_int, default=None, metavar="L",
                   help="chain the last L tables only (default: all the recording holds)")
    r.add_argument("--chain-seed", type=seed_number, default=D.chain_seed, metavar="SEED",
                   help="seed of the random and blocks chains (default %(default)s)")


def _case_options(r):
    """run's options of another thermal case."""
    case = r.add_argument_group(
        "another thermal case", "the same recorded flow with other thermal properties (no new "
        "DEM): conductances computed from the recorded overlaps; T(t1) is the recorded periods "
        "replayed from the case's T(t0); `compare` refuses the result (the DEM is not its "
        "reference)")
    case.add_argument("--conductivity", type=float, metavar="K",
                      help="W/(m K), every particle (default: the recording's)")
    case.add_argument("--specific-heat", type=float, metavar="CP",
                      help="J/(kg K): heat capacity = mass x CP (default: the recording's)")
    case.add_argument("--law", choices=tuple(LAWS),
                      help="conductance law (default: the recording's): yade, 2 (k1 + k2) r1 "
                           "r2 / d; kern, the lens radius; paper, the seed paper's 4 k1 k2 / "
                           "(k1 + k2) sqrt(A), A the lens's area (LIGGGHTS')")
    case.add_argument("--young", type=float, metavar="PA",
                      help="the real material's Young's modulus, Pa: an area law (kern, "
                           "paper) conducts through the contact the real material would make "
                           "under the same force, the recorded overlaps times (E*_dem / "
                           "E*)^(2/3) (LIGGGHTS' area correction; the power 1 with the linear "
                           "contact law); the DEM's modulus from the recording's scene")
    case.add_argument("--poisson", type=float, metavar="NU",
                      help="the real material's Poisson's ratio, with --young (default: the "
                           "DEM's)")
    case.add_argument("--initial", metavar="SPEC",
                      help="T(t0): halves:AXIS (the half with the smaller coordinate along x, y "
                           "or z hot, at the scene's hot and cold temperatures), "
                           "layers:AXIS[:COUNT] (COUNT layers, default 4, hot first) or a .npy "
                           "file of N temperatures in K (default: the recording's)")


def _recordings_argument(p, what):
    """The recording argument of run, check and compare: one, or replicates
    of one scene to pool."""
    p.add_argument("recording", nargs="+", metavar="RECORDING",
                   help=f"{what}; more than one: replicates of one scene (`extrapolate "
                        "replicates`), their recorded periods pooled, the first's own last "
                        "(its t1, reference and twins)")


def _run_parser(sub, D):
    r = sub.add_parser("run", help="pair, build the collision table, replay K periods",
                       description="Pair the particles at t1 with those at t0, build the "
                                   "collision table, and replay it period after period. "
                                   "All quantities SI: m, s, K, W/K, J/K.")
    _recordings_argument(r, "recording HDF5 file (see docs/data-contract.md)")
    r.add_argument("-o", "--output", required=True, help="extrapolation HDF5 file to write")
    r.add_argument("--periods", type=_periods, default=D.periods, metavar="K",
                   help="number of periods tau = t1 - t0 to extrapolate after t1 "
                        "(default %(default)s)")
    r.add_argument("--sample-factor", type=positive_int, default=None, metavar="N",
                   help="sampling factor n: keep every N-th recorded contact sample; a kept "
                        "contact acts for N x (recording's sample_every) x dt seconds "
                        f"(default {D.sample_factor})")
    r.add_argument("--sample-every", type=positive_int, default=None, help=argparse.SUPPRESS)
    r.add_argument("--max-duration", type=_duration, default=D.max_duration, metavar="STEPS",
                   help="maximum collision duration Delta t_c^max, in DEM steps (dt each); "
                        "longer collisions are split into pieces of at most this many steps, "
                        "rounded down to whole kept samples (at least one); 'none' keeps them "
                        "whole, which ignores that a long contact shares its particles with "
                        "others (default %(default)s, the paper's setting)")
    r.add_argument("--scheme", choices=SCHEMES, default=D.scheme,
                   help="paper: explicit Eqs. 7-8, one collision at a time; exact: each "
                        "collision as the exact two-body solution; dem: the DEM's explicit "
                        "scheme, all contacts of a sample at once (ignores --max-duration) "
                        "(default %(default)s)")
    _chain_options(r, D)
    _case_options(r)
    r.add_argument("--conductance-scale", type=_scale, default=D.conductance_scale,
                   metavar="C|auto",
                   help="every replayed conductance times C; auto: where the recording's "
                        "cross-validation (extrapolate check) finds a bias of "
                        f"{cross_validation.DEBIAS * 100:.0f} %% or more, the C that removes the "
                        "default cycle's bias a period as it measures it (the tables' own, and "
                        "what a pairing adds over the R periods of a round; needs "
                        f"{cross_validation.MIN_RECORDED} recorded periods with the DEM's "
                        "temperatures), "
                        "else 1. Measured against twins it helped on some drums and not on "
                        "others (docs/trust.md section 17): not the default (default "
                        "%(default)s)")
    r.add_argument("--save-every", type=positive_int, default=D.save_every, metavar="S",
                   help="store temperatures and positions every S-th period boundary "
                        "(and the last one) (default %(default)s)")
    r.add_argument("--chunk-rows", type=positive_int, default=D.chunk_rows, metavar="ROWS",
                   help="collision-table rows read per chunk during replay (default "
                        "%(default)s, about 100 MB)")
    r.add_argument("--cache", type=_gib, default=None, metavar="GIB",
                   help="memory the replay may keep its prepared tables in, GiB; tables larger "
                        "than this are read from disk every period (default: half the memory "
                        "available when it starts; more than all of it is capped, with a "
                        "warning)")
    r.add_argument("--no-interval", dest="interval", action="store_false",
                   help="do not compute the interval of the heating times (a jackknife over "
                        "the recorded periods: a few extrapolations of 30 periods)")
    _quiet_option(r)


def _run(args):
    factor = args.sample_factor
    if args.sample_every is not None:
        print("warning: --sample-every is deprecated, and will go: use --sample-factor",
              file=sys.stderr)
        if factor is not None and factor != args.sample_every:
            raise ValueError(f"--sample-factor {factor} and --sample-every {args.sample_every} "
                             "disagree (they are the same option)")
        factor = args.sample_every
    settings = Settings(periods=args.periods,
                        sample_factor=Settings.sample_factor if factor is None else factor,
                        max_duration=args.max_duration, scheme=args.scheme,
                        save_every=args.save_every, chunk_rows=args.chunk_rows,
                        cache_bytes=args.cache, chain=args.chain, chain_seed=args.chain_seed,
                        group=args.group, tables=args.tables,
                        case=ThermalCase(args.conductivity, args.specific_heat, args.law,
                                         args.initial, args.young, args.poisson))
    scale, found, chosen, rec = args.conductance_scale, None, {}, None
    if len(args.recording) > 1:        # pooled once, for the run and its interval
        rec = preflight(args.recording, args.output, settings)
    if scale == "auto":                # measured once the run's own checks have passed
        rec = rec or preflight(args.recording, args.output, settings)
        other = ("another thermal case (the pairing's bias is measured on the DEM's own)"
                 if settings.case.given else
                 "not the default chain (the scale is measured for the cycle of every "
                 "recorded period, one a period)" if args.chain not in ("auto", "cycle")
                 or args.group != 1 or args.tables is not None else None)
        scale, found, why = _debiased_scale(rec, args.scheme, other)
        chosen = {"conductance_scale": scale, "conductance_scale_why": why}
    settings = dataclasses.replace(settings, conductance_scale=scale)
    answered = args.interval and not settings.case.given
    # heating times of the recording's T(t0) labels: every case but another T(t0)
    timed = args.interval and settings.case.initial is None

    def interval(attrs, tables):      # measured once, kept in the extrapolation for compare
        if attrs.get("wall_temperature") is not None:
            return {}
        return trust.interval_attributes(rec or args.recording[0], attrs, tables, args.scheme,
                                         found)
    attrs = run(args.recording, args.output, settings, progress=not args.quiet,
                extra=interval if answered else None, rec=rec)
    shown = {k: (v.item() if hasattr(v, "item") else v) for k, v in attrs.items()
             if k in PRINTED}
    shown.update(chosen)
    shown["units"] = {k: ATTRIBUTE_UNITS[k] for k in shown if k in ATTRIBUTE_UNITS}
    if timed and attrs.get("wall_temperature") is None:
        shown.update(_answer(args.recording, args.output, args.scheme))
    print(json.dumps(shown, indent=1))
    return 0


def _compare_parser(sub, D):
    c = sub.add_parser("compare", help="extrapolation (and a twin DEM) against the full DEM",
                       description="At every period boundary in both files: hot and cold "
                                   "group means, Voronoi-cell errors (the paper's Eq. 9), "
                                   "exchanged-energy error (Eq. 10), energy drift; the "
                                   "recorded period's own error; the timing table.")
    _recordings_argument(c, "recording with reference periods (the full DEM)")
    c.add_argument("extrapolation", help="extrapolation of that recording")
    _twin_option(c, "recording of a twin DEM (same scene, time.perturbation > 0; repeat for "
                    "several, perturbed at t1 with time.perturb_at=\"t1\" and time.twin = 1, "
                    "2, ...): its errors are the yardstick")
    c.add_argument("--cells", type=positive_int, default=None,
                   help=f"Voronoi cells, seeds drawn among the DEM's particles (default "
                        f"{compare.CELLS}, or one per {compare.PER_CELL} particles on a smaller "
                        "bed)")
    c.add_argument("--seed", type=seed_number, default=0,
                   help="seed of the Voronoi seeds (default 0)")
    c.add_argument("--cell-counts", type=positive_int, nargs="+", default=(), metavar="C",
                   help="also the mean eps_rel over the boundaries for each of these cell "
                        "counts (against the twins' median with --twin)")
    _report_options(c)
    c.add_argument("--json", action="store_true", help="print the report as JSON")


def _compare(args):
    outputs.refuse_overwrite([*args.recording, args.extrapolation, *args.twin], [args.report])
    out = compare.report(open_inputs(args.recording, [args.extrapolation], args.twin),
                         args.cells, args.seed, args.cell_counts, args.timing_periods)
    if args.report:
        outputs.write_text(args.report, json.dumps(out.as_json(), indent=1))
    print(json.dumps(out.as_json(), indent=1) if args.json else compare.summary(out))
    if out.particles_per_cell["mean"] < MIN_PER_CELL:
        print(f"warning: {out.particles_per_cell['mean']:.1f} particles per cell on "
              f"average: cell means are noise; use fewer --cells", file=sys.stderr)
    return 0


def _heating_parser(sub, D):
    ht = sub.add_parser("heating", help="a bed heated through its shell: DEM, twins and "
                                        "extrapolations",
                        description="For a recording of a drum with wall_conduction (with "
                                    "reference periods): the bed's mean temperature and spread "
                                    "against time, from t0, for the DEM, each twin and each "
                                    "extrapolation; the times the mean takes to cover 50 and 90 "
                                    "% of the way to the wall temperature, and whether each "
                                    "extrapolation's lies within the DEM's and the twins'; "
                                    "the cost table.")
    ht.add_argument("recording", help="recording with reference periods (the full DEM)")
    ht.add_argument("extrapolations", nargs="+", help="extrapolations of that recording")
    _twin_option(ht)
    _report_options(ht)


def _heating(args):
    outputs.refuse_overwrite([args.recording, *args.extrapolations, *args.twin],
                             [args.report])
    out = heating.report(open_inputs(args.recording, args.extrapolations, args.twin),
                         args.timing_periods)
    if args.report:
        outputs.write_text(args.report, json.dumps(out.as_json(), indent=1))
    print(heating.summary(out))
    return 0


def _study_parser(sub, D):
    st = sub.add_parser("study", help="what accuracy costs: sweep pairing period, chain, n, "
                                      "maximum duration, scheme",
                        description="For each recording (with reference periods; recorded "
                                    "finely, e.g. time.sample_every=1; several recorded periods "
                                    "serve longer pairing periods and chains) and each grid "
                                    "point, extrapolate over the reference periods and compare "
                                    "with the DEM and, given twins, with the DEM's own spread. "
                                    "Writes a CSV, prints the Pareto points and a "
                                    "recommendation.")
    st.add_argument("recordings", nargs="+", help="recordings (one, with --twin)")
    _twin_option(st, "a twin DEM of the recording perturbed at t1 (repeat for several): "
                     "observables against the DEM's own spread, and the recommendation")
    st.add_argument("--groups", type=positive_int, nargs="+", default=None, metavar="M",
                    help="pairing periods of M recorded periods (default 1 2 4, those the "
                         "recording holds)")
    st.add_argument("--chains", nargs="+", choices=chains.MODES, default=None,
                    help="chain modes (default none cycle random)")
    st.add_argument("--tables", type=positive_int, nargs="+", default=None, metavar="L",
                    help="chains of the last L tables (default 2 4 8, those that fit)")
    st.add_argument("--csv", required=True, help="CSV file to write (one row per point)")
    st.add_argument("--grid", choices=("full", "small"), default="full",
                    help="full: n 1 2 5 10 20, maximum duration 1 5 10 20 50 100 none steps, "
                         "every scheme; small: n 1 5, maximum 1 10 none (default full)")
    st.add_argument("--cells", type=positive_int, default=40, help="Voronoi cells (default 40)")
    st.add_argument("--seed", type=seed_number, default=0,
                    help="seed of the Voronoi seeds and random chains (default 0)")
    st.add_argument("--workers", type=positive_int, default=1,
                    help="points measured in parallel (default 1: timings alone on a core)")


def _study(args):
    grid = dict(study.GRID if args.grid == "full" else study.SMALL_GRID)
    for key, given in (("group", args.groups), ("chain", args.chains), ("tables", args.tables)):
        if given:
            grid[key] = tuple(given)
    rows = study.study(args.recordings, grid, args.cells, args.seed, args.csv,
                       args.workers, progress=lambda m: print(m, file=sys.stderr),
                       twins=args.twin)
    print(study.summary(rows, bool(args.twin)))
    return 0


def _sweep_parser(sub, D):
    sw = sub.add_parser("sweep", help="one recording, many thermal cases (no new DEM)",
                        description="Extrapolate one recording once per thermal case (every "
                                    "combination of the values given), each into OUTDIR/"
                                    "NAME.h5, on a process pool or a Dask cluster; "
                                    "OUTDIR/sweep.csv lists each "
                                    "case's times (s after t1) for the gap and std(T) to fall "
                                    "to 50 and 25 % and its seconds.")
    sw.add_argument("recording", help="recording HDF5 file (with contact overlaps)")
    sw.add_argument("-o", "--outdir", required=True, help="folder for the files and sweep.csv")
    sw.add_argument("--conductivity", type=float, nargs="+", default=(), metavar="K",
                    help="W/(m K), one case per value")
    sw.add_argument("--specific-heat", type=float, nargs="+", default=(), metavar="CP",
                    help="J/(kg K), one case per value")
    sw.add_argument("--law", choices=tuple(LAWS), nargs="+", default=())
    sw.add_argument("--initial", nargs="+", default=(), metavar="SPEC",
                    help="as for run --initial, one case per value")
    sw.add_argument("--young", type=float, nargs="+", default=(), metavar="PA",
                    help="as for run --young (an area law), one case per value")
    sw.add_argument("--periods", type=_periods, default=D.periods, metavar="K",
                    help="periods after t1 (default %(default)s)")
    _scheme_option(sw, D.scheme)
    _cluster_options(sw, "cases extrapolated", "the recording and OUTDIR")


def _cluster_options(p, what, shared):
    """--workers and --scheduler: where the work of a command runs."""
    p.add_argument("--workers", type=positive_int, default=1,
                   help=f"{what} at once on this machine (default 1)")
    p.add_argument("--scheduler", metavar="tcp://HOST:PORT", default=None,
                   help=f"run them on this Dask cluster instead of --workers processes "
                        f"(needs python3-distributed; its workers need this package, "
                        f"{shared} at the same paths)")


def _sweep(args):
    rows = sweep.sweep(args.recording, args.outdir,
                       Settings(periods=args.periods, scheme=args.scheme),
                       sweep.cases(args.conductivity, args.specific_heat, args.law,
                                   args.initial, args.young),
                       args.workers, progress=lambda m: print(m, file=sys.stderr),
                       scheduler=args.scheduler)
    print(f"wrote {len(rows)} extrapolations and sweep.csv in {args.outdir}")
    return 0


def _check_parser(sub, D):
    ck = sub.add_parser("check", help="whether the extrapolation of a recording can be trusted",
                        description="Whether the extrapolation's assumption holds on this "
                                    "drum, and the interval of its heating times "
                                    "(docs/trust.md), from the recording alone: the DEM's "
                                    "field at each recorded boundary, paired onto the other "
                                    "recorded periods and replayed through them, against the "
                                    "DEM's own next period; the jackknife of the cycle's late "
                                    "decay over the recorded periods (4 or more; 8 resolve a "
                                    "few per cent). With 6 reference periods or more (plain "
                                    "DEM after t1) the same from the DEM's fields after t1, "
                                    "which also sees a flow that changes after t1.")
    _recordings_argument(ck, "recording HDF5 file (with the DEM's temperatures)")
    _scheme_option(ck, D.scheme)
    ck.add_argument("--horizon", type=positive_int, default=None, metavar="K",
                    help="periods the answer is wanted over: prints the recorded periods a "
                         "tolerance needs, their DEM seconds and the gain over the full DEM")
    ck.add_argument("--workers", type=positive_int, default=1, metavar="K",
                    help="with --horizon, also what those periods cost recorded by K "
                         "replicates side by side (extrapolate replicates): wall clock and DEM "
                         "seconds (default %(default)s)")
    ck.add_argument("--tolerance", type=_fraction, default=estimators.TOLERANCE, metavar="F",
                    help="relative error of the late heating times asked for (one standard "
                         "deviation; default %(default)s)")
    ck.add_argument("--json", action="store_true", help="print the result as JSON")


def _check(args):
    out = trust.check(args.recording, args.scheme, horizon=args.horizon,
                      tolerance=args.tolerance, workers=args.workers)
    print(json.dumps(out.as_json(), indent=1) if args.json else verdicts.check_text(out))
    return 0


def _merge_parser(sub, D):
    mg = sub.add_parser("merge", help="merge the parts of a recording made on YADE's MPI",
                        description="Merge OUT.part-0.h5 (rank 0's head) and OUT.part-k.h5 "
                                    "(each worker's contacts and positions, "
                                    "yade_scripts/drum_mpi.py) into the recording OUT.h5, "
                                    "streamed: CHUNK contact samples at a time. The parts "
                                    "are removed once it is complete, unless --keep-parts.")
    mg.add_argument("recording", help="the recording to write, OUT.h5 (its parts beside it)")
    mg.add_argument("--chunk", type=int, default=64, metavar="CHUNK",
                    help="contact samples merged at a time (default: %(default)s)")
    mg.add_argument("--keep-parts", action="store_true", help="leave the parts on disk")


def _merge(args):
    if args.chunk < 1:
        raise ValueError(f"--chunk must be >= 1 sample, got {args.chunk}")
    folder = os.path.dirname(os.path.abspath(args.recording))
    out = parts.merge(args.recording, args.chunk, not args.keep_parts, wait=lambda: print(
        f"another merge runs in {folder}: waiting for it to end", flush=True))
    print(f"wrote {out} (complete)")
    return 0


def _compact_parser(sub, D):
    cp = sub.add_parser("compact", help="rewrite a recording compact (about ten times smaller)",
                        description="Write OUTPUT: RECORDING with its overlaps coded along "
                                    "each pair (rounded to 1e-8 of the smallest radius), its "
                                    "conductances left to its law, its rows compressed "
                                    "(docs/data-contract.md); the same recording_id and "
                                    "answers. Refused for conductances that are not the law's "
                                    "of the overlaps.")
    cp.add_argument("recording", help="recording HDF5 file of the full format")
    cp.add_argument("-o", "--output", required=True, help="compact recording to write")
    cp.add_argument("--quiet", action="store_true", help="no progress line")


def _compact(args):
    bar = Progress(0, f"{args.recording}: contact samples rewritten",
                   enabled=not args.quiet)

    def shown(k, total):
        bar.total = total
        bar.update(k)
    before, after = compact.compact(args.recording, args.output, progress=shown)
    bar.close()
    print(f"wrote {args.output}: {after / 1e6:.3g} MB, {before / after:.1f} times smaller "
          f"than {args.recording} ({before / 1e6:.3g} MB)")
    return 0


def _vtk_parser(sub, D):
    v = sub.add_parser("vtk", help="ParaView files of every period boundary",
                       description="Write one .vtp per period boundary (positions in m, "
                                   "temperature in K, radius in m) and a .pvd time series.")
    v.add_argument("file", help="recording (its full-DEM reference) or extrapolation")
    v.add_argument("outdir", help="folder to write")
    v.add_argument("--name", default=None, help="file name prefix (default: the file's stem)")
    _quiet_option(v)


def _vtk(args):
    name = args.name or os.path.splitext(os.path.basename(args.file))[0]
    print(vtk.export(args.file, args.outdir, name, progress=not args.quiet))
    return 0


def _plot_parser(sub, D):
    pl = sub.add_parser("plot", help="the figure of an answer: heating curves with the interval",
                        description="Draw EXTRAPOLATION's heating curves against the time "
                                    "after t1 (s): the hot and cold particles' means, or the "
                                    "bed's mean and the wall's temperature (K); std(T) and the "
                                    "hot-cold gap, or the distance to the wall, over their "
                                    "value at t1, with the band where the heating times lie "
                                    "within twice their interval (about 95 %); the full DEM "
                                    "(the recording's reference periods) and each --twin "
                                    "where given. Any recording of the data contract.")
    pl.add_argument("extrapolation", help="extrapolation HDF5 file (written by extrapolate run)")
    pl.add_argument("recording", nargs="*", default=None,
                    help="the recording it was made from, and those pooled with it (default: "
                         "the paths the extrapolation names)")
    _twin_option(pl)
    pl.add_argument("-o", "--output", required=True, metavar="FIG",
                    help=f"figure to write: {', '.join('.' + f for f in plot.FORMATS)}")


def _plot(args):
    p = plot.plot(args.extrapolation, args.recording or None, args.twin, args.output)
    print(f"wrote {args.output}: {len(p.curves)} run(s), "
          + ("the interval as a band" if any(len(b[0]) > 1 for b in p.band.values())
             else f"no interval ({p.why or 'no heating time reached'})"))
    return 0


def _replicates_parser(sub, D):
    rp = sub.add_parser("replicates", help="record replicates of a scene side by side",
                        description="Record K replicates of SCENE into OUTDIR: the spun-up "
                                    "bed once (OUTDIR/bed.xml.bz2), then replicate0.h5 (the "
                                    "scene as it is: its reference periods, its t1 where the "
                                    "answer starts) and replicate1..K-1.h5 (the bed moved by "
                                    "--perturbation m, --decorrelate periods run before its "
                                    "t0, its own recorded periods, none after), each a YADE "
                                    "run of yade_scripts/drum.py logged in OUTDIR/replicateK.log. "
                                    "Then: extrapolate run OUTDIR/replicate*.h5 pools them "
                                    "(docs/trust.md section 18). Run it again after a failure: "
                                    "the complete recordings are kept.")
    rp.add_argument("scene", help="scene TOML file (scenes/)")
    rp.add_argument("-o", "--outdir", required=True, help="folder of the bed and recordings")
    rp.add_argument("-k", "--count", type=positive_int, required=True, metavar="K",
                    help="replicates, 2 or more")
    rp.add_argument("--decorrelate", type=positive_int, default=None,
                    metavar="D", help="periods of tau a replicate runs from its moved bed "
                                      f"before t0 (default: {replicates.DECORRELATE}, or the "
                                      "fewest more that turn the drum by whole lifter spacings)")
    rp.add_argument("--perturbation", type=float, default=replicates.PERTURBATION,
                    metavar="M", help="m, how far each particle of a replicate's bed is moved "
                                      "(default %(default)s)")
    rp.add_argument("--set", nargs="+", default=(), metavar="SECTION.KEY=VALUE",
                    help="scene settings for every replicate, as drum.py takes them "
                         "(time.recorded_periods=8, say)")
    _cluster_options(rp, "replicates recorded (one YADE process each)",
                     "this checkout, YADE and OUTDIR")


def _replicates(args):
    paths = replicates.record(args.scene, args.outdir, args.count, args.workers, args.scheduler,
                              args.decorrelate, args.perturbation, args.set)
    print("then: extrapolate run " + " ".join(paths) + " -o EXTRAPOLATION.h5")
    return 0


#: each command: (the function that adds its parser, the one that runs it)
COMMANDS = {
    "run": (_run_parser, _run),
    "compare": (_compare_parser, _compare),
    "heating": (_heating_parser, _heating),
    "study": (_study_parser, _study),
    "sweep": (_sweep_parser, _sweep),
    "check": (_check_parser, _check),
    "merge": (_merge_parser, _merge),
    "compact": (_compact_parser, _compact),
    "vtk": (_vtk_parser, _vtk),
    "plot": (_plot_parser, _plot),
    "replicates": (_replicates_parser, _replicates),
}


def parser():
    D = Settings()                     # the defaults, stated once
    p = argparse.ArgumentParser(prog="extrapolate",
                                description="Long-time extrapolation of thermal DEM from one "
                                            "recorded period (Haydar, Martin & Bonnefoy 2023). "
                                            "The same command as /usr/bin/python3 -m "
                                            "extrapolate.")
    sub = p.add_subparsers(dest="command", required=True)
    for add, _ in COMMANDS.values():
        add(sub, D)
    return p


@contextlib.contextmanager
def _one_line_warnings():
    """Within the block, the library's warnings (``warnings.warn``) are
    printed as one line, ``warning: MESSAGE``, on stderr (not Python's
    file:line and source)."""
    shown = warnings.showwarning

    def one_line(message, category, filename, lineno, file=None, line=None):
        print(f"warning: {message}", file=sys.stderr if file is None else file)
    warnings.showwarning = one_line
    try:
        yield
    finally:
        warnings.showwarning = shown


def main(argv=None):
    """Run one subcommand; returns the exit status: 0, 2 on bad input
    (one line on stderr, no traceback), 130 on Ctrl-C, 128 + the signal on
    SIGTERM or SIGHUP.  Outputs are whole or absent: an interrupted or
    failed command removes its temporary files and leaves earlier outputs
    as they were."""
    args = parser().parse_args(argv)
    try:
        with outputs.interruptible(), outputs.quiet_disk_full(), _one_line_warnings():
            return COMMANDS[args.command][1](args)
    except SettingError as e:                 # named by its option here
        print(f"error: {e.naming('--' + e.setting.replace('_', '-'))}", file=sys.stderr)
        return 2
    except (compare.CompareError, RecordingError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"interrupted (Ctrl-C): {args.command} stopped; earlier outputs are untouched",
              file=sys.stderr)
        return 130
    except outputs.Interrupted as e:
        print(f"{e}: {args.command} stopped; earlier outputs are untouched", file=sys.stderr)
        return 128 + e.signum


def _debiased_scale(rec, scheme, other):
    """run --conductance-scale auto: (the scale cross_validation.debiased chooses for
    the Recording `rec`, the Debiased or None, why in words); other: why
    no scale is measured for this run (another case or chain), or None."""
    d = None if other else cross_validation.debias(rec, scheme)
    if d is None:
        return 1.0, None, other or (
            "the recording cannot measure the pairing's bias (it needs "
            f"{cross_validation.MIN_RECORDED} recorded periods or more with the DEM's "
            "temperatures, no heated wall)")
    said = (f"the recording's cross-validation finds the replay's decay after a pairing "
            f"{d.before.bias:+.1%} +- {d.before.error:.1%} against the DEM's own")
    if not d.applied:
        return 1.0, d, f"{said}: below {cross_validation.DEBIAS:.0%}, or not significant"
    return d.scale, d, (f"{said}; a pairing adds {d.pairing:+.1%} +- {d.pairing_error:.1%} of a "
                        f"period's decay, the tables alone {d.tables:+.2%}; the default cycle "
                        f"pairs once every {d.before.count} periods: {d.chain:+.2%} a period, "
                        "removed")


def _answer(recording, extrapolation, scheme):
    """run's heating times after t1 with their interval, as JSON-ready text."""
    inputs = open_inputs(recording, [extrapolation], reference=False, own_case=False)
    a = trust.answer(inputs.recording, inputs.extrapolation, scheme)
    times = {k: ("not reached" if not np.isfinite(t) else f"{t:.4g} s" if d is None else
                 f"{t:.4g} +- {d:.2g} s") for k, (t, d) in a.times.items()}
    out = {"heating_times_after_t1": times,
           "interval_relative": a.sampling if a.why is None else a.why}
    if a.bias is not None:
        out["pairing_bias"] = a.bias
    return out
