# A user's own YADE drum, recorded with the toolkit's library (extrapolate.dem)
# and then extrapolated by its command line.  Units: SI (m, s, kg, K, Pa, W).
#
#   yade -n -x examples/hexagonal_drum.py [out=out/hexagonal.h5] [spheres=100]
#        [turns_per_period=0.5] [recorded=4] [reference=8] [twin=0] [sample_every=10]
#   extrapolate run out/hexagonal.h5 --periods 40 -o out/hexagonal-ext.h5
#   extrapolate heating out/hexagonal.h5 out/hexagonal-ext.h5
#
# What the TOML scenes of yade_scripts/drum.py cannot build: a drum of
# hexagonal cross-section (a facet mesh, as a yade.ymport mesh would give),
# two sphere sizes, the linear contact law (Cundall-Strack, with YADE's local
# damping), contacts recorded from YADE's own interactions, and the six sides
# held at 350 K (the end caps adiabatic) around a bed at 300 K.
# Parameters: yade-batch table columns, or name=value arguments.
import math
import os
import sys

import numpy as np
from yade import (O, FrictMat, ForceResetter, InsertionSortCollider, InteractionLoop,
                  Bo1_Facet_Aabb, Bo1_Sphere_Aabb, Ig2_Facet_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom,
                  Ip2_FrictMat_FrictMat_FrictPhys, Law2_ScGeom_FrictPhys_CundallStrack,
                  NewtonIntegrator, RotationEngine, utils)

# the toolkit, installed (make install) or beside this folder
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), ".."))
from extrapolate.dem import HeatedWall, Recorder, heat_engines, perturb, run_steps, \
    start_heat, thermal_state  # noqa: E402

DEFAULTS = dict(out="out/hexagonal.h5", spheres=100, turns_per_period=0.5, recorded=4,
                reference=8, twin=0, seed=1, contacts="interactions", sample_every=10)
utils.readParamsFromTable(noTableOk=True, **DEFAULTS)
from yade.params import table  # noqa: E402
for arg in sys.argv[1:]:
    key, value = arg.split("=", 1)
    setattr(table, key, type(DEFAULTS[key])(value))

R, L, TURN = 0.05, 0.04, 1.0          # m circumradius, m length, s a turn
r_small, r_large = 0.004, 0.005       # m, half the spheres each
wall = FrictMat(young=1e6, poisson=0.3, density=2500, frictionAngle=math.atan(0.5))
grain = FrictMat(young=1e6, poisson=0.3, density=2500, frictionAngle=math.atan(0.5))
O.materials.append([wall, grain])

# the shell: six sides, two triangles each; the caps: two hexagonal fans
corner = [(R * math.cos(a), R * math.sin(a)) for a in np.arange(6) * math.pi / 3]
sides, caps = [], []
for k in range(6):
    (x0, y0), (x1, y1) = corner[k], corner[(k + 1) % 6]
    sides += [utils.facet([(x0, y0, 0), (x1, y1, 0), (x1, y1, L)], material=wall),
              utils.facet([(x0, y0, 0), (x1, y1, L), (x0, y0, L)], material=wall)]
    caps += [utils.facet([(0, 0, z), (x0, y0, z), (x1, y1, z)], material=wall) for z in (0, L)]
side_ids = O.bodies.append(sides)
facet_ids = side_ids + O.bodies.append(caps)

# the bed: a loose lattice inside the inscribed circle, sizes shuffled
rng = np.random.default_rng(table.seed)
step = 2.1 * r_large
sites = [(x, y, z) for x in np.arange(-R, R, step) for y in np.arange(-R, R, step)
         for z in np.arange(step / 2, L - r_large, step)
         if math.hypot(x, y) < R * math.sqrt(3) / 2 - 1.2 * r_large]
if len(sites) < table.spheres:
    sys.exit(f"room for {len(sites)} spheres, not {table.spheres}")
radii = rng.permutation(np.r_[np.full(table.spheres // 2, r_small),
                              np.full(table.spheres - table.spheres // 2, r_large)])
sids = O.bodies.append([thermal_state(utils.sphere(s, r, material=grain))
                        for s, r in zip(sites[:table.spheres], radii)])

spin = RotationEngine(ids=facet_ids, rotationAxis=(0, 0, 1), rotateAroundZero=True,
                      zeroPoint=(0, 0, 0), angularVelocity=0.0)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()],
                    [Ip2_FrictMat_FrictMat_FrictPhys()], [Law2_ScGeom_FrictPhys_CundallStrack()]),
    *heat_engines(T0=300.0, conductivity=20.0, specific_heat=840.0),
    spin,
    NewtonIntegrator(gravity=(0, -9.81, 0), damping=0.3),
]
O.dt = 0.3 * utils.PWaveTimeStep()
period = round(table.turns_per_period * TURN / O.dt)      # DEM steps a period
# made now, so that a bad setting or output is refused before any step
heated = HeatedWall(sids, side_ids, temperature=350.0, conductivity=20.0,
                    contacts=table.contacts)
recorder = Recorder(table.out, sids, period, recorded_periods=table.recorded,
                    reference_periods=table.reference, sample_every=table.sample_every,
                    contacts=table.contacts, wall=heated,
                    attrs={"twin": table.twin}, prefix="[hexagonal]")

run_steps("settle", round(0.3 / O.dt), "[hexagonal]")
spin.angularVelocity = 2 * math.pi / TURN
run_steps("spin-up", round(TURN / O.dt), "[hexagonal]")
start_heat(sids, np.full(len(sids), 300.0), "[hexagonal]")         # t0
# a twin: the same drum moved by 1e-7 m at t1, the yardstick of chaos
recorder.run(at_t1=(lambda: perturb(sids, 1e-7, table.seed, table.twin)) if table.twin else None)
