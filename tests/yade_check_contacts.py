# Run by tests/test_yade_drum.py:  yade -n -x tests/yade_check_contacts.py SCENE OUT.json
# In the turning drum of SCENE, compares the contacts found from positions
# with YADE's real interactions at every step of 2,000
# (Recorder.check_positions raises if they differ), then asks the check to refuse two wrong sets.
import json
import os
import sys


sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), "..", "yade_scripts"))
import drum  # noqa: E402
from extrapolate.dem import scene as scenes  # noqa: E402
from extrapolate.dem import Recorder, RecorderMismatch, positions  # noqa: E402
from extrapolate.dem.contacts import ContactFinder  # noqa: E402
from yade import O, PyRunner  # noqa: E402

scene_path, out = sys.argv[1], sys.argv[2]
sc = scenes.load(scene_path, {})
fids, sids = drum.build(sc)
O.run(6000, True)                                   # settle
O.engines[[e.label for e in O.engines].index("spin")].angularVelocity = 6.0
# the recorder's check, never run: its path is not written
rec = Recorder(out + ".h5", sids, 1, sample_every=1, conductivity=1.0, specific_heat=1.0)
find = ContactFinder([O.bodies[i].shape.radius for i in sids])
seen = []


def every_step():                                   # after the InteractionLoop, like the recorder
    found = find(positions(sids))
    rec.check_positions(*found)
    seen.append(len(found[0]))


eng = list(O.engines)
eng.insert([type(e).__name__ for e in eng].index("InteractionLoop") + 1,
           PyRunner(iterPeriod=1, command="every_step()"))
O.engines = eng
O.run(2000, True)
i, j, o = find(positions(sids))
refused = []
for bad in ((i[1:], j[1:], o[1:]), (i, j, o + 1e-12)):
    try:
        rec.check_positions(*bad)
        refused.append(False)
    except RecorderMismatch:
        refused.append(True)
with open(out, "w") as f:
    json.dump({"steps": len(seen), "contacts": seen, "rebuilds": find.rebuilds,
               "refused": refused}, f)
