"""Late decay rate of extrapolations built from parts of the recorded window
(docs/trust.md, section 3): log std(T) per period over periods 8-30 of a
30-period extrapolation, in memory, for the cycle of all tables, of the last
4 and 2, of the first half of the recorded periods (started at their own
end), none, random chains.

    /usr/bin/python3 evidence/trust_windows.py out/agitated/recording.h5
"""
import dataclasses
import sys
import warnings

import numpy as np

from extrapolate.method import chain as chains
from extrapolate.method.extrapolation import periods, slot_seconds
from extrapolate.pipeline.tables import Tables
from extrapolate.files.recording import read_recording
from extrapolate.method.replay import scheme
from extrapolate.files.table_store import scratch


def first(rec, h):
    """The recording of its first h recorded periods only."""
    S = rec.period_samples(h - 1)[1]
    return dataclasses.replace(
        rec, t1=rec.t0 + h * rec.tau, x1=rec.inner_x[h - 1], T1=rec.inner_T[h - 1],
        inner_x=rec.inner_x[:h - 1], inner_T=rec.inner_T[:h - 1], recorded_periods=h,
        sample_time=rec.sample_time[:S], offsets=rec.offsets[:S + 1],
        n_contact_rows=int(rec.offsets[S]))


def late_rate(rec, mode="cycle", tables=None, K=30, seed=0, skip=8):
    chain = chains.build(rec, mode, K, seed, 1, tables)
    sd = []
    with scratch() as f, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tables = Tables(rec, f, chain.spans)
        sch = scheme("exact", rec.heat_capacity, slot_seconds(rec, 1), None)   # no wall
        stores = tables.stores(sch)
        for _, _, _, T in periods(rec.T1, chain, stores, sch):
            sd.append(T.std())
    return np.polyfit(np.arange(skip, len(sd)), np.log(sd[skip:]), 1)[0]


def main(path):
    rec = read_recording(path)
    half = first(rec, rec.recorded_periods // 2)           # started at its own end
    rows = {"cycle of all": late_rate(rec), "cycle of the last 4": late_rate(rec, tables=4),
            "cycle of the first half": late_rate(half), "cycle of the last 2": late_rate(rec, tables=2),
            "none": late_rate(rec, "none"),
            "random (4 seeds)": np.mean([late_rate(rec, "random", seed=s) for s in range(4)]),
            "random of the first half (4 seeds)": np.mean([late_rate(half, "random", seed=s)
                                                        for s in range(4)])}
    for k, v in rows.items():
        print(f"{k:>32}: {v:+.4f} log std(T) per period")


if __name__ == "__main__":
    main(sys.argv[1])
