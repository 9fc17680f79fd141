"""The figure scripts read the results objects back from the reports the
commands wrote (Comparison.from_json), and draw every figure."""
import os
import shutil
import subprocess
import sys

from conftest import ROOT
from extrapolate.cli import main
from test_compare import _other, _reference

FIGURES = os.path.join(ROOT, "figures")


def _figure(script, *args):
    p = subprocess.run([sys.executable, os.path.join(FIGURES, script), *map(str, args)],
                       capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0, p.stderr[-2000:]
    return p.stdout


def test_the_demo_and_validation_figures_draw_from_the_compare_report(tmp_path):
    """A compare report with a twin (the demo's folder: recording.h5,
    extrapolation.h5, twin.h5, report.json): figures/demo.py draws its four
    figures, among them the timing table (a Timing read back) and the
    errors by cell count; figures/validate.py its envelope figure."""
    out = tmp_path / "demo"
    out.mkdir()
    x, T, _, _ = _reference(out / "recording.h5")
    shutil.copy(out / "recording.h5", out / "rec.h5")         # the name _other reads the id of
    _reference(out / "twin.h5", rng=1)
    _other(out / "extrapolation.h5", x, T + 0.1)
    assert main(["compare", str(out / "recording.h5"), str(out / "extrapolation.h5"), "--twin",
                 str(out / "twin.h5"), "--cells", "20", "--report",
                 str(out / "report.json")]) == 0
    said = _figure("demo.py", out, "--to", tmp_path / "fig")
    drawn = sorted(os.listdir(tmp_path / "fig"))
    assert drawn == [f"demo_{n}.png" for n in ("cross_section", "errors", "group_means",
                                                "timing")]
    assert all(os.path.getsize(tmp_path / "fig" / f) > 10_000 for f in drawn)
    assert "figures written to" in said
    shutil.copy(out / "report.json", out / "report-cycle.json")
    _figure("validate.py", out, "cycle", "--to", tmp_path / "val")
    assert os.path.getsize(tmp_path / "val" / "validate_observables.png") > 10_000


def test_the_side_by_side_table_is_the_cost_model_of_its_inputs(tmp_path):
    """figures/side_by_side.py: every row of its table is analysis.cost's
    model of the drum's inputs (the wall clock of K replicates), and the
    figure is drawn."""
    import json
    import math
    from extrapolate.analysis import cost
    from extrapolate.analysis.cross_validation import Debiased
    inputs = os.path.join(FIGURES, "side_by_side_inputs.json")
    text = _figure("side_by_side.py", inputs, "--to", tmp_path, "--name", "s")
    assert (tmp_path / "s.png").stat().st_size > 0
    assert (tmp_path / "s.md").read_text() == text
    drums = json.load(open(inputs))["drums"]
    rows = [r.split(" | ") for r in text.splitlines()[2:]]
    assert len(rows) == len(drums) * 2 * 5
    for name, tol, K, periods, _, wall, *_ in rows:
        d = drums[name.strip("| ")]
        p = d["pairing"]
        c = cost.model(d["until_s"], d["recorded_s"], d["plain_s"], d["start_s"], d["sampling"],
                       d["recorded_periods"], 100, float(tol.strip("%")) / 100, int(K),
                       Debiased(1.0, None, p["tables"], p["per_pairing"],
                                p["per_pairing_error"], 0.0, False))
        assert periods == f"{c.needed_workers} p"
        assert math.isclose(float(wall.split(" s")[0].replace(",", "")), c.wall_recorded,
                            abs_tol=0.5)
