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
