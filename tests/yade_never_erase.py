# Run by tests/test_yade_example.py:  yade -n -x tests/yade_never_erase.py MODE OUT.h5
# The tiny drum with the linear law told never to erase a contact
# (Law2_ScGeom_FrictPhys_CundallStrack.neverErase): spheres that part stay
# real interactions at negative overlap until their bounding boxes part, and
# YADE's heat engine conducts through them.  Recorded with contacts=MODE
# ("positions" or "interactions") over 1,000 steps.
import os
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
sys.path.insert(0, os.path.join(HERE, "..", "yade_scripts"))
import drum  # noqa: E402
from extrapolate.dem import Recorder, run_steps, start_heat  # noqa: E402
from extrapolate.dem import scene as scenes  # noqa: E402
from yade import O  # noqa: E402

mode, out = sys.argv[1], sys.argv[2]
sc = scenes.load(os.path.join(HERE, "..", "scenes", "tiny.toml"),
                 {"particles.contact_law": "linear",
                  "scene.effects": ["gravity", "rotation", "conduction"]})
fids, sids = drum.build(sc)
loop = [e for e in O.engines if type(e).__name__ == "InteractionLoop"][0]
loop.lawDispatcher.functors[0].neverErase = True
recorder = Recorder(out, sids, 1000, sample_every=1, contacts=mode, prefix="[never-erase]")
run_steps("settle", 4000, "[never-erase]")
O.engines[[e.label for e in O.engines].index("spin")].angularVelocity = 6.0
run_steps("spin", 3000, "[never-erase]")
start_heat(sids, lambda x: np.where(x[:, 0] < np.median(x[:, 0]), 350.0, 300.0), "[never-erase]")
recorder.run()
