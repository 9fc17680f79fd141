# Two touching spheres exchanging heat in YADE's ThermalEngine, nothing else.
# Units: SI (m, s, kg, K, W).  A verification case: the temperature difference
# must decay as exp(-H (1/C1 + 1/C2) t).
#
#   yade -n -x yade_scripts/two_spheres.py OUT.json [r1 r2 overlap steps dt]
import json
import sys

from yade import (O, FlowEngine, ForceResetter, FrictMat, InsertionSortCollider, InteractionLoop,
                  Bo1_Sphere_Aabb, Ig2_Sphere_Sphere_ScGeom, Ip2_FrictMat_FrictMat_FrictPhys,
                  Law2_ScGeom_FrictPhys_CundallStrack, NewtonIntegrator, PyRunner, ThermalEngine,
                  ThermalState, utils)

out = sys.argv[1]
r1, r2, overlap, steps, dt = ([float(a) for a in sys.argv[2:6]] + [1e-4])[:5] \
    if len(sys.argv) > 2 else (0.005, 0.003, 1e-5, 2000, 1e-4)
K, CP, RHO, T1, T2 = 100.0, 840.0, 2500.0, 30.0, 10.0   # W/(m K), J/(kg K), kg/m^3, K, K
mat = O.materials.append(FrictMat(young=1e7, poisson=0.3, density=RHO))
bodies = [utils.sphere((0, 0, 0), r1, material=mat),
          utils.sphere((r1 + r2 - overlap, 0, 0), r2, material=mat)]
for b in bodies:
    st = b.state
    b.state = ThermalState()
    b.state.mass, b.state.inertia, b.state.pos = st.mass, st.inertia, st.pos
    b.state.blockedDOFs = "xyzXYZ"                # the contact geometry stays fixed
ids = O.bodies.append(bodies)
O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    FlowEngine(dead=True, label="flow"),
    ThermalEngine(label="thermal", conduction=True, advection=False, fluidConduction=False,
                  thermoMech=False, solidThermoMech=False, fluidThermoMech=False,
                  boundarySet=True, flowTempBoundarySet=True, particleT0=T2, particleK=K,
                  particleCp=CP, particleDensity=0.0, tsSafetyFactor=0, ompThreads=1),
    NewtonIntegrator(gravity=(0, 0, 0)),
]
O.dt = dt
O.run(1, True)                                     # the engine's first step sets T0
O.bodies[ids[0]].state.temp, O.bodies[ids[1]].state.temp = T1, T2
hist = {"time": [], "T1": [], "T2": []}
t_start = O.time


def sample():
    hist["time"].append(O.time + O.dt - t_start)   # after this step's heat update
    hist["T1"].append(O.bodies[ids[0]].state.temp)
    hist["T2"].append(O.bodies[ids[1]].state.temp)


# a PyRunner after the heat engine (one O.run per step would cost 40 ms each)
O.engines = O.engines[:-1] + [PyRunner(iterPeriod=1, command="sample()"), O.engines[-1]]
O.run(int(steps), True)
hist.update(r1=r1, r2=r2, overlap=overlap, dt=dt, k=K,
            C1=O.bodies[ids[0]].state.mass * CP, C2=O.bodies[ids[1]].state.mass * CP,
            penetration=O.interactions[ids[0], ids[1]].geom.penetrationDepth)
with open(out, "w") as f:
    json.dump(hist, f)
