# Benchmark (not a test): where the recorder's own time goes, per DEM step.
#
#   yade -n -x benchmarks/recorder_profile.py SCENE.toml BED.xml.bz2 [steps=2000] [n=1]
#       [contacts=positions] [skin=S]
#
# From the scene's saved bed (made by `drum.py SCENE bed=BED` if missing):
# the heat engine started, then `steps` steps recorded by a Recorder sampling
# every n steps, with its Python pieces timed (wall clock, summed over the
# run): the sample runner as a whole, and inside it YADE's positions, the
# contact search (or YADE's interactions), the flushes (the conductances,
# the coding and the HDF5 writes), the position runner. The DEM step without
# the recorder is timed just before, over as many steps, for the ratio.
# skin: the contact search's margin, in largest radii, instead of the
# Recorder's (its rebuilds counted).
# Units: microseconds per DEM step.
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(sys.argv[0]))
ROOT = os.path.join(HERE, "..")
sys.path.insert(0, ROOT)
from extrapolate.dem import Recorder, load_bed, start_heat  # noqa: E402
from extrapolate.dem import recorder as recorder_module  # noqa: E402
from extrapolate.dem import scene as scenes  # noqa: E402
from extrapolate.dem.contacts import ContactFinder  # noqa: E402
from extrapolate.files.recording_writer import RecordingWriter  # noqa: E402
from yade import O  # noqa: E402

given = [a for a in sys.argv[1:] if "=" not in a]
options = dict(a.split("=", 1) for a in sys.argv[1:] if "=" in a)
if len(given) != 2:
    sys.exit("usage: yade -n -x benchmarks/recorder_profile.py SCENE.toml BED.xml.bz2 "
             "[steps=2000] [n=1] [contacts=positions]")
scene_path, bed = given
steps, n = int(options.get("steps", 2000)), int(options.get("n", 1))
sc = scenes.load(scene_path, {})
if not os.path.exists(bed):
    subprocess.run(["yade", "-n", "-x", os.path.join(ROOT, "yade_scripts", "drum.py"), scene_path,
                    f"bed={bed}"], check=True, stdout=subprocess.DEVNULL)

spent = {}


def timed(owner, name, label):
    """Wrap owner.name so that its wall clock is summed in spent[label]."""
    inner = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t = time.perf_counter()
        try:
            return inner(*args, **kwargs)
        finally:
            spent[label] = spent.get(label, 0.0) + time.perf_counter() - t
    setattr(owner, name, wrapper)


if "skin" in options:       # instead of the Recorder's: SKIN_PER_STEP x n, at most SKIN_MAX
    made = ContactFinder.__init__
    ContactFinder.__init__ = lambda self, radius, skin=None: made(
        self, radius, float(options["skin"]) * float(max(radius)))
for owner, name, label in ((Recorder, "sample", "sample runner (all of it)"),
                           (recorder_module, "positions", "  YADE's positions"),
                           (ContactFinder, "__call__", "  contacts from positions"),
                           (Recorder, "interactions", "  YADE's interactions"),
                           (Recorder, "flush", "  flushes"),
                           (RecordingWriter, "add_samples", "    their HDF5 writes and coding"),
                           (Recorder, "_add_position", "position runner")):
    timed(owner, name, label)

sids, _ = load_bed(bed, scenes.bed_key(sc))
O.engines[[e.label for e in O.engines].index("spin")].angularVelocity = \
    sc["derived"]["angular_velocity"]
start_heat(sids, np.full(len(sids), sc["thermal"]["cold_temperature"]), "[bench]")
wall = time.perf_counter()
O.run(steps, True)
plain = time.perf_counter() - wall
with tempfile.TemporaryDirectory() as folder:
    wall = time.perf_counter()
    recorder = Recorder(os.path.join(folder, "r.h5"), sids, steps, sample_every=n,
                        position_every=400, contacts=options.get("contacts", "positions"),
                        prefix="[bench]")
    recorder.run()
    recorded = time.perf_counter() - wall
if recorder.find is not None:
    print(f"contact search: skin {recorder.find.skin / recorder.r.max():g} largest radii, "
          f"rebuilt {recorder.find.rebuilds} times "
          f"in {steps // n} samples")
print(f"{len(sids)} spheres, {steps} steps, n = {n}: plain DEM (heat engine) "
      f"{plain * 1e6 / steps:.1f} us a step, recorded {recorded * 1e6 / steps:.1f} us "
      f"({recorded / plain:.2f}x; the Recorder's run includes its checks and the file)")
for label, s in spent.items():
    print(f"  {label:<36} {s * 1e6 / steps:10.1f} us a step")
