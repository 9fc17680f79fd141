"""Whether the extrapolation of a recording can be trusted: checks a user
can afford, from the recording alone.

The extrapolation assumes that the recorded periods, replayed on the bed
as it is after t1 (each particle in the role of the one the pairing gives
it), conduct heat as the flow after t1 does.  Both checks measure that,
with the bed's temperature variance (heat-capacity weighted) as the
observable: the log of its ratio over one period is the period's decay.

- ``wrap``: no DEM beyond the recording.  The DEM's field at each recorded
  boundary r, paired onto the start of another recorded period q and
  replayed through it, against the same field through its own next
  period r (the DEM).  A difference is what the pairing costs a field
  of the recorded window.
- ``reference``: needs reference periods of plain DEM after t1 (a few,
  without twins).  The DEM's field at each reference boundary t1 + k tau,
  paired onto the start of every recorded period and replayed through
  it, against the DEM's own next period from that field.  A difference
  says that the recorded periods conduct faster (bias > 0: the
  extrapolation heats early) or slower than the flow after them.

The bias is the relative difference of the mean decays, (replayed / own
- 1), with its standard error from the spread of the replays and of the
DEM's own periods.  What they found on which drums, and how far they
resolve a bias: docs/trust.md.
"""
from __future__ import annotations

import dataclasses
import tempfile
import warnings

import h5py
import numpy as np

from .extrapolation import Settings, slot_seconds, write_table
from .pairing import groups_of, pair
from .recording import open_hdf5, read_recording
from .replay import scheme
from .table_store import TableStore

#: a bias below this (relative, of the decay rate) is taken as none
TOLERANCE = 0.03
#: and one is taken as measured when it is this many standard errors from 0
SIGNIFICANCE = 2.0


@dataclasses.dataclass
class Bias:
    """The decay of the field's variance per period replayed through the
    recorded periods (`replayed`, mean log ratio) against the DEM's own
    (`own`), from `count` fields; bias = replayed / own - 1 and its
    standard error."""
    replayed: float
    own: float
    bias: float
    error: float
    count: int

    def verdict(self):
        """'faster', 'slower', 'consistent' or 'undecided'."""
        if abs(self.bias) >= TOLERANCE and abs(self.bias) >= SIGNIFICANCE * self.error:
            return "faster" if self.bias > 0 else "slower"
        if SIGNIFICANCE * self.error < TOLERANCE:
            return "consistent"
        return "undecided"


def log_decay(T0, T1, C):
    """log of the heat-capacity weighted variance of T1 over that of T0 (K)."""
    def var(T):
        m = C @ T / C.sum()
        return C @ (T - m) ** 2
    return float(np.log(var(T1) / var(T0)))


def bias(replayed, own):
    """A Bias from the decays of the replays of each field (replayed[i]: a
    list, the replays of field i through the recorded periods) and the
    field's own decay own[i]: the mean over the fields of (mean replay -
    own), relative to the mean own decay; its standard error from the
    spread of those differences (a field's replays and its own period
    share the field: their difference is what varies less)."""
    own = np.asarray(own, float)
    per_field = np.array([np.mean(r) for r in replayed])
    d = per_field - own
    o_mean = own.mean()
    err = (d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else np.inf) / abs(o_mean)
    return Bias(float(per_field.mean()), float(o_mean), float(d.mean() / o_mean), float(err),
                len(own))


class _Tables:
    """The collision table of each recorded period of `rec`, in a temporary
    file, and the scheme that replays them."""

    def __init__(self, rec, scheme_name="exact"):
        self.rec = rec
        self.scheme = scheme(scheme_name, rec.heat_capacity, slot_seconds(rec, 1),
                             rec.wall_temperature)
        self._tmp = tempfile.TemporaryDirectory()
        self._file = h5py.File(f"{self._tmp.name}/tables.h5", "w")
        key = Settings(scheme=scheme_name).table_key(rec.sample_every)
        self.stores = []
        for q in range(rec.recorded_periods):
            g = self._file.create_group(f"t{q}")
            write_table(rec, g, *key, span=(q, q + 1))
            self.stores.append(TableStore(g, self.scheme))
        self.groups = groups_of(rec.radius, rec.material)

    def through(self, x, T, q):
        """The field T (K) of particles at x (m), paired onto the start of
        recorded period q and replayed through it: the log decay."""
        f = pair(x, self.rec.boundary_position(q), self.groups)
        start = T[f]                    # role j played by particle f[j]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            end = self.scheme.replay(start, self.stores[q])
        return log_decay(start, end, self.rec.heat_capacity)

    def own(self, r):
        """The DEM's field at recorded boundary r through its own period r."""
        T = self.rec.boundary_temperature(r)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            end = self.scheme.replay(T, self.stores[r])
        return log_decay(T, end, self.rec.heat_capacity)

    def close(self):
        self._file.close()
        self._tmp.cleanup()


def check(recording, scheme_name="exact", max_reference=None):
    """Both checks of `recording` (a path): {"wrap": Bias or None,
    "reference": Bias or None, "verdict": text}.  wrap needs R >= 2
    recorded periods with the DEM's temperatures at their boundaries;
    reference needs at least 3 reference boundaries (max_reference: use
    at most that many)."""
    rec = read_recording(recording)
    if not rec.complete:
        raise ValueError(f"{recording}: incomplete: nothing to check")
    if not rec.thermal or rec.T1 is None:
        raise ValueError(f"{recording}: no temperatures of the DEM after t0 (a recording "
                         "without heat engine): the checks compare with the DEM's")
    if rec.wall_temperature is not None:
        raise ValueError(f"{recording}: a wall held at a temperature: the checks measure the "
                         "decay of the bed's spread, which the wall feeds (not done yet)")
    R = rec.recorded_periods
    with_inner = R >= 2 and rec.inner_T is not None
    with open_hdf5(recording) as f:
        has_ref = "reference/temperature" in f and len(f["reference/time"]) >= 3
        if has_ref:
            n_ref = len(f["reference/time"])
            if max_reference:
                n_ref = min(n_ref, max_reference)
            ref_x = f["reference/position"][:n_ref]
            ref_T = f["reference/temperature"][:n_ref]
    tables = _Tables(rec, scheme_name)
    try:
        wrap = None
        if with_inner:
            own = [tables.own(r) for r in range(R)]
            wrap = bias([[tables.through(rec.boundary_position(r), rec.boundary_temperature(r),
                                         q) for q in range(R) if q != r] for r in range(R)],
                        own)
        reference = None
        if has_ref:
            C = rec.heat_capacity
            own = [log_decay(ref_T[k], ref_T[k + 1], C) for k in range(len(ref_T) - 1)]
            reference = bias([[tables.through(ref_x[k], ref_T[k], q) for q in range(R)]
                              for k in range(len(ref_T) - 1)], own)
    finally:
        tables.close()
    return {"wrap": wrap, "reference": reference, "verdict": verdict(wrap, reference)}


def verdict(wrap, reference):
    """One paragraph: what the checks say of the extrapolation's heating."""
    lines = []
    for name, b, what in (("wrap", wrap, "a field of the recorded window, moved by the "
                                         "pairing, decays"),
                          ("reference", reference, "the DEM's fields after t1, through the "
                                                   "recorded periods, decay")):
        if b is None:
            continue
        v = b.verdict()
        lines.append(f"{name}: {what} {b.bias:+.1%} +- {b.error:.1%} against the DEM's own "
                     f"({b.count} fields): " + {
                         "faster": "faster: the extrapolation heats early, by about "
                                   f"{b.bias / (1 + b.bias):.0%} of the time",
                         "slower": "slower: the extrapolation heats late, by about "
                                   f"{-b.bias / (1 + b.bias):.0%} of the time",
                         "consistent": f"within {TOLERANCE:.0%}: no bias found",
                         "undecided": "not resolved: more reference periods "
                                      "(time.reference_periods) would tell"}[v])
    if reference is None:
        lines.append("reference: no reference periods in the recording: the check that "
                     "compares the recorded periods with the flow after t1 needs a few "
                     "(time.reference_periods = 6 or more, no twins)")
    return "\n".join(lines)
