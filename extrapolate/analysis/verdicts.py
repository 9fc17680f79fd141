"""The trust measures in words: one line for each finding of the check
(the assumption, the interval, the pairing's bias, the sampling error,
the cost), made at the edge from the typed results.
"""
from __future__ import annotations

import math

import numpy as np

from .cross_validation import DEBIAS
from .estimators import BATCH, JACKKNIFE_BLOCK, TOLERANCE, periods_for


def check_text(c):
    """The :class:`Check` `c` as lines: the verdicts from the recorded
    periods, from the reference periods, and the cost, each found."""
    lines = []
    if c.recorded is not None:
        lines += [verdict(c.recorded.bias, "recorded"),
                  interval_verdict(c.recorded, c.recorded_periods, c.tolerance)]
    if c.pairing is not None:
        lines.append(pairing_verdict(c.pairing))
    if c.reference is not None:
        lines += [verdict(c.reference), sampling_verdict(c.sampling, c.recorded_periods)]
    if c.cost is not None:
        lines.append(cost_verdict(c.cost))
    return "\n".join(lines)


def cost_verdict(c):
    """One line of a :class:`~extrapolate.analysis.cost.Cost`."""
    head = f"for {c.horizon} periods within {c.tolerance:.0%}: "
    if c.needed is None:
        return head + ("not within reach: the default cycle's pairing bias alone is more than "
                       "that (docs/trust.md section 17)")
    if not (np.isfinite(c.seconds_recorded) and np.isfinite(c.seconds_full)):
        return (head + f"record {c.needed} periods; what that costs in DEM seconds is not "
                "known: the recording has no timings (root attributes seconds_until_t0 and "
                "seconds_record, docs/data-contract.md)")
    plain = "" if c.plain else " (no plain periods measured: the recorded pace stands for them)"
    line = (head + f"record {c.needed} periods, {c.seconds_recorded:.4g} s of DEM with t0, "
            f"against {c.seconds_full:.4g} s for the full DEM{plain}: {c.gain:.3g}x")
    if c.workers == 1:
        return line
    if c.needed_workers is None:
        return line + (f"; on {c.workers} workers not within reach: {c.workers} replicates "
                       "pair the cycle as many times a round, and that pairing bias alone is "
                       "more than the tolerance (docs/trust.md section 19)")
    return line + (f"; on {c.workers} workers, {c.needed_workers} periods ({c.workers} "
                   "replicates pair the cycle as many times a round) as replicates of "
                   f"{c.per_worker} periods side by side (extrapolate replicates; each but the "
                   f"first {c.decorrelate} periods apart first): {c.wall_recorded:.4g} s of wall "
                   f"clock, {c.gain_wall:.3g}x faster than the full DEM, and "
                   f"{c.dem_recorded:.4g} s of DEM (a model from this recording's timings, "
                   "docs/trust.md section 19)")


def interval_verdict(r, recorded_periods, target=TOLERANCE):
    """One line: the interval the recorded periods give the heating times
    (the jackknife), the least known of them, and the recorded periods that
    would bring that one to `target`."""
    if r.widest is None:
        return (f"the interval of the heating times needs at least {2 * JACKKNIFE_BLOCK} recorded "
                "periods, and heating times the cycle reaches")
    key, worst = r.widest
    needed = periods_for(worst, recorded_periods, target)
    more = (f"about {needed} recorded periods would bring it to {target:.0%}" if needed >
            recorded_periods else f"within {target:.0%}")
    told = ", ".join(f"{k} +-{e:.1%}" for k, (_, e) in r.times.items() if e is not None)
    return (f"the {recorded_periods} recorded periods give the extrapolation's heating times "
            f"(after t1) these intervals, one standard error (a jackknife over the recorded "
            f"periods, widened for its {recorded_periods // JACKKNIFE_BLOCK - 1} degrees of "
            f"freedom: twice it is the 95 % interval): {told}; the widest to 50 or 25 %, {key}, "
            f"+-{worst:.1%}: {more}")


def pairing_verdict(d):
    """One line: the cross-validation's bias split into the tables' and the
    pairing's, what each chain carries of it, and what `run` does."""
    R = d.before.count
    removed = (f"run --conductance-scale auto would scale the conductances by {d.scale:.4g}"
               if d.applied else f"below {DEBIAS:.0%} (or not significant) at a pairing: "
               "--conductance-scale auto keeps the recorded conductances")
    return (f"of that bias, a pairing adds {d.pairing:+.1%} +- {d.pairing_error:.1%} of a "
            f"period's decay and the tables alone {d.tables:+.2%} (each field through its own "
            f"table): the default cycle, which pairs "
            + ("once" if d.pairings == 1 else f"{d.pairings} times (at the wrap and at each "
               "seam between replicates)") + f" a round of {R} periods, "
            f"{d.chain:+.2%} +- {d.pairing_error * d.pairings / R:.2%} a period, which the "
            "interval of "
            f"run's heating times holds ({removed}); chains that pair every period (none, "
            f"random, blocks) up to {d.tables + d.pairing:+.1%}; what else makes a cycle "
            "heat early or late (its mixing) this does not see (docs/trust.md section 17)")


def sampling_verdict(error, recorded_periods, target=TOLERANCE):
    """One line: how far the heating times can be off from the recorded
    periods' sampling of the flow alone, and how many recorded periods
    would bring that to `target` (relative)."""
    if error is None:
        return (f"the sampling error of the {recorded_periods} recorded periods needs at least "
                f"{2 * BATCH} reference periods")
    needed = math.ceil(recorded_periods * (error / target) ** 2)
    more = (f"about {needed} recorded periods would bring it to {target:.0%}" if needed >
            recorded_periods else f"within {target:.0%}")
    return (f"the {recorded_periods} recorded periods sample the flow's decay to +-{error:.1%} "
            "(one standard deviation, from the reference periods): the extrapolation's late "
            "heating times can be off by about that much, early or late, on top of any bias "
            f"(docs/trust.md, ten recordings: up to 2.2 times it); {more}")


def verdict(b, fields="reference"):
    """One line: whether the extrapolation's assumption holds on this drum,
    from the DEM's fields after t1 (`fields` "reference") or at the
    recorded boundaries ("recorded": each through the other recorded
    periods)."""
    v = b.verdict()
    said = {"consistent": f"the assumption holds to within {TOLERANCE:.0%}",
            "undecided": f"not resolved: more {fields} periods would tell"}.get(
        v, f"the recorded periods conduct {v} than the flow after them: the "
           "extrapolation's assumption does not hold here, and its heating times can be off "
           "by more than that, early or late: check them against twins")
    where = ("the DEM's fields after t1, replayed through the recorded periods" if fields ==
             "reference" else "the DEM's field at each recorded boundary, replayed through "
             "the other recorded periods")
    count = f"{b.count} {'reference' if fields == 'reference' else 'recorded'} periods"
    return (f"{where}, decay {b.bias:+.1%} +- {b.error:.1%} against the DEM's own next "
            f"period ({count}): {said}")
