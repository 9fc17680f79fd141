"""The check from the recording alone against the check from reference
periods and against what windows of the recording actually do
(docs/trust.md, section 12), from folders of DEM runs (recording.h5 with
recorded periods, reference periods, twin*.h5).

    /usr/bin/python3 evidence/trust_recorded.py out/tiny16 out/agit16 ... [--windows 4 8]

Printed per folder:
(1) the cross-validation (extrapolate check from the recorded periods
    alone): its bias and sampling error, beside the reference check's;
(2) for disjoint windows of L recorded periods: the late decay of the
    window's cycle (from the DEM's field at the window's end, over the
    reference periods' length) against the DEM ensemble's, the window's own
    cross-validated sampling error, and the reference periods' estimate for
    L periods; the ratio of the windows' RMS error to each estimate;
(3) the default (the cycle of all R): its heating times against the DEM and
    twins' mean, and the interval the sampling error gives them; over all
    folders, how often the mean is inside the interval, and the RMS of the
    errors over the interval's sigma (1: the sigma is the errors' size).
"""
import argparse
import glob
import os

import numpy as np

from extrapolate.analysis import cross_validation, estimators, jackknife, timing, trust
from extrapolate.files.outputs import write_text
from extrapolate.observables import fall_times, gap, spread
from extrapolate.files.recording import read_recording, root_attributes
from extrapolate.files.series import load_series
from extrapolate.files.table_store import scratch
from trust_sampling import Replays, late_decay

FRACTIONS = (0.5, 0.25)


def heating_times(t, T, C, hot):
    """{name: s} times after t[0] for the gap and std(T) to fall to FRACTIONS."""
    out = {}
    for name, series in (("gap", gap(T, hot)), ("std", spread(T, C))):
        ft = fall_times(t - t[0], series, FRACTIONS)
        out.update({f"{name} {f:.0%}": ft[f] for f in FRACTIONS})
    return out


def folder_report(folder, windows):
    path = os.path.join(folder, "recording.h5")
    rec = read_recording(path)
    R, C = rec.recorded_periods, rec.heat_capacity
    hot = rec.T0 > 0.5 * (rec.T0.max() + rec.T0.min())
    twins = sorted(f for f in glob.glob(os.path.join(folder, "twin*.h5"))
                   if not f.endswith(".partial.h5"))
    dem = [load_series(f) for f in [path] + twins]
    K = min(len(s.time) for s in dem) - 1
    sd_dem = [spread(s.temperature[:K + 1], C) for s in dem]
    rates = np.array([late_decay(sd) for sd in sd_dem])
    ref = trust.check(path)
    out = {"folder": folder, "R": R, "K": K, "twins": len(twins)}
    with scratch() as file:
        tables = cross_validation.PeriodTables(rec, file)
        cc = cross_validation.cross_check(rec, tables)
        out.update(ref_bias=ref.reference.bias, ref_bias_err=ref.reference.error,
                   ref_verdict=ref.reference.verdict(), ref_sampling=ref.sampling,
                   cc_bias=cc.bias.bias, cc_bias_err=cc.bias.error, cc_verdict=cc.bias.verdict(),
                   cc_sampling=cc.sampling)
        own_ref = [estimators.log_decay(a, b, C) for a, b in zip(dem[0].temperature[:-1],
                                                           dem[0].temperature[1:])]
        rp = Replays(rec, file.create_group("cycles"))
        out["windows"] = {}
        for L in windows:
            rows = []
            for a in range(0, R - L + 1, L):
                jk = [jackknife.jackknife(rec, tables, range(a, a + L), b, K, ("std",))["std"][1]
                      for b in (1, 2)]
                late = late_decay(spread(rp.cycle(a, L, K), C))
                rows.append((late / rates.mean() - 1, *[np.nan if j is None else j for j in jk]))
            rows = np.array(rows, float)
            out["windows"][L] = {"count": len(rows), "errors": rows[:, 0],
                                 "rms": float(np.sqrt(np.mean(rows[:, 0] ** 2))),
                                 "cc": float(np.sqrt(np.nanmean(rows[:, 1] ** 2))),
                                 "jk2": float(np.sqrt(np.nanmean(rows[:, 2] ** 2))),
                                 "jk2_each": rows[:, 2],
                                 "ref": estimators.sampling_error(own_ref, L)}
        ext = rp.cycle(0, R, K)
        # held out: the DEM's decay over [e, e + M) predicted by the cycle of the M
        # recorded periods before e, from the DEM's field at e
        out["held_out"] = {}
        for M in windows:
            errs = []
            for e in range(M, R - M + 1):
                pred = rp.cycle(e - M, M, M)
                d_pred = estimators.log_decay(pred[0], pred[-1], C)
                d_dem = estimators.log_decay(rec.boundary_temperature(e),
                                        rec.boundary_temperature(e + M), C)
                errs.append(d_pred / d_dem - 1)
            out["held_out"][M] = np.array(errs)
        # windows ending at e = R, R - L, ...: their cycle from the DEM's field at e
        # against the DEM from e (the twins' spread at t1 its scatter), each with
        # its own cross-validated check
        theirs = [heating_times(s.time[:K + 1], s.temperature[:K + 1], C, hot) for s in dem]
        scatter = {k: np.std([h[k] for h in theirs], ddof=1) / np.mean([h[k] for h in theirs])
                  for k in theirs[0] if all(h[k] is not None for h in theirs)}
        out["cover"] = []
        for L in windows:
            for e in range(R, L - 1, -L):
                w = cross_validation.cross_check(rec, tables, range(e - L, e))
                jks = jackknife.time_jackknife(rec, tables, range(e - L, e))
                t = np.concatenate([rec.t0 + rec.tau * np.arange(e, R), dem[0].time])
                T = np.concatenate([np.reshape([rec.boundary_temperature(b) for b in range(e, R)],
                                               (R - e, rec.n)), dem[0].temperature])
                mine = heating_times(t, rp.cycle(e - L, L, len(t) - 1), C, hot)
                truth = heating_times(t, T, C, hot)
                for k, v in mine.items():
                    if v is None or truth[k] is None or k not in scatter or not (
                            np.isfinite(v) and np.isfinite(truth[k])):
                        continue
                    jk = jks[k][1]
                    if e == R:        # from t1: against the DEM and twins' mean, its error
                        m = np.mean([h[k] for h in theirs])
                        out["cover"].append((L, e, k, v, m, scatter[k] * m / np.sqrt(len(dem)),
                                             jk, w.bias.bias, w.bias.error, R))
                    else:             # from inside the recording: the DEM alone, its scatter
                        out["cover"].append((L, e, k, v, truth[k], scatter[k] * truth[k],
                                             jk, w.bias.bias, w.bias.error, R))
    t = dem[0].time[:K + 1]
    mine = heating_times(t, ext, C, hot)
    out["heating"] = {k: (v, np.mean([h[k] for h in theirs]),
                          np.std([h[k] for h in theirs], ddof=1)) for k, v in mine.items()}
    out["late"] = (late_decay(spread(ext, C)) / rates.mean() - 1,
                   rates.std(ddof=1) / abs(rates.mean()))
    until, record, plain, _ = timing.dem_seconds(root_attributes(path))
    out["seconds"] = {"until_t0": until, "recorded_period": record / R, "plain_period": plain}
    return out


def figure_data(r):
    """What figures/trust_cost.py draws of one folder (JSON-ready)."""
    return {"folder": r["folder"], "R": r["R"], "twins": r["twins"], "seconds": r["seconds"],
            "ensemble_late_spread": r["late"][1],
            "windows": {str(L): {"errors": w["errors"].tolist(),
                                 "jackknife": [None if not np.isfinite(v) else float(v)
                                               for v in w["jk2_each"]]}
                        for L, w in r["windows"].items()},
            # the heating times of the window ending at t1, against the DEM and
            # twins' mean: relative error, the interval's sigma (jackknife,
            # before the widening), the ensemble's own spread (one run's)
            "heating": {str(L): [{"time": name, "error": v / m - 1, "sigma": jk,
                                  "spread": sd * np.sqrt(r["twins"] + 1) / m}
                                 for (LL, e, name, v, m, sd, jk, *_) in r["cover"]
                                 if LL == L and e == r["R"]]
                        for L in r["windows"]}}


def show(r):
    print(f"{r['folder']}: R = {r['R']} recorded, {r['K']} reference periods, {r['twins']} twins")
    print(f"  bias: cross-validated {r['cc_bias']:+.1%} +- {r['cc_bias_err']:.1%} "
          f"({r['cc_verdict']}); reference {r['ref_bias']:+.1%} +- {r['ref_bias_err']:.1%} "
          f"({r['ref_verdict']})")
    cs, rs = r["cc_sampling"], r["ref_sampling"]
    print(f"  sampling error of the {r['R']} recorded periods: cross-validated "
          f"+-{cs:.1%}, reference +-{rs:.1%}" if cs is not None and rs is not None else
          f"  sampling error: cross-validated {cs}, reference {rs}")
    for L, w in r["windows"].items():
        ref = "-" if w["ref"] is None else f"{w['ref']:.1%}"
        print(f"  {w['count']} windows of {L}: late decay off by "
              + " ".join(f"{e:+.1%}" for e in w["errors"])
              + f"; RMS {w['rms']:.1%}, jackknife estimate (blocks of 1) {w['cc']:.1%} "
              f"(x{w['rms'] / w['cc']:.2f}), (blocks of 2) {w['jk2']:.1%}, reference {ref}"
              + ("" if w["ref"] is None else f" (x{w['rms'] / w['ref']:.2f})"))
    for M, errs in r["held_out"].items():
        if len(errs):
            print(f"  held out, {M} periods predicted by the {M} before ({len(errs)} "
                  f"overlapping): decay off by mean {errs.mean():+.1%}, RMS "
                  f"{np.sqrt(np.mean(errs ** 2)):.1%}: " + " ".join(f"{e:+.1%}" for e in errs))
    late, spread = r["late"]
    print(f"  the default (cycle of {r['R']}): late decay {late:+.1%} from the ensemble's "
          f"(its spread {spread:.1%})")
    for k, (v, m, sd) in r["heating"].items():
        if v is not None and m is not None and np.isfinite(v) and np.isfinite(m):
            print(f"    {k}: {v:.3g} s, DEM and twins {m:.3g} s (sd {sd:.2g}): {v / m - 1:+.1%}")


def coverage(rows, sigma, width):
    """Of the rows (L, e, name, extrapolated s, DEM s, DEM scatter s,
    jackknife, bias, bias error), the share whose DEM time is inside
    +-width(row) sqrt((sigma(row) t)^2 + scatter^2), sigma relative."""
    inside = [abs(v - m) <= width(r) * np.hypot(sigma(r) * v, sd) for r in rows
              for (_, _, _, v, m, sd, *_) in [r]]
    return float(np.mean(inside)) if inside else float("nan")


def rms_z(rows):
    """RMS over the rows of (extrapolated - DEM) / sqrt((jackknife t)^2 +
    scatter^2): 1 where the printed sigma (before Student's widening) is the
    error's size, below 1 where it is wider than the errors, above where
    narrower."""
    z = np.array([(v - m) / np.hypot(r[6] * v, sd) for r in rows if r[6] is not None
                  and np.isfinite(r[6]) for (_, _, _, v, m, sd, *_) in [r]])
    z = z[np.isfinite(z)]        # a time the window's DEM never reached has none
    return float(np.sqrt(np.mean(np.square(z)))) if len(z) else float("nan")


def student(r):
    """The 97.5 % quantile of Student's t with the jackknife's degrees of
    freedom (L / 2 blocks - 1)."""
    from scipy.stats import t
    return float(t.ppf(0.975, r[0] // 2 - 1))


SIGMAS = {"2 sigma": (lambda r: r[6] or 0.0, lambda r: 2.0),
          "t quantile": (lambda r: r[6] or 0.0, student),
          "2 sigma with the bias": (lambda r: np.sqrt((r[6] or 0.0) ** 2 + r[7] ** 2 + r[8] ** 2),
                                    lambda r: 2.0)}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("folders", nargs="+")
    p.add_argument("--windows", type=int, nargs="+", default=[4, 8])
    p.add_argument("--json", help="write what figures/trust_cost.py draws to this file")
    a = p.parse_args()
    rows, reports = [], []
    for f in a.folders:
        r = folder_report(f, a.windows)
        reports.append(r)
        show(r)
        for L in a.windows:
            mine = [c for c in r["cover"] if c[0] == L]
            print(f"  windows of {L} ending at {sorted({c[1] for c in mine})}: heating times "
                  "off by " + " ".join(f"{c[3] / c[4] - 1:+.1%}" for c in mine) + "; inside: "
                  + ", ".join(f"{name} {coverage(mine, *fn):.0%}" for name, fn in SIGMAS.items()))
        rows += r["cover"]
    for L in a.windows:
        mine = [c for c in rows if c[0] == L]
        for label, part in (("from t1", [c for c in mine if c[1] == c[9]]),
                            ("from inside the recording", [c for c in mine if c[1] != c[9]])):
            if part:
                print(f"all folders, windows of {L} {label} ({len(part)} heating times): inside: "
                      + ", ".join(f"{name} {coverage(part, *fn):.0%}"
                                  for name, fn in SIGMAS.items())
                      + f"; error over the interval's sigma, RMS {rms_z(part):.2f}")
        z = [w["errors"] / w["jk2_each"] for r in reports for w in [r["windows"][L]]]
        z = np.concatenate(z)
        z = z[np.isfinite(z)]
        print(f"all folders, windows of {L}: late decay error over the jackknife's, RMS "
              f"{np.sqrt(np.mean(z ** 2)):.2f} over {len(z)} windows")
    if a.json:
        import json
        write_text(a.json, json.dumps([figure_data(r) for r in reports], indent=1))


if __name__ == "__main__":
    main()
