"""The extrapolation on arrays: its settings, the period kernel, and the
replay of the recorded periods (which should give the DEM's T(t1)).  The
driver that writes an extrapolation file from a recording is
:func:`extrapolate.pipeline.run.run`.
"""
from __future__ import annotations

import dataclasses
import functools
import warnings

import numpy as np

from ..errors import RecordingError, SettingError
from . import chain as chains, thermal_case
from .collisions import max_slots_for
from .replay import scheme_class


@dataclasses.dataclass
class Settings:
    """What an extrapolation is asked to do."""
    periods: int = 100            # K, periods after t1
    sample_factor: int = 1        # n, keep every n-th recorded contact sample
    max_duration: int | None = 10     # DEM steps (the paper's setting); None: kept whole
    scheme: str = "exact"
    save_every: int = 1           # store every s-th period boundary (and the last)
    chunk_rows: int = 1 << 22     # table rows per chunk in the replay
    cache_bytes: int | None = None    # keep the tables in memory if no larger (all
    #                                   together; None: half the memory available)
    chain: str = "auto"           # chains.MODES, or auto: cycle with 2 tables or more
    group: int = 1                # recorded periods per extrapolated period (and table)
    tables: int | None = None     # the chain's tables: the last ones (None: all that fit)
    chain_seed: int = 0           # of the random and blocks chains (--chain-seed; the
    #                               extrapolation's attribute seed)
    case: thermal_case.ThermalCase = dataclasses.field(default_factory=thermal_case.ThermalCase)
    conductance_scale: float = 1.0    # every replayed conductance times it (1: as recorded;
    #                                   analysis.cross_validation.debiased chooses one from the recording)

    def check(self):
        """Refuse settings out of their range: SettingError naming the field
        (the CLI names its option instead)."""
        for name in ("sample_factor", "save_every", "chunk_rows", "group"):
            if getattr(self, name) < 1:
                raise SettingError(name, f"{{setting}} must be >= 1, got {getattr(self, name)}")
        if self.periods < 0:
            raise SettingError("periods", f"{{setting}} must be >= 0, got {self.periods}")
        if self.cache_bytes is not None and self.cache_bytes < 0:
            raise SettingError("cache_bytes", "{setting} must be >= 0 bytes or None, got "
                               f"{self.cache_bytes}")
        if not (np.isfinite(self.conductance_scale) and self.conductance_scale > 0):
            raise SettingError("conductance_scale", "{setting} must be a finite number > 0, got "
                               f"{self.conductance_scale}")
        if self.max_duration is not None and not self.max_duration > 0:
            raise SettingError("max_duration", "{setting} must be > 0 DEM steps or None "
                               f"(kept whole), got {self.max_duration}")
        for name, known in (("scheme", scheme_class), ("chain", lambda c: chains.mode_for(c, 1))):
            try:
                known(getattr(self, name))
            except ValueError as e:
                raise SettingError(name, f"{{setting}}: {e}") from None
        if self.chain == "none" and self.tables not in (None, 1):
            raise SettingError("tables", f"{{setting}} {self.tables} with the chain none, which "
                               "replays the last table alone: choose the chain cycle or random, "
                               "or one table")
        self.case.check()

    def check_for(self, rec):
        """Refuse a recording these settings cannot extrapolate."""
        if not rec.complete:
            when = ("after t1, during its reference periods" if np.all(np.isfinite(rec.x1))
                    else "before t1")
            raise RecordingError(f"{rec.path}: the recording is incomplete (its DEM stopped "
                                 f"{when}; attribute complete is false): run the DEM again")
        if self.group > rec.recorded_periods:
            raise SettingError("group", f"{{setting}} {self.group} is longer than the "
                               f"{rec.recorded_periods} recorded periods of {rec.path}")
        R = rec.recorded_periods
        inside = [s for s in sorted(rec.seams) if (R - s) % self.group
                  and s > R - R // self.group * self.group]
        if inside:
            raise SettingError("group", f"{{setting}} {self.group}: a table of {self.group} "
                               f"recorded periods of the pooled {rec.path} would hold the seam "
                               f"at its boundary {inside[0]}, where one replicate ends and the "
                               "next starts: give a group that divides each replicate's "
                               "recorded periods")
        if self.tables is not None and not 1 <= self.tables <= rec.recorded_periods // self.group:
            raise SettingError("tables", f"{{setting}} {self.tables}: {rec.path} holds "
                               f"{rec.recorded_periods // self.group} tables of {self.group} "
                               "recorded periods")
        if rec.thermal:             # a kept contact may not act longer than its table's span
            spans = [rec.period_samples(r + self.group - 1)[1] - rec.period_samples(r)[0]
                     for r in range(0, rec.recorded_periods - self.group + 1, self.group)]
            if self.sample_factor > min(spans):
                what = (f"the {min(spans)} contact samples of {rec.path}" if len(spans) == 1
                        else f"the {min(spans)} contact samples of the shortest table of "
                             f"{rec.path} ({self.group} of its recorded periods)")
                raise SettingError("sample_factor", f"{{setting}} {self.sample_factor} is "
                                   f"larger than {what}")

    def saved(self):
        """The period boundaries k stored: every save_every-th, and the last."""
        return sorted(set(range(0, self.periods + 1, self.save_every)) | {self.periods})

    def table_key(self, recording_sample_every):
        """What fixes the collision table: (sample factor, longest piece in
        slots or None).  Settings with the same key build the same table
        (a maximum duration under one kept sample spacing rounds up to one
        slot, the dem scheme's rows)."""
        asked = max_slots_for(self.max_duration, recording_sample_every * self.sample_factor)
        return self.sample_factor, scheme_class(self.scheme).table_slots(asked)



def _seed_renamed():
    """Settings(seed=...) and Settings.seed, the chain's seed's old name:
    still taken, with a DeprecationWarning (the name is chain_seed, as the
    option --chain-seed)."""
    init = Settings.__init__
    why = "Settings.seed is deprecated, and will go: it is Settings.chain_seed"

    @functools.wraps(init)
    def __init__(self, *args, seed=None, **kwargs):
        if seed is not None:
            warnings.warn(why, DeprecationWarning, stacklevel=2)
            kwargs["chain_seed"] = seed
        init(self, *args, **kwargs)

    def get(self):
        warnings.warn(why, DeprecationWarning, stacklevel=2)
        return self.chain_seed

    def put(self, value):
        warnings.warn(why, DeprecationWarning, stacklevel=2)
        self.chain_seed = value
    Settings.__init__, Settings.seed = __init__, property(get, put)


_seed_renamed()

def slot_seconds(rec, sample_factor):
    """Seconds between two kept samples of `rec`: one slot of its table."""
    return rec.sample_every * sample_factor * rec.dt


def periods(T1, chain, stores, scheme):
    """The period kernel: yields (k, b, p, T) for k = 0, 1, ..., K.

    T1 : (N,) K, temperatures at t1 by particle (None: motion only).
    chain : a chains.Chain (one table: ``Chain.single(f_ext, K)``).
    stores : the chain's tables, each an iterable of table chunks (a
        TableStore; None: motion only); scheme : their Scheme.
    b : the table replayed in period k (for k = 0, the last one: the
        extrapolation starts at its end).
    p : (N,) int, P_k: p[j] plays role j of table b in period k.
    T : (N,) K, temperatures by particle at t1 + k tau (the same array,
    updated in place: copy it to keep it), or None.
    """
    T = None if T1 is None else np.array(T1, np.float64)
    a = len(chain.spans) - 1
    p = np.arange(len(chain.first_map))
    yield 0, a, p, T
    for k, b in enumerate(chain.sequence.tolist(), 1):
        p = p[chain.pairing[a, b]]
        if T is not None:
            T[p] = scheme.replay(T[p], stores[b])
        yield k, b, p, T
        a = b


def replay_recorded(rec, chain, sch, stores, lead_in=None):
    """The chain's tables replayed in order from the DEM's T at the start of
    the first (for another thermal case, which has no T there, from
    lead_in(): T replayed from its T(t0) through the periods before), and
    again from the DEM's T at a pooled recording's seam (another replicate's
    start): T (N,) K at their end, to compare with the DEM's T(t1)."""
    T = rec.boundary_temperature(chain.spans[0, 0])
    if T is None:
        T = lead_in()
    for (start, _), store in zip(chain.spans.tolist(), stores):
        if start in rec.seams:
            T = rec.boundary_temperature(start)
        T = sch.replay(T, store)
    return T


