"""Helpers to run the YADE scripts from tests (tiny scenes only)."""
import os
import shutil
import subprocess

import pytest

from conftest import ROOT

DRUM = os.path.join(ROOT, "yade_scripts", "drum.py")
TWO_SPHERES = os.path.join(ROOT, "yade_scripts", "two_spheres.py")
TINY = os.path.join(ROOT, "scenes", "tiny.toml")
KILN = os.path.join(ROOT, "scenes", "kiln.toml")

needs_yade = pytest.mark.skipif(shutil.which("yade") is None, reason="YADE is not installed")


def yade(script, *args, check=True, timeout=300, cwd=None):
    """Run `yade -n -x script args`; returns the CompletedProcess."""
    p = subprocess.run(["yade", "-n", "-x", script, *map(str, args)], capture_output=True,
                       text=True, timeout=timeout, cwd=cwd)
    if check and p.returncode != 0:
        raise AssertionError(f"yade exited {p.returncode}:\n{p.stdout[-3000:]}\n{p.stderr[-3000:]}")
    return p
