"""Benchmark (not a test): a rotating facet drum on YADE's MPI module (yade.mpy)
against the same drum in one process.

    yade -n -x benchmarks/mpy_drum.py [LAYERS] [STEPS] [--keep-remote|--erase-remote] [--still]
    mpiexec --allow-run-as-root --oversubscribe -n K yade -n -x benchmarks/mpy_drum.py ...

The drum: a 24-facet cylinder of radius 6 cm turning once a second about its
horizontal axis z (YADE's RotationEngine on the facets), LAYERS layers of 67
spheres of 4 mm (linear elastic-frictional contacts, E = 1e7 Pa), set on a
lattice in the lower half and let fall; dt = 2e-5 s.  Under mpiexec the
master (rank 0) keeps the facets and K - 1 workers each take a slab of the
drum along its axis.  The first STEPS / 2 steps settle the bed, the next
STEPS / 2 are timed.  Printed (one JSON line, by rank 0): the spheres, how
many have left the shell (further from the axis than its radius), the bed's
centroid (its angle from the vertical, degrees, and distance from the axis,
m) after the run, and the wall-clock seconds per timed step.

mpy's default (`ERASE_REMOTE = True`) erases from each worker the master's
bodies that were not near its subdomain at the last parallel collision
detection; --keep-remote sets it False (every worker keeps every facet).
In either case the shell does not turn in the workers (they move their own
bodies only, and receive no states from the master): their spheres meet a
24-gon standing still whose surface moves.  `extrapolate.dem.subdomains`
(the MPI recorder) moves the master's bodies in each worker; this script,
kept as it was measured, does not (docs/results.md).
"""
import json
import math
import os
import sys
import time

from yade import geom

rank = os.getenv("OMPI_COMM_WORLD_RANK")
rank = None if rank is None else int(rank)
size = int(os.getenv("OMPI_COMM_WORLD_SIZE", "1"))
args = [a for a in sys.argv[1:] if not a.startswith("--")]
LAYERS = int(args[0]) if args else 4
STEPS = int(args[1]) if len(args) > 1 else 5000
R, r = 0.06, 0.004                                  # m
gap = 2.2 * r
L = (LAYERS + 1) * gap                              # m
O.materials.append(FrictMat(young=1e7, poisson=0.3, frictionAngle=0.3, density=2500, label="m"))
facets = O.bodies.append(geom.facetCylinder((0, 0, L / 2), R, L, segmentsNumber=24, wallMask=7,
                                            material="m"))
spheres = [O.bodies.append(sphere((ix * gap, iy * gap, iz * gap), r, material="m"))
           for iz in range(1, LAYERS + 1) for ix in range(-12, 13) for iy in range(-12, 1)
           if math.hypot(ix * gap, iy * gap) < R - 1.5 * r]
if rank is not None:                                # slabs along the axis; facets stay on rank 0
    for i in spheres:
        O.bodies[i].subdomain = 1 + min(size - 2, int(O.bodies[i].state.pos[2] / L * (size - 1)))
O.engines = [ForceResetter(),
             InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()]),
             InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()],
                             [Ip2_FrictMat_FrictMat_FrictPhys()],
                             [Law2_ScGeom_FrictPhys_CundallStrack()]),
             RotationEngine(ids=facets, rotationAxis=(0, 0, 1), rotateAroundZero=True,
                            zeroPoint=(0, 0, 0),
                            angularVelocity=0.0 if "--still" in sys.argv else 2 * math.pi),
             NewtonIntegrator(gravity=(0, -9.81, 0), damping=0.3)]
O.dt = 2e-5


def report(seconds, label):
    x = [O.bodies[i].state.pos for i in spheres]
    cx, cy = (sum(p[k] for p in x) / len(x) for k in (0, 1))
    print(json.dumps({"run": label, "spheres": len(spheres), "steps": STEPS,
                      "outside_shell": sum(1 for p in x if math.hypot(p[0], p[1]) > R),
                      "centroid_angle_deg": math.degrees(math.atan2(cx, -cy)),
                      "centroid_radius_m": math.hypot(cx, cy),
                      "seconds_per_step": seconds / (STEPS - STEPS // 2)}), flush=True)


if rank is None:
    O.run(STEPS // 2, True)
    t = time.perf_counter()
    O.run(STEPS - STEPS // 2, True)
    report(time.perf_counter() - t, "one process")
else:
    from yade import mpy as mp
    mp.VERBOSE_OUTPUT = False
    mp.ERASE_REMOTE = "--keep-remote" not in sys.argv
    mp.mpirun(STEPS // 2)
    t = time.perf_counter()
    mp.mpirun(STEPS - STEPS // 2)
    seconds = time.perf_counter() - t
    mp.mergeScene()
    if rank == 0:
        report(seconds, f"mpy, {size - 1} workers, ERASE_REMOTE {mp.ERASE_REMOTE}")
    mp.MPI.Finalize()
