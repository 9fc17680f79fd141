# Run by tests/test_yade_misuse.py:  yade -n -x tests/yade_library_inputs.py FOLDER
# Bad inputs to the library's public names, on the tiny drum (built by
# drum.py's own build): one JSON line per probe, {"probe", "error" (the
# exception's class, or null: accepted), "message"}; FOLDER is where
# outputs would go (the test checks that nothing was written).
import json
import os
import sys

import numpy as np

ROOT = os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), "..")
sys.path[:0] = [ROOT, os.path.join(ROOT, "yade_scripts")]
import drum  # noqa: E402
from extrapolate.dem import (HeatedWall, Recorder, heat_engines, perturb, positions,  # noqa: E402
                             run_steps, save_bed, shell_facets)
from extrapolate.dem import scene as scenes  # noqa: E402
from yade import O  # noqa: E402

folder = sys.argv[1]
sc = scenes.load(os.path.join(ROOT, "scenes", "tiny.toml"), {})
fids, sids = drum.build(sc)
out = os.path.join(folder, "r.h5")
x = positions(sids).copy()
PROBES = {
    "float ids": lambda: Recorder(out, [float(i) for i in sids], 100),
    "text ids": lambda: Recorder(out, [str(i) for i in sids], 100),
    "NaN period": lambda: Recorder(out, sids, float("nan")),
    "bool period": lambda: Recorder(out, sids, True),
    "None sample_every": lambda: Recorder(out, sids, 100, sample_every=None),
    "text wall": lambda: Recorder(out, sids, 100, wall="shell"),
    "negative conductivity": lambda: Recorder(out, sids, 100, conductivity=-1.0),
    "NaN specific heat": lambda: Recorder(out, sids, 100, specific_heat=float("nan")),
    "three conductivities": lambda: Recorder(out, sids, 100, conductivity=[1.0, 2.0, 3.0]),
    "attrs a list": lambda: Recorder(out, sids, 100, attrs=[1, 2]),
    "attrs an object": lambda: Recorder(out, sids, 100, attrs={"x": object()}),
    "attrs its own dt": lambda: Recorder(out, sids, 100, attrs={"dt": 5.0}),
    "empty path": lambda: Recorder("", sids, 100),
    "check not callable": lambda: Recorder(out, sids, 100, check=5),
    "NaN perturbation": lambda: perturb(sids, float("nan"), 1, 1),
    "negative perturbation": lambda: perturb(sids, -1e-7, 1, 1),
    "bed into a folder": lambda: save_bed(folder, "key", sids, 1.0),
    "text T0": lambda: heat_engines("hot", 100.0, 840.0),
    "zero conductivity": lambda: heat_engines(300.0, 0.0, 840.0),
    "half a step": lambda: run_steps("probe", 2.5, "[probe]"),
    "text steps": lambda: run_steps("probe", "5", "[probe]"),
    "ids past the bodies": lambda: positions([len(O.bodies) + 5]),
    "NaN wall temperature": lambda: HeatedWall(sids, shell_facets(), float("nan"), 20.0),
    "text wall temperature": lambda: HeatedWall(sids, shell_facets(), "350", 20.0),
}
for name, probe in PROBES.items():
    try:
        probe()
        error, message = None, ""
    except Exception as e:
        error, message = type(e).__name__, str(e)
    print(json.dumps({"probe": name, "error": error, "message": message}), flush=True)
print(json.dumps({"probe": "positions moved", "error": None,
                  "message": str(float(np.abs(positions(sids) - x).max()))}), flush=True)
