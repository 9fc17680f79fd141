"""What checking a recording costs, against building its collision table.

    /usr/bin/python3 benchmarks/bench_validation.py out/demo/recording.h5 [--repeat 9]

Every variant is timed once per round, the rounds repeated, in one process
so that all see the same machine; prints the medians.

- header: ``read_recording(rows=False)``, every name but the contact rows;
- samples: ``read_recording``, the same plus every row's sample index
  (order, range), which finds the sample offsets the table needs;
- offsets: the same offsets from the sample column without any check (what
  the reader did before it checked the rows);
- rows / rows unchecked: every contact row read window by window as the
  table's build reads them (``Recording.contacts``), with and without the
  check of particles and conductances;
- build: the collision table at the run's defaults (n = 1, maximum
  duration 10 DEM steps), rows unchecked.

The cost of validation is (samples - header - offsets) + (rows - rows
unchecked), against the build.
"""
import argparse
import statistics
import time

from extrapolate.files import recording
from extrapolate.method.collisions import max_slots_for, sample_offsets, stream_table
from extrapolate.files.recording import read_recording

WINDOW = 1 << 22       # rows per read, as the table's build reads them


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("recording")
    p.add_argument("--repeat", type=int, default=9)
    a = p.parse_args()
    rec = read_recording(a.recording)
    max_slots = max_slots_for(10, rec.sample_every)
    checked = recording.check_rows
    unchecked = lambda *args: None  # noqa: E731

    def read_rows():
        for start in range(0, rec.n_contact_rows, WINDOW):
            rec.contacts(start, start + WINDOW)

    def offsets():
        with recording.open_hdf5(a.recording) as f:
            sample_offsets(f["/record/contacts/sample"], len(rec.sample_time))

    def build():
        return sum(len(part["i"]) for part in stream_table(
            rec.contacts, rec.offsets, 1, max_slots, n_particles=rec.n))

    variants = {"header": (lambda: read_recording(a.recording, rows=False), checked),
                "samples": (lambda: read_recording(a.recording), checked),
                "offsets": (offsets, checked),
                "rows": (read_rows, checked),
                "rows unchecked": (read_rows, unchecked),
                "build": (build, unchecked)}
    seconds = {k: [] for k in variants}
    for _ in range(a.repeat):
        for name, (fn, check) in variants.items():
            recording.check_rows = check
            t = time.perf_counter()
            fn()
            seconds[name].append(time.perf_counter() - t)
    recording.check_rows = checked
    med = {k: statistics.median(v) for k, v in seconds.items()}
    print(f"{a.recording}: {rec.n} particles, {rec.n_contact_rows:,} contact rows; "
          f"medians of {a.repeat} rounds")
    for k, v in seconds.items():
        print(f"  {k:<15} {med[k]:.4f} s  (min {min(v):.4f}, max {max(v):.4f})")
    sample_pass = med["samples"] - med["header"] - med["offsets"]
    row_check = med["rows"] - med["rows unchecked"]
    print(f"  sample pass beyond the offsets it replaces: {sample_pass:+.4f} s; row check "
          f"{row_check:+.4f} s; validation in all {sample_pass + row_check:+.4f} s = "
          f"{(sample_pass + row_check) / med['build']:+.1%} of the build "
          f"(the whole reader with its sample pass: {med['samples'] / med['build']:.1%})")


if __name__ == "__main__":
    main()
