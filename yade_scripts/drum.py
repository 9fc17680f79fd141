# Rotating-drum thermal DEM that records one period of contacts.
# Units: SI (m, s, kg, K, Pa, W).
#
#   yade -n -x yade_scripts/drum.py SCENE.toml OUT.h5 [section.key=value ...]
#   yade-batch TABLE yade_scripts/drum.py   (columns: scene, out, and any
#                                            'section.key' overriding the scene)
#
# Fills the drum from a loose lattice, settles it, spins it up, sets the hot
# and cold halves, records [t0, t1] (contacts every sample_every steps with the
# conductance the heat engine uses, positions every position_every steps,
# positions and temperatures at t0 and t1), then runs the reference periods.
# With the effect wall_conduction the shell is held at wall.temperature: the
# sphere-shell exchange is added every step (YADE's heat engine conducts
# between spheres only).  YADE gets exactly the engines the scene's effects
# call for.  The recording is written crash-safely as OUT.partial.h5 and
# renamed to OUT.h5 when complete: a run that dies leaves that file with
# every complete sample and complete = false, and an earlier OUT.h5 as it was.
import contextlib
import json
import math
import operator
import os
import shutil
import signal
import sys
import time
import traceback
import types

import numpy as np
from yade import (O, FlowEngine, ForceResetter, FrictMat, InsertionSortCollider, InteractionLoop,
                  Bo1_Facet_Aabb, Bo1_Sphere_Aabb, Ig2_Facet_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom,
                  Ip2_FrictMat_FrictMat_FrictPhys, Ip2_FrictMat_FrictMat_MindlinPhys,
                  Law2_ScGeom_FrictPhys_CundallStrack, Law2_ScGeom_MindlinPhys_Mindlin, MatchMaker,
                  NewtonIntegrator, PyRunner, RotationEngine, ThermalEngine, ThermalState, Vector3, geom,
                  utils)

# under `yade -x` __file__ is YADE's own; sys.argv[0] is this script.  The
# project is importable without being installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), ".."))
from extrapolate import scene as scenes  # noqa: E402
from extrapolate.conductance import conductance, wall_conductance  # noqa: E402
from extrapolate.contacts import ContactFinder  # noqa: E402
from extrapolate.outputs import (OutputError, disk_full, partial_name, quiet_disk_full,  # noqa: E402
                                 refuse_overwrite, size_text)
from extrapolate.progress import Progress  # noqa: E402
from extrapolate.recording import RecordingWriter  # noqa: E402
from extrapolate.wall_contacts import ShellContacts  # noqa: E402

CONTACT = operator.attrgetter("id1", "id2", "geom.penetrationDepth")
FLUSH_SECONDS = 2.0      # wall-clock seconds between two writes of buffered samples
PROGRESS_SECONDS = 5.0


def arguments():
    """(scene path, output path, overrides, bed path or "") from yade-batch's
    table or argv (``bed=FILE``: the spun-up bed, saved or loaded)."""
    utils.readParamsFromTable(noTableOk=True, unknownOk=True, scene="", out="", bed="")
    from yade.params import table
    params = {k: v for k, v in vars(table).items() if not k.startswith("_")}
    path, out, bed = params.pop("scene", ""), params.pop("out", ""), params.pop("bed", "")
    overrides = {k: v for k, v in params.items() if "." in k}
    argv = sys.argv[1:]
    if not path:
        given = [a for a in argv[:2] if "=" not in a]
        path, out, argv = (given + [""])[0], (given + ["", ""])[1], argv[len(given):]
    for a in argv:
        if "=" not in a:
            sys.exit(f"bad override {a!r}: expected section.key=value")
        k, v = a.split("=", 1)
        if k == "bed":
            bed = v
        else:
            overrides[k] = scenes.parse_value(v)
    if not path or not (out or bed):
        sys.exit("usage: yade -n -x yade_scripts/drum.py SCENE.toml OUT.h5 [section.key=value ...] "
                 "[bed=BED.xml.bz2]\n   or: yade -n -x yade_scripts/drum.py SCENE.toml "
                 "bed=BED.xml.bz2 [section.key=value ...]  (make the spun-up bed only)")
    return path, out, overrides, bed


# ---------------------------------------------------------------- the scene

def contact_law(sc, pmat, wmat):
    """([Ip2 functor], [Law2 functor]) of the scene's contact law: Hertz-Mindlin
    with restitution (and rolling moments with rolling_resistance), or the
    linear elastic-frictional law (Cundall-Strack: no damping, no rolling)."""
    p, w = sc["particles"], sc["wall"]
    match = lambda a, b: MatchMaker(matches=((pmat, pmat, a), (pmat, wmat, b)))  # noqa: E731
    friction = match(math.atan(p["friction"]), math.atan(w["friction"]))
    if scenes.key_value(sc, "particles.contact_law") == "linear":
        return [Ip2_FrictMat_FrictMat_FrictPhys(frictAngle=friction)], [
            Law2_ScGeom_FrictPhys_CundallStrack()]
    rolling = "rolling_resistance" in sc["scene"]["effects"]
    ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(
        en=match(p["restitution"], w["restitution"]), es=match(p["restitution"], w["restitution"]),
        frictAngle=friction)
    if rolling:
        ip2.eta = p["rolling_friction"]
        ip2.krot = scenes.rolling_stiffness(sc)
    return [ip2], [Law2_ScGeom_MindlinPhys_Mindlin(includeMoment=rolling)]


def build(sc):
    """Bodies and engines; returns (facet ids, sphere ids)."""
    p, w, d, th = sc["particles"], sc["wall"], sc["drum"], sc["thermal"]
    effects = set(sc["scene"]["effects"])
    conduction = "conduction" in effects
    pmat = O.materials.append(FrictMat(young=p["young"], poisson=p["poisson"], density=p["density"],
                                       frictionAngle=math.atan(p["friction"]), label="particles"))
    wmat = O.materials.append(FrictMat(young=w["young"], poisson=w["poisson"], density=p["density"],
                                       frictionAngle=math.atan(w["friction"]), label="wall"))
    facets = geom.facetCylinder((0, 0, d["length"] / 2), d["radius"], d["length"],
                                segmentsNumber=d["segments"], wallMask=7, material=wmat)
    fids = O.bodies.append(facets)
    rng = np.random.default_rng(sc["scene"]["seed"])
    sites = scenes.lattice_sites(sc)[:p["count"]]
    # small random offsets break the lattice's symmetry (the fill is loose)
    sites = sites + rng.uniform(-0.02, 0.02, sites.shape) * p["radius"]
    spheres = [utils.sphere(tuple(x), p["radius"], material=pmat) for x in sites]
    if conduction:
        for b in spheres:
            st = b.state
            b.state = ThermalState()
            b.state.mass, b.state.inertia, b.state.pos = st.mass, st.inertia, st.pos
    sids = O.bodies.append(spheres)

    engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()], label="collider"),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()],
                        *contact_law(sc, pmat, wmat)),
    ]
    if conduction:
        engines += [
            # ThermalEngine dereferences a FlowEngine: a dead one, never run
            FlowEngine(dead=True, label="flow"),
            ThermalEngine(label="thermal", dead=True, conduction=True, advection=False,
                          fluidConduction=False, thermoMech=False, solidThermoMech=False,
                          fluidThermoMech=False, boundarySet=True, flowTempBoundarySet=True,
                          useKernMethod=th["conductance_law"] == "kern", useHertzMethod=False,
                          particleT0=th["cold_temperature"], particleK=p["conductivity"],
                          particleCp=p["specific_heat"], particleDensity=0.0,
                          tsSafetyFactor=0, ompThreads=1),
        ]
    if "rotation" in effects:
        engines.append(RotationEngine(ids=list(fids), rotationAxis=(0, 0, 1), rotateAroundZero=True,
                                      zeroPoint=(0, 0, 0), angularVelocity=0.0, label="spin"))
    gravity = (0, -scenes.GRAVITY, 0) if "gravity" in effects else (0, 0, 0)
    engines.append(NewtonIntegrator(gravity=gravity, damping=0.0, label="newton"))
    O.engines = engines
    O.dt = sc["time"]["dt"]
    return list(fids), list(sids)


def engine_settings():
    """What YADE was actually given, read back from the live engines: the
    engines that run, gravity, rolling resistance and the heat engine's
    effect switches."""
    out = {"engines": [type(e).__name__ for e in O.engines if not e.dead],
           "runners": [e.label for e in O.engines if type(e).__name__ == "PyRunner"]}
    for e in O.engines:
        name = type(e).__name__
        if name == "NewtonIntegrator":
            out["gravity"] = list(e.gravity)
        elif name == "InteractionLoop":
            law, ip2 = e.lawDispatcher.functors[0], e.physDispatcher.functors[0]
            out["contact_law"] = type(law).__name__
            out["rolling_moment"] = bool(getattr(law, "includeMoment", False))
            out["rolling_eta"] = float(getattr(ip2, "eta", 0.0))
        elif name == "ThermalEngine":
            out["thermal"] = {k: bool(getattr(e, k)) for k in THERMAL_SWITCHES}
            out["thermal"]["ompThreads"] = int(e.ompThreads)
        elif name == "RotationEngine":
            out["angular_velocity"] = float(e.angularVelocity)
    return out


THERMAL_SWITCHES = ("conduction", "advection", "fluidConduction", "thermoMech",
                    "solidThermoMech", "fluidThermoMech", "useKernMethod", "useHertzMethod")


# ---------------------------------------------------------------- recording

class RecorderMismatch(RuntimeError):
    """The contacts found from positions are not YADE's real interactions."""


class Recorder:
    """Samples contacts, buffers them and writes whole samples.

    The contacts come from the spheres' positions (extrapolate.contacts),
    which is what YADE's contact law keeps real; on every flush one sample is
    checked against YADE's own interactions, read one by one."""

    def __init__(self, writer, sids, radius, conductivity, law, wall=None):
        self.w, self.sids = writer, sids
        self.r, self.k, self.law = radius, conductivity, law
        self.find = ContactFinder(radius)
        self.wall = wall                         # a WallConduction, or None
        self.buf, self.wall_buf, self.times, self.count = [], [], [], 0
        self.failure = None
        self.last_flush = time.monotonic()

    def sample(self):
        """Called by a PyRunner after the InteractionLoop, before the heat
        engine, every `every` steps from t0: the contacts it sees are the
        ones the engine uses at this step."""
        found = self.find(positions(self.sids) if self.wall is None else self.wall.x)
        self.buf.append(found)
        if self.wall is not None:               # this step's, found by the wall's runner
            self.wall_buf.append(self.wall.found)
        self.times.append(O.time)
        if time.monotonic() - self.last_flush > FLUSH_SECONDS:
            self.check(*found)
            if self.wall is not None:
                self.wall.check()
            self.flush()

    def check(self, i, j, overlap):
        """Raises RecorderMismatch unless (i, j, overlap) are the real
        sphere-sphere interactions YADE holds now (overlaps to 1e-15 m)."""
        rows = np.array(list(map(CONTACT, O.interactions.all(True))), float).reshape(-1, 3)
        a = rows[:, 0].astype(np.int64) - self.sids[0]
        b = rows[:, 1].astype(np.int64) - self.sids[0]
        spheres = (a >= 0) & (b >= 0)            # facets come before the spheres
        a, b, o = np.minimum(a, b)[spheres], np.maximum(a, b)[spheres], rows[spheres, 2]
        order = np.lexsort((b, a))
        if not (np.array_equal(a[order], i) and np.array_equal(b[order], j)
                and np.allclose(o[order], overlap, rtol=0, atol=1e-15)):
            self.buf, self.wall_buf, self.times = [], [], []   # keep only checked samples
            self.failure = (f"at t = {O.time:.6f} s the {len(i)} contacts found from positions "
                            f"are not YADE's {len(a)} real sphere-sphere interactions: with "
                            "this scene's contact law, overlapping is not the same as in contact")
            raise RecorderMismatch(self.failure)

    def flush(self):
        if not self.times:
            return
        sample, i, j, overlap = stacked(self.buf, self.count)
        self.w.add_samples(np.array(self.times), sample, i, j,
                           conductance(self.r[i], self.r[j], self.k[i], self.k[j], overlap, self.law),
                           overlap, None if self.wall is None else stacked(self.wall_buf, self.count))
        self.count += len(self.times)
        self.buf, self.wall_buf, self.times = [], [], []
        self.last_flush = time.monotonic()


def stacked(samples, first):
    """One tuple of equal-length arrays per sample, numbered from `first`,
    as rows: (sample index, *the arrays concatenated)."""
    counts = [len(s[0]) for s in samples]
    return (np.repeat(np.arange(first, first + len(samples)), counts),
            *(np.concatenate(c) for c in zip(*samples)))


class WallConduction:
    """The heated shell: every step, each sphere touching a shell facet
    exchanges heat with the wall held at T_w (infinite heat capacity),
    with the scene's law against a body of infinite radius; the end caps
    stay adiabatic.  In the same explicit step as YADE's heat engine: the
    flux is computed from this step's temperatures before the engine runs
    (``flux``, after the InteractionLoop) and added after it (``apply``), so
    that T(n+1) = T(n) + dt (sphere fluxes + wall fluxes)(T(n)) / C, the
    replay's dem scheme with the wall's rows.  The contacts come from the
    positions and the shell's rotation (extrapolate.wall_contacts), checked
    against YADE's real sphere-facet interactions by the recorder."""

    def __init__(self, sc, sids):
        p, w = sc["particles"], sc["wall"]
        self.sids, self.Tw, self.kw = sids, w["temperature"], w["conductivity"]
        self.r, self.k = np.full(len(sids), p["radius"]), np.full(len(sids), p["conductivity"])
        self.states = [O.bodies[i].state for i in sids]     # read and written every step
        self.C = np.array([st.mass for st in self.states]) * p["specific_heat"]
        shell = []
        for b in O.bodies:
            if type(b.shape).__name__ == "Facet":
                v = np.array([b.state.pos + b.state.ori * u for u in b.shape.vertices])
                if np.ptp(v[:, 2]) > 1e-9:        # spans the length: the shell, not a cap
                    shell.append((b.id, v))
        self.ref = O.bodies[shell[0][0]]
        self.ori0 = self.ref.state.ori            # the shell's frame: as it is now
        self.find = ShellContacts(np.array([v for _, v in shell]), self.r)
        # facet body id of each of the finder's facets (numbered by angle)
        angle = [math.atan2(*v.mean(axis=0)[[1, 0]]) for _, v in shell]
        self.facet_id = np.array([shell[k][0] for k in np.argsort(angle)])
        self.heat = 0.0                           # J, through the wall since t0
        self.q = None

    def rotation(self):
        """(3, 3): the shell's rotation since this object was made."""
        m = (self.ref.state.ori * self.ori0.conjugate()).toRotationMatrix()
        return np.array([[m[r, c] for c in range(3)] for r in range(3)])

    def flux(self):
        """After the InteractionLoop, before the heat engine: this step's
        wall contacts and the heat each sphere gets over dt, J."""
        self.x = positions(self.sids)            # this step's, for the recorder too
        i, facet, overlap = self.find(self.x, self.rotation())
        self.contacts = (i, facet, overlap)
        h = wall_conductance(self.r[i], self.k[i], self.kw, overlap)
        # one row per sphere: parallel contacts with the same wall add up
        rows, at = np.unique(i, return_index=True)
        H = np.add.reduceat(h, at) if len(i) else np.zeros(0)
        self.found = (rows, H, np.maximum.reduceat(overlap, at) if len(i) else np.zeros(0))
        states = self.states
        T = np.array([states[k].temp for k in rows.tolist()])
        q = O.dt * H * (self.Tw - T)
        self.q = (rows.tolist(), (q / self.C[rows]).tolist(), float(q.sum()))

    def apply(self):
        """After the heat engine: the wall's heat added."""
        rows, dT, heat = self.q
        states = self.states
        for k, d in zip(rows, dT):
            states[k].temp += d
        self.heat += heat

    def check(self):
        """Raises RecorderMismatch unless this step's wall contacts are YADE's
        real sphere-facet interactions with the shell (overlaps to 1e-12 m)."""
        i, facet, overlap = self.contacts
        shell = set(self.facet_id.tolist())
        got = sorted((I.id2 - self.sids[0], I.id1, I.geom.penetrationDepth) if I.id1 in shell
                     else (I.id1 - self.sids[0], I.id2, I.geom.penetrationDepth)
                     for I in O.interactions.all(True) if I.id1 in shell or I.id2 in shell)
        ours = sorted(zip(i.tolist(), self.facet_id[facet].tolist(), overlap.tolist()))
        if [g[:2] for g in got] != [o[:2] for o in ours] or not np.allclose(
                [g[2] for g in got], [o[2] for o in ours], rtol=0, atol=1e-12):
            raise RecorderMismatch(f"at t = {O.time:.6f} s the {len(ours)} wall contacts found "
                                   f"from positions are not YADE's {len(got)} real sphere-facet "
                                   "interactions with the shell")


def wall_flux():
    LIVE.wall.flux()


def wall_apply():
    LIVE.wall.apply()


def positions(sids):
    """(N, 3) m, the spheres' centres, from YADE's bulk getter (all bodies in
    id order; the spheres' ids are consecutive)."""
    x = np.array([utils.coordsAndDisplacements(axis)[0] for axis in range(3)]).T
    if len(x) != len(O.bodies):
        raise RuntimeError("coordsAndDisplacements skipped bodies: positions would be misread")
    return x[sids[0]:sids[-1] + 1]


class BlewUp(RuntimeError):
    """Particles left the drum: the DEM went unstable."""


def inside(x, sc):
    """x (N, 3), m, unchanged if every particle is inside the drum; raises BlewUp."""
    out = scenes.outside_drum(x, sc)
    if out.any():
        raise BlewUp(f"{out.sum()} particles left the drum at t = {O.time:.4f} s: the DEM is "
                     "unstable (reduce time.dt)")
    return x


def perturb(sids, size, seed, twin=0):
    """Move every sphere by a random vector of length `size` (m): a twin run
    that differs from the original only by this, the yardstick of chaos.
    twin: which of independent vectors (0 is the first twin's, as before)."""
    rng = np.random.default_rng([seed, 1] + ([twin] if twin else []))
    u = rng.normal(size=(len(sids), 3))
    u *= size / np.linalg.norm(u, axis=1)[:, None]
    for i, d in zip(sids, u):
        O.bodies[i].state.pos = O.bodies[i].state.pos + Vector3(*d)


def temperatures(sids):
    return np.array([O.bodies[i].state.temp for i in sids])


# ---------------------------------------------------------------- running
#
# PyRunner commands run in this script's namespace (__main__), as in YADE's
# examples: they call the module-level functions below, which act on the
# run's live objects in LIVE.

LIVE = types.SimpleNamespace(bar=None, start=0, recorder=None, writer=None, sids=None, wall=None,
                             disk_full=None)


def show_progress():
    LIVE.bar.update(O.iter - LIVE.start)


def writing(fn):
    """A PyRunner command that writes to the recording: a full disk pauses
    the DEM and is raised by run_phase, instead of YADE's traceback."""
    def command():
        try:
            fn()
        except (OSError, RuntimeError) as e:
            if not disk_full(e):
                raise
            LIVE.disk_full = e
            O.pause()
    return command


@writing
def sample_contacts():
    LIVE.recorder.sample()


@writing
def record_position():
    LIVE.writer.add_position(O.time, positions(LIVE.sids))


def run_phase(phase, steps):
    """Run `steps` DEM steps, with a progress line every PROGRESS_SECONDS."""
    print(f"[drum] {phase}: {steps} steps of {O.dt:g} s", flush=True)
    LIVE.bar, LIVE.start = Progress(max(1, steps), f"[drum] {phase}:", every=0,
                                    lines=True, clock=lambda: f"t = {O.time:.4f} s"), O.iter
    if steps > 0:
        O.run(steps, True)
    if LIVE.disk_full is not None:
        raise LIVE.disk_full


def load_scene(path, out, overrides, bed=""):
    """The validated scene; exits with status 2 and one line if it is bad
    (or if the output or the bed file is the scene file, or each other, or
    if YADE runs on several threads a scene with the heat engine)."""
    written = [out, partial_name(out)] if out else []
    try:
        refuse_overwrite([path], written + ([bed] if bed else []))
        if bed:
            refuse_overwrite([bed], written)
        sc = scenes.load(path, overrides)
    except (scenes.SceneError, OutputError) as e:
        print(f"[drum] error: {e}", file=sys.stderr, flush=True)
        sys.exit(2)
    if O.numThreads > 1 and "conduction" in sc["scene"]["effects"]:
        # ThermalEngine's loops follow -jN and add to the bodies' heat
        # fluxes without synchronisation, whatever ompThreads says (the tiny
        # drum with -j2: sum C T off by 4.8e-6 at t1; exact on one thread)
        print(f"[drum] error: yade runs on {O.numThreads} threads (-j{O.numThreads}), and its heat "
              "engine does not conserve energy on more than one: run without -j",
              file=sys.stderr, flush=True)
        sys.exit(2)
    return sc


#: time keys that change nothing before t0: runs that differ only by these
#: share a saved bed
AFTER_T0 = ("tau", "recorded_periods", "reference_periods", "sample_every", "position_every",
            "perturbation", "perturb_at", "twin")


#: what else acts from t0 only: the initial temperatures and the heated shell
FROM_T0 = {"thermal": ("initial",), "wall": ("temperature", "conductivity")}


def bed_key(sc):
    """What fixes the spun-up bed: the scene but its derived values, AFTER_T0
    and FROM_T0 (and the effect wall_conduction, which starts at t0)."""
    s = {k: v for k, v in sc.items() if k not in ("derived", "time")}
    s["time"] = {k: v for k, v in sc["time"].items() if k not in AFTER_T0}
    for section, keys in FROM_T0.items():
        s[section] = {k: v for k, v in s[section].items() if k not in keys}
    s["scene"] = dict(s["scene"], effects=[e for e in s["scene"]["effects"]
                                           if e != "wall_conduction"])
    return json.dumps(s, sort_keys=True)


def spun_up(sc, bed=""):
    """The filled, settled and spun-up bed; returns (sphere ids, loaded,
    wall-clock seconds it took to make, in this run or the one that saved it).

    bed: a file of it.  If it exists it is loaded (and must have been made
    from a scene with the same bed_key); else the bed is made, saved there
    (under a temporary name, then renamed) and loaded back, so that every
    run of the scene, the one that made it included, goes on from the same
    state (a loaded bed is reproducible to the bit, but is not the state
    the run held in memory: 3.5e-4 m apart after 3,000 tiny-drum steps)."""
    if bed and os.path.exists(bed):
        O.load(bed)
        try:
            key = O.tags["bed_key"]
        except KeyError:                      # a scene file saved otherwise
            key = None
        if key != bed_key(sc):
            print(f"[drum] error: {bed} holds the bed of another scene (delete it to make this "
                  "scene's)", file=sys.stderr, flush=True)
            sys.exit(2)
        return json.loads(O.tags["sphere_ids"]), True, float(O.tags["bed_seconds"])
    start = time.monotonic()
    der = sc["derived"]
    effects = set(sc["scene"]["effects"])
    _, sids = build(sc)
    O.engines = O.engines + [PyRunner(realPeriod=PROGRESS_SECONDS, command="show_progress()",
                                      label="progress_runner")]
    run_phase("settle", der["settle_steps"])
    if "rotation" in effects:
        O.engines[[e.label for e in O.engines].index("spin")].angularVelocity = der["angular_velocity"]
    run_phase("spin-up", der["spin_up_steps"] - (1 if "conduction" in effects else 0))
    seconds = time.monotonic() - start
    if bed:
        O.tags["bed_key"], O.tags["sphere_ids"] = bed_key(sc), json.dumps(sids)
        O.tags["bed_seconds"] = repr(seconds)
        tmp = os.path.join(os.path.dirname(os.path.abspath(bed)),
                           f".{os.getpid()}.{os.path.basename(bed)}")
        O.save(tmp)
        os.replace(tmp, bed)
        O.load(bed)
    return sids, False, seconds


def until_t0(sc, sids):
    """From the spun-up bed: set the hot and cold halves (and perturb a
    twin): the state at t0.  Returns T(t0), K: the halves, given to the heat
    engine with conduction, and recorded without it (for extrapolations
    that conduct what the DEM did not)."""
    tm, th = sc["time"], sc["thermal"]
    conduction = "conduction" in sc["scene"]["effects"]
    if conduction:
        # the engine sets particleT0, K and Cp on its first step: take that
        # step now, then set the hot and cold halves
        [e for e in O.engines if e.label == "thermal"][0].dead = False
        run_phase("heat engine's first step", 1)
    # hot: the half of the particles on the left (smaller x), cold: the rest
    # (or the whole bed cold: thermal.initial = "uniform")
    if th["initial"] == "uniform":
        T0 = np.full(len(sids), th["cold_temperature"])
    else:
        x = positions(sids)[:, 0]
        T0 = np.where(x < np.median(x), th["hot_temperature"], th["cold_temperature"])
    if conduction:
        for i, t in zip(sids, T0):
            O.bodies[i].state.temp = float(t)
    if "wall_conduction" in sc["scene"]["effects"]:
        LIVE.wall = WallConduction(sc, sids)
        engines = list(O.engines)
        names = [e.label for e in engines]
        engines.insert(names.index("thermal") + 1, PyRunner(
            iterPeriod=1, initRun=True, command="wall_apply()", label="wall_apply"))
        engines.insert([type(e).__name__ for e in engines].index("InteractionLoop") + 1, PyRunner(
            iterPeriod=1, initRun=True, command="wall_flux()", label="wall_flux"))
        O.engines = engines
    if tm["perturbation"] > 0 and tm["perturb_at"] == "t0":
        perturb(sids, tm["perturbation"], sc["scene"]["seed"], tm["twin"])
    return temperatures(sids) if conduction else T0


def open_recording(out, path, sc, sids, T0, seconds_until_t0, bed="", loaded=False,
                   seconds_bed=0.0):
    """The recording's writer, with everything known at t0.  Without
    conduction the contacts are recorded all the same (no heat engine:
    their conductances are the scene's law's), with no temperatures after t0."""
    der, tm, p = sc["derived"], sc["time"], sc["particles"]
    conduction = "conduction" in sc["scene"]["effects"]
    n = len(sids)
    try:
        x0 = inside(positions(sids), sc)
    except BlewUp as e:
        print(f"[drum] error: {e}", file=sys.stderr, flush=True)
        sys.exit(1)
    mass = np.array([O.bodies[i].state.mass for i in sids])
    particles = {"radius": np.full(n, p["radius"]), "mass": mass,
                 "body_id": np.array(sids), "material": np.zeros(n, np.int32),
                 "heat_capacity": mass * p["specific_heat"],
                 "conductivity": np.full(n, p["conductivity"])}
    attrs = {"dt": O.dt, "t0": O.time, "t1": O.time + der["record_steps"] * O.dt,
             "recorded_periods": tm["recorded_periods"],
             "sample_every": tm["sample_every"],
             "scene": scenes.to_json(sc), "scene_file": os.path.abspath(path),
             "tau_rotations": tm["tau"], "perturbation": tm["perturbation"],
             "perturb_at": tm["perturb_at"], "twin": tm["twin"],
             "seconds_until_t0": seconds_until_t0,
             "bed": os.path.abspath(bed) if bed else "", "bed_loaded": loaded,
             "seconds_bed": seconds_bed, "threads": O.numThreads,
             **({"wall_temperature": sc["wall"]["temperature"],
                 "wall_conductivity": sc["wall"]["conductivity"]} if LIVE.wall else {}),
             "engines": json.dumps(engine_settings())}
    return RecordingWriter(out, particles, attrs, x0, T0, reference=tm["reference_periods"] > 0,
                           dem_temperatures=conduction, wall=LIVE.wall is not None)


def record(sc, sids, writer, timing):
    """[t0, t1]: contacts every sample_every steps and positions every
    position_every steps, over R = time.recorded_periods
    periods, the state at each inner boundary t0 + r tau, then at t1.
    Returns (x1, T1): positions (m) and temperatures (K, None without
    conduction) at t1."""
    der, tm = sc["derived"], sc["time"]
    conduction = writer.dem_temperatures
    engines = list(O.engines)
    # after the InteractionLoop (and after the wall's flux: its contacts of this step)
    names = [e.label or type(e).__name__ for e in engines]
    at = names.index("wall_flux" if "wall_flux" in names else "InteractionLoop") + 1
    p = sc["particles"]
    recorder = LIVE.recorder = Recorder(writer, sids, np.full(len(sids), p["radius"]),
                                        np.full(len(sids), p["conductivity"]),
                                        sc["thermal"]["conductance_law"], LIVE.wall)
    engines.insert(at, PyRunner(iterPeriod=tm["sample_every"], initRun=True,
                                command="sample_contacts()", label="recorder_runner"))
    O.engines = engines + [PyRunner(iterPeriod=tm["position_every"], initRun=True,
                                    command="record_position()", label="positions_runner")]
    wall = time.monotonic()
    R = tm["recorded_periods"]
    for r in range(1, R + 1):
        run_phase("record [t0, t1]" if R == 1 else f"record period {r}/{R}", der["tau_steps"])
        if r < R:
            writer.add_boundary(O.time, *snapshot(sc, sids, conduction))
    timing["seconds_record"] = time.monotonic() - wall
    if LIVE.wall is not None:
        timing["dem_wall_heat"] = LIVE.wall.heat     # J, through the shell over [t0, t1]
    O.engines = [e for e in O.engines if e.label not in ("recorder_runner", "positions_runner")]
    recorder.flush()
    x1, T1 = snapshot(sc, sids, conduction)
    writer.set_t1(x1, T1)
    return x1, T1


def reference_periods(sc, sids, writer, timing, x1, T1):
    """The full DEM's reference periods after t1, a snapshot at each end."""
    der, tm = sc["derived"], sc["time"]
    if tm["reference_periods"]:
        writer.add_reference(O.time, x1, T1)
    for k in range(1, tm["reference_periods"] + 1):
        wall = time.monotonic()
        run_phase(f"reference period {k}/{tm['reference_periods']}", der["tau_steps"])
        timing.setdefault("seconds_reference_periods", []).append(time.monotonic() - wall)
        writer.add_reference(O.time, *snapshot(sc, sids, writer.dem_temperatures))


def snapshot(sc, sids, conduction):
    """Positions (checked inside the drum) and temperatures now."""
    return inside(positions(sids), sc), temperatures(sids) if conduction else None


def report_stop(e, partial, out):
    """One line for a run stopped by Ctrl-C, SIGTERM, an unstable DEM or an
    error in a PyRunner (YADE's "PyRunner error."; ours are named by the
    recorder), with the traceback of an error that is not ours."""
    recorder = LIVE.recorder
    why = recorder.failure if recorder is not None and recorder.failure else e
    if isinstance(e, RuntimeError) and not isinstance(e, BlewUp) and why is e:
        traceback.print_exc()                # not one of ours: show where
    print(f"[drum] stopped ({why}): {partial} keeps every complete sample, complete = "
          f"false; {out} is as it was", file=sys.stderr, flush=True)


def stop_on_full_disk(partial, out, sc, t0, base):
    """The disk filled: the partial recording (unreadable where its last
    writes failed) is removed to give the space back, one line says what
    it needs, and the run ends with status 2, by os._exit: the HDF5 library
    still holds the failed file and crashes freeing it."""
    written = os.path.getsize(partial) if os.path.exists(partial) else 0
    done = min(1.0, (O.time - t0) / (sc["derived"]["record_steps"] * sc["time"]["dt"]))
    # at this pace from the file's size at t0 (`base`, bytes), with [t0, t1] whole
    needs = (f"needs about {size_text(base + (written - base) / done)} for [t0, t1]"
             if done >= 0.05 else "needs more for [t0, t1]")
    with contextlib.suppress(OSError):
        os.remove(partial)
    folder = os.path.dirname(os.path.abspath(out))
    # the removed file's space comes back when this process ends
    free = shutil.disk_usage(folder).free + written
    print(f"[drum] error: {out}: the disk is full (No space left on device) at t = "
          f"{O.time:.4f} s: the recording had reached {size_text(written)} and {needs} "
          f"(positions and temperatures of the reference periods on top); {folder} has "
          f"{size_text(free)} free; {partial} removed, {out} is as it was: free some space "
          "or write elsewhere", file=sys.stderr, flush=True)
    sys.stdout.flush()
    os._exit(2)


def stop_on_sigterm(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")


def main():
    path, out, overrides, bed = arguments()
    sc = load_scene(path, out, overrides, bed)
    wall_start = time.monotonic()
    sids, loaded, seconds_bed = spun_up(sc, bed)
    if not out:
        print(f"[drum] the spun-up bed is {bed} ({'loaded, made before' if loaded else 'made'}, "
              f"{seconds_bed:.1f} s to make)", flush=True)
        return
    LIVE.sids = sids
    T0 = until_t0(sc, sids)
    t0 = O.time
    partial = partial_name(out)                  # renamed to `out` when complete
    writer = LIVE.writer = open_recording(partial, path, sc, sids, T0,
                                          time.monotonic() - wall_start, bed, loaded, seconds_bed)
    base = os.path.getsize(partial)
    ok, timing, full = False, {}, []
    signal.signal(signal.SIGTERM, stop_on_sigterm)
    try:
        x1, T1 = record(sc, sids, writer, timing)
        tm = sc["time"]
        if tm["perturbation"] > 0 and tm["perturb_at"] == "t1":
            # the reference periods start from t1 moved: where the extrapolation starts
            perturb(sids, tm["perturbation"], sc["scene"]["seed"], tm["twin"])
            x1 = inside(positions(sids), sc)
        reference_periods(sc, sids, writer, timing, x1, T1)
        ok = True
    except (KeyboardInterrupt, OSError, RuntimeError) as e:
        if disk_full(e):
            full.append(e)
        elif isinstance(e, OSError):
            raise
        else:
            report_stop(e, partial, out)
    finally:
        if LIVE.recorder is not None and not ok and not full:
            try:
                LIVE.recorder.flush()
            except Exception:
                pass
        try:
            writer.close(complete=ok, **{k: np.asarray(v) for k, v in timing.items()})
        except (OSError, RuntimeError) as e:
            if not disk_full(e):
                raise
            full.append(e)
    if full:
        stop_on_full_disk(partial, out, sc, t0, base)
    if not ok:
        print(f"[drum] wrote {partial} (INCOMPLETE)", flush=True)
        sys.exit(1)
    os.replace(partial, out)
    print(f"[drum] wrote {out} (complete)", flush=True)


if __name__ == "__main__":
    with quiet_disk_full():
        main()
