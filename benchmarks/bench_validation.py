"""What checking a recording costs, against building its collision table.

    /usr/bin/python3 benchmarks/bench_validation.py out/demo/recording.h5 [--repeat 5]

Interleaved (header, samples, build, unchecked build, header, ...) in one
process so that all see the same machine; prints the medians and the
ratio.  "header" is ``read_recording(rows=False)``: every name but the
contact rows; "samples" is ``read_recording``: the same plus every row's
sample index (which finds the sample offsets the table needs); "build" is
the collision table at the run's defaults (n = 1, maximum duration 10 DEM
steps) from the recording, each row's particles and conductance checked as
it is read; "unchecked" the same build with that check switched off;
"offsets" the sample offsets found from the sample column alone, without
checks (what the reader did before it checked the rows).  The cost of
validation is (samples - header - offsets) + (build - unchecked), against
the unchecked build.
"""
import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import h5py  # noqa: E402

from extrapolate.collisions import max_slots_for, sample_offsets, stream_table  # noqa: E402
from extrapolate import recording  # noqa: E402
from extrapolate.recording import read_recording  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args()
    rec = read_recording(a.recording)
    max_slots = max_slots_for(10, rec.sample_every)
    checked = recording._check_rows
    seconds = {"header": [], "samples": [], "offsets": [], "build": [], "unchecked": []}
    for _ in range(a.repeat):
        for what in seconds:
            recording._check_rows = (lambda *args: None) if what == "unchecked" else checked
            t = time.perf_counter()
            if what == "header":
                read_recording(a.recording, rows=False)
            elif what == "samples":
                read_recording(a.recording)
            elif what == "offsets":
                with h5py.File(a.recording, "r", swmr=True) as f:
                    sample_offsets(f["/record/contacts/sample"], len(rec.sample_time))
            else:
                rows = sum(len(part["i"]) for part in stream_table(
                    rec.contacts, rec.sample_offsets(), 1, max_slots, n_particles=rec.n))
            seconds[what].append(time.perf_counter() - t)
    recording._check_rows = checked
    med = {k: statistics.median(v) for k, v in seconds.items()}
    print(f"{a.recording}: {rec.n} particles, {rec.n_contact_rows:,} contact rows, "
          f"{rows:,} table rows; medians of {a.repeat}, interleaved")
    for k, v in seconds.items():
        print(f"  {k:<9} median {med[k]:.3f} s  (min {min(v):.3f}, max {max(v):.3f})")
    cost = med["samples"] - med["header"] - med["offsets"] + med["build"] - med["unchecked"]
    print(f"  validation of the rows: {cost:.3f} s, {cost / med['unchecked']:.1%} of the "
          f"unchecked build; the whole reader (samples) {med['samples'] / med['unchecked']:.1%}")


if __name__ == "__main__":
    main()
