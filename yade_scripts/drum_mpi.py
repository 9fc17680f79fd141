# The rotating drum of a TOML scene on YADE's MPI (yade.mpy), mechanics only.
# Units: SI (m, s, kg, K, Pa, W).
#
#   mpiexec --allow-run-as-root -n K yade -n -x yade_scripts/drum_mpi.py SCENE.toml OUT.h5 \
#       bed=BED.xml.bz2 'scene.effects=["gravity","rotation",...]' time.reference_periods=0 \
#       [section.key=value ...]
#
# K >= 2 ranks: rank 0 keeps the shell, K - 1 workers a slab of the spheres
# each along the axis; t0 is 200 steps after the split (extrapolate.dem.subdomains).
# The spun-up bed is made by rank 0 if BED does not
# exist (as drum.py bed=BED makes it, on one process) and loaded by every
# rank.  Each worker writes OUT.part-k.h5, rank 0 the head OUT.part-0.h5,
# and at t1 rank 0 merges them into OUT.h5 (docs/data-contract.md), a
# recording with T(t0) and no T(t1): `extrapolate run` conducts
# from its overlaps.  `extrapolate merge OUT.h5` merges complete
# parts again.  Refused: the effects conduction and wall_conduction (the
# heat engine and the heated shell run on one process: drum.py), reference
# periods (a yardstick needs the heat engine).
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(sys.argv[0])))
import drum  # noqa: E402  (drum.py beside this script: the scene, its bed, t0)
from drum import fail  # noqa: E402
from extrapolate.dem.subdomains import SubdomainRecorder, stop_lines  # noqa: E402
from extrapolate.files.outputs import quiet_disk_full  # noqa: E402

LOG = "[drum-mpi]"


def main():
    path, out, overrides, files = drum.arguments(
        "usage: mpiexec -n K yade -n -x yade_scripts/drum_mpi.py SCENE.toml OUT.h5 "
        "bed=BED.xml.bz2 'scene.effects=[...]' time.reference_periods=0 [section.key=value ...] "
        "(see the script's first lines)")
    stop_lines(LOG, out)             # Ctrl-C or SIGTERM from now on: one line on each rank
    sc = drum.load_scene(path, out, overrides, files)
    tm, p = sc["time"], sc["particles"]
    effects = set(sc["scene"]["effects"])
    why = None
    if effects & {"conduction", "wall_conduction"}:
        why = (f"the effects {', '.join(sorted(effects & {'conduction', 'wall_conduction'}))} "
               "run on one process (yade_scripts/drum.py): under MPI the DEM records mechanics "
               "only (give scene.effects without them)")
    elif tm["reference_periods"]:
        why = ("reference periods are the heat engine's yardstick (one process): give "
               "time.reference_periods=0")
    elif not out or not files["bed"]:
        why = "give OUT.h5 and bed=BED.xml.bz2 (made by rank 0 if it does not exist)"
    elif files["save_t1"] or files["from_t1"] or tm["perturbation"]:
        why = ("twins (save_t1=, from_t1=, time.perturbation) run on one process: "
               "yade_scripts/drum.py")
    if why:
        fail(why)
    from yade import mpy
    mpy.configure()
    if mpy.numThreads < 2:           # before the bed is made
        fail("one MPI rank: run under mpiexec -n K with K >= 2 (rank 0 keeps the walls, "
             "K - 1 workers the spheres)")
    if mpy.rank == 0 and not os.path.exists(files["bed"]):
        drum.spun_up(sc, files["bed"])
    mpy.comm.Barrier()
    sids, _, seconds_bed = drum.spun_up(sc, files["bed"])
    attrs = {"scene": drum.scenes.to_json(sc), "scene_file": os.path.abspath(path),
             "tau_rotations": tm["tau"], "perturbation": tm["perturbation"],
             "perturb_at": tm["perturb_at"], "twin": tm["twin"],
             "bed": os.path.abspath(files["bed"]), "bed_loaded": True, "seconds_bed": seconds_bed}
    try:
        recorder = SubdomainRecorder(out, sids, sc["derived"]["tau_steps"], tm["recorded_periods"],
                                     tm["sample_every"], tm["position_every"],
                                     law=sc["thermal"]["conductance_law"],
                                     conductivity=p["conductivity"],
                                     specific_heat=p["specific_heat"],
                                     check=lambda x: drum.inside(x, sc), attrs=attrs, prefix=LOG)
    except ValueError as e:
        fail(e)
    recorder.run(lambda x: drum.bed_geometry.initial_temperatures(sc, x))


if __name__ == "__main__":
    with quiet_disk_full():
        main()
