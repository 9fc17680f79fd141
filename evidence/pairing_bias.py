"""Where the pairing's bias comes from (docs/trust.md, section 17), from a
recording of R >= 4 recorded periods with the DEM's temperatures at them.

    /usr/bin/python3 evidence/pairing_bias.py out/poly/recording.h5 [--scales 0.7 0.8 0.9]

For every recorded boundary b and every other recorded period q, the DEM's
field at b paired onto the start of q (the check's cross-validation).
Printed, as means over the (b, q) pairs with their standard errors:
(1) the bias of the cross-validation (the replay's decay of var(T) over
the DEM's own period from b, relative); (2) the contact roughness of the
field the replay starts from: sum over the first `--window` contact samples
of q of H (T_i - T_j)^2 with the paired field, over the same sum over the
first samples of period b with the DEM's own field (1: the pairing put
every particle among neighbours of its own temperature); (3) the same per
size class (rows touching a particle of the class); (4) the pairing's
distance per size class, in radii, and the share of the roughness's excess
carried by the tenth of the particles moved furthest; (5) the bias with
the replay's conductances times each of `--scales`.
"""
import argparse

import numpy as np

from extrapolate.analysis import cross_validation, estimators
from extrapolate.files.recording import read_recording
from extrapolate.files.table_store import scratch
from extrapolate.method.pairing import pair
from extrapolate.method.replay import scheme


def roughness(T, rec, r, window, by=None):
    """sum H (T_i - T_j)^2 (W K) over the rows of the first `window` contact
    samples of recorded period r; `by` (N,) bool: only rows touching it."""
    a, _ = rec.period_samples(r)
    _, i, j, h = rec.contacts(int(rec.offsets[a]), int(rec.offsets[a + window]))
    keep = slice(None) if by is None else by[i] | by[j]
    return float(h[keep] @ (T[i[keep]] - T[j[keep]]) ** 2)


def mean_se(v):
    v = np.asarray(v, float)
    return v.mean(), v.std(ddof=1) / np.sqrt(len(v))


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("recording")
    p.add_argument("--window", type=int, default=20, help="contact samples (default 20)")
    p.add_argument("--scales", type=float, nargs="*", default=())
    a = p.parse_args()
    rec = read_recording(a.recording)
    R, C = rec.recorded_periods, rec.heat_capacity
    radii = np.unique(rec.radius)
    rows = []
    with scratch() as file:
        tables = cross_validation.PeriodTables(rec, file)
        scaled = {c: tables_scaled(tables, rec, c) for c in a.scales}
        for b in range(R):
            x, T = rec.boundary_position(b), rec.boundary_temperature(b)
            own = estimators.log_decay(T, rec.boundary_temperature(b + 1), C)
            own_rough = roughness(T, rec, b, a.window)
            own_class = [roughness(T, rec, b, a.window, rec.radius == s) for s in radii]
            for q in range(R):
                if q == b:
                    continue
                f = pair(x, rec.boundary_position(q), tables.groups)
                start = T[f]
                moved = np.linalg.norm(x[f] - rec.boundary_position(q), axis=1) / rec.radius
                rough = roughness(start, rec, q, a.window)
                far = moved >= np.quantile(moved, 0.9)
                row = {"bias": tables.through(x, T, q) / own - 1, "rough": rough / own_rough,
                       "far_share": roughness(start, rec, q, a.window, far) / rough,
                       **{f"rough_{s * 1e3:g}mm": roughness(start, rec, q, a.window,
                                                            rec.radius == s) / o
                          for s, o in zip(radii, own_class)},
                       **{f"moved_{s * 1e3:g}mm": moved[rec.radius == s].mean() for s in radii}}
                for c, (sch, stores) in scaled.items():
                    end = sch.replay(start, stores[q])
                    row[f"bias_x{c:g}"] = estimators.log_decay(start, end, C) / own - 1
                rows.append(row)
    print(f"{a.recording}: {R} recorded periods, {len(rows)} (field, table) pairs, roughness "
          f"over the first {a.window} contact samples ({a.window * rec.sample_every * rec.dt:.3g} s)")
    for k in rows[0]:
        m, se = mean_se([r[k] for r in rows])
        print(f"  {k:>16}: {m:+.4f} +- {se:.4f}")
    rb = np.corrcoef([r["bias"] for r in rows], [r["rough"] for r in rows])[0, 1]
    print(f"  correlation of the bias with the roughness over the pairs: {rb:+.3f}")


def tables_scaled(tables, rec, c):
    """The exact scheme with every conductance times c (a slot c times
    longer: the exchange of a row is H x slot) and its stores."""
    sch = scheme("exact", rec.heat_capacity, tables.scheme.slot * c, rec.wall_temperature)
    return sch, [type(s)(s.group, sch) for s in tables.stores]


if __name__ == "__main__":
    main()
