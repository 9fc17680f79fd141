"""What the default extrapolation's error is made of (docs/trust.md, section 3),
from folders of DEM runs (recording.h5 with reference periods, twin*.h5).

    /usr/bin/python3 evidence/trust_sampling.py out/agitated out/damped ...

Printed per folder:
(1) the contact contrast of the DEM's field at each inner recorded boundary
    (sum over contacts of H (Ti - Tj)^2 over the field's heat-capacity
    weighted variance, over the first 1, 5 and 25 % of a period), on the
    contacts of its own next period against paired onto the start of every
    other recorded period: what a pairing does to a field that has already
    conducted;
(2) the late decay (log std(T) per period over periods 8-30) of the cycle
    of every window of L consecutive recorded periods (L = 1, 2, 4, ...),
    started from the DEM's field at the window's end: the mean (the cost of
    a pairing every L periods) and the spread (the sample);
(3) the recorded periods' sampling error that `extrapolate check` prints,
    against the default extrapolation's errors: its late decay against the
    DEM ensemble's, and its times for std(T) to fall to 25 and 10 %.
"""
import glob
import os
import sys
import warnings

import numpy as np

from extrapolate.analysis import estimators
from extrapolate.observables import fall_times, spread
from extrapolate.files.recording import read_recording
from extrapolate.files.series import load_series
from extrapolate.files.table_store import scratch
from extrapolate.method import chain as chains
from extrapolate.method.extrapolation import periods
from extrapolate.pipeline.tables import Tables
from extrapolate.method.pairing import groups_of, pair

SKIP = 8          # periods left out of the late decay's fit


def contrast(T, rows, C):
    """sum H (Ti - Tj)^2 / sum H over the sphere contacts `rows`, over
    2 var(T): 1 for neighbours as unlike as any two particles."""
    _, i, j, h = rows
    ok = j < len(T)
    return float((h[ok] * (T[i[ok]] - T[j[ok]]) ** 2).sum() / h[ok].sum()
                 / (2 * spread(T, C) ** 2))


def contact_contrast(rec, shares=(0.01, 0.05, 0.25)):
    """{share: (natural, paired)} means over the inner boundaries."""
    R, C, g = rec.recorded_periods, rec.heat_capacity, groups_of(rec.radius, rec.material)
    per = rec.period_samples(0)[1] - rec.period_samples(0)[0]
    out = {s: [] for s in shares}
    for q in range(1, R):
        T, x = rec.boundary_temperature(q), rec.boundary_position(q)
        maps = {b: pair(x, rec.boundary_position(b), g) for b in range(R) if b != q}
        for s in shares:
            m = max(1, int(s * per))
            start = {b: rec.period_samples(b)[0] for b in range(R)}
            natural = contrast(T, rec.sample_rows(start[q], start[q] + m), C)
            paired = np.mean([contrast(T[f], rec.sample_rows(start[b], start[b] + m), C)
                              for b, f in maps.items()])
            out[s].append((natural, paired))
    return {s: np.array(v).mean(0) for s, v in out.items()}


class Replays:
    """The table of every recorded period of `rec` and in-memory cycles."""

    def __init__(self, rec, file):
        self.rec, self.g = rec, groups_of(rec.radius, rec.material)
        self.spans = chains.spans(rec.recorded_periods, 1, "cycle")
        tables = Tables(rec, file, self.spans)
        self.scheme = tables.scheme("exact")
        self.stores = tables.stores(self.scheme)

    def cycle(self, a, L, K):
        """(K + 1, N) K: the cycle of periods [a, a + L) over K periods from
        the DEM's field at boundary a + L."""
        e, rec = a + L, self.rec
        ch = chains.Chain(self.spans[a:e], np.arange(K) % L, {})
        for q in range(L - 1):
            ch.pairing[q, q + 1] = np.arange(rec.n)
        ch.pairing[L - 1, 0] = pair(rec.boundary_position(e), rec.boundary_position(a), self.g)
        return self.run(ch, rec.boundary_temperature(e), self.stores[a:e])

    def run(self, chain, T, stores):
        """(K + 1, N) K: T (K) at each boundary of `chain` over `stores` from T."""
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return np.array([t.copy() for _, _, _, t in periods(T, chain, stores, self.scheme)])


def late_decay(sd):
    """The decay of log std(T) per period (sd: per boundary) after the first SKIP."""
    return float(np.polyfit(np.arange(SKIP, len(sd)), np.log(sd[SKIP:]), 1)[0])


def main(folders):
    for folder in folders:
        path = os.path.join(folder, "recording.h5")
        rec = read_recording(path)
        R, C = rec.recorded_periods, rec.heat_capacity
        print(f"{folder}: {R} recorded periods")
        for s, (nat, paired) in contact_contrast(rec).items():
            print(f"  contact contrast, first {s:.0%} of a period: own next period {nat:.3f}, "
                  f"paired onto another {paired:.3f} ({paired / nat - 1:+.0%})")
        twins = sorted(f for f in glob.glob(os.path.join(folder, "twin*.h5"))
                       if not f.endswith(".partial.h5"))
        dem = [load_series(f) for f in [path] + twins]
        K, t1 = len(dem[0].time) - 1, dem[0].time[0]
        sd_dem = [spread(s.temperature, C) for s in dem]
        rates = np.array([late_decay(sd) for sd in sd_dem])
        print(f"  DEM and {len(twins)} twins, late decay {rates.mean():+.4f} +- "
              f"{rates.std(ddof=1) / np.sqrt(len(rates)):.4f} log std(T) per period")
        with scratch() as file:
            rp = Replays(rec, file)
            L = 1
            while L <= R:
                r = np.array([late_decay(spread(rp.cycle(a, L, K), C))
                              for a in range(R - L + 1)])
                spread = f", spread {r.std(ddof=1) / abs(r.mean()):.1%}" if len(r) > 1 else ""
                print(f"  cycles of {L:>2} periods ({len(r):>2} windows): late decay mean "
                      f"{r.mean():+.4f} ({r.mean() / rates.mean() - 1:+.0%}){spread}")
                L *= 2
            ext = spread(rp.cycle(0, R, K), C)
        own = [estimators.log_decay(a, b, C) for a, b in zip(dem[0].temperature[:-1],
                                                       dem[0].temperature[1:])]
        err = estimators.sampling_error(own, R)
        t = t1 + rec.tau * np.arange(K + 1)
        fr = (0.25, 0.1)
        mine = fall_times(t - t1, ext, fr)
        theirs = np.array([[fall_times(s.time - t1, sd, fr)[f] for f in fr]
                           for s, sd in zip(dem, sd_dem)]).mean(0)
        off = [late_decay(ext) / rates.mean() - 1] + [mine[f] / v - 1 for f, v in zip(fr, theirs)]
        print(f"  sampling error (check, {K} reference periods): +-{err:.1%}; the default "
              "(cycle of all) against the DEM ensemble: late decay {:+.1%}, std(T) to 25 % "
              "{:+.1%}, to 10 % {:+.1%}: {} times the sampling error".format(
                  *off, "/".join(f"{abs(o) / err:.1f}" for o in off)))


if __name__ == "__main__":
    main(sys.argv[1:])
