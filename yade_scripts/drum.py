# Rotating-drum thermal DEM that records R periods of contacts.
# Units: SI (m, s, kg, K, Pa, W).
#
#   yade -n -x yade_scripts/drum.py SCENE.toml OUT.h5 [section.key=value ...]
#        [bed=BED.xml.bz2] [save_t1=T1.xml.bz2]
#   yade -n -x yade_scripts/drum.py SCENE.toml TWIN.h5 from_t1=T1.xml.bz2 \
#        time.perturbation=1e-7 time.perturb_at='"t1"' time.twin=K
#        (a twin from the state at t1 that save_t1 saved: its reference periods only)
#   yade -n -x yade_scripts/drum.py SCENE.toml REPLICATE.h5 bed=BED.xml.bz2 \
#        time.perturbation=1e-7 time.perturb_at='"bed"' time.twin=K time.decorrelate=3
#        (a replicate: the shared bed moved, 3 periods run before its own t0;
#        `extrapolate replicates` launches K of them side by side)
#   yade -n -x yade_scripts/drum.py SCENE.toml bed=BED.xml.bz2  (the spun-up bed only)
#   yade-batch TABLE yade_scripts/drum.py   (columns: scene, out, bed, save_t1,
#                                            from_t1 and any 'section.key')
#
# The scene script of the toolkit's TOML scenes, over its YADE library
# (extrapolate.dem, which a user's own script uses the same way): fills the
# drum from a loose lattice, settles it, spins it up, sets the hot and cold
# halves, records [t0, t1] and the reference periods (extrapolate.dem.Recorder:
# OUT.partial.h5, renamed OUT.h5 when complete).  With the effect
# wall_conduction the shell is held at wall.temperature
# (extrapolate.dem.HeatedWall).  YADE gets exactly the engines the scene's
# effects call for.
import math
import os
import sys
import time

import numpy as np
from yade import (O, FrictMat, ForceResetter, InsertionSortCollider, InteractionLoop,
                  Bo1_Facet_Aabb, Bo1_Sphere_Aabb, Ig2_Facet_Sphere_ScGeom, Ig2_Sphere_Sphere_ScGeom,
                  Ip2_FrictMat_FrictMat_FrictPhys, Ip2_FrictMat_FrictMat_MindlinPhys,
                  Law2_ScGeom_FrictPhys_CundallStrack, Law2_ScGeom_MindlinPhys_Mindlin, MatchMaker,
                  NewtonIntegrator, RotationEngine, geom, utils)

# under `yade -x` __file__ is YADE's own; sys.argv[0] is this script.  The
# project is importable without being installed.
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])), ".."))
from extrapolate.dem import (HeatedWall, Recorder, heat_engines, load_bed,  # noqa: E402
                             perturb, positions, run_steps, save_bed, start_heat, temperatures,
                             thermal_state)
from extrapolate.dem import bed_geometry, scene_schema, stability  # noqa: E402
from extrapolate.dem import scene as scenes  # noqa: E402
from extrapolate.dem.engines import threads_refused  # noqa: E402
from extrapolate.errors import OutputError, Unstable  # noqa: E402
from extrapolate.dem.walls import shell_facets  # noqa: E402
from extrapolate.files.outputs import (distinct, partial_name, quiet_disk_full,  # noqa: E402
                                       refuse_overwrite)

LOG = "[drum]"


def fail(why, status=2):
    """One line on stderr (under mpiexec rank 0's: all ranks refuse alike), then exit `status`."""
    if os.environ.get("OMPI_COMM_WORLD_RANK", "0") == "0":
        print(f"[drum] error: {why}", file=sys.stderr, flush=True)
    sys.exit(status)


#: file arguments besides the scene and the output: the spun-up bed (saved
#: or loaded), the state at t1 to save, and the state at t1 a twin starts from
FILES = ("bed", "save_t1", "from_t1")


def arguments(usage=None):
    """(scene path, output path, overrides, {file argument: path or ""})
    from yade-batch's table or argv (``bed=FILE``, ``save_t1=FILE``,
    ``from_t1=FILE``); `usage` is printed without them (None: drum.py's)."""
    utils.readParamsFromTable(noTableOk=True, unknownOk=True, scene="", out="",
                              **dict.fromkeys(FILES, ""))
    from yade.params import table
    params = {k: v for k, v in vars(table).items() if not k.startswith("_")}
    path, out = params.pop("scene", ""), params.pop("out", "")
    files = {k: params.pop(k, "") for k in FILES}
    overrides = {k: v for k, v in params.items() if "." in k}
    argv = sys.argv[1:]
    if not path:
        given = [a for a in argv[:2] if "=" not in a]
        path, out, argv = (given + [""])[0], (given + ["", ""])[1], argv[len(given):]
    for a in argv:
        if "=" not in a:
            fail(f"bad override {a!r}: expected section.key=value")
        k, v = a.split("=", 1)
        if k in FILES:
            if not v:          # an empty shell variable: not the run asked for
                fail(f"{k}= is empty: give its file, or leave {k}= out")
            files[k] = v
        else:
            overrides[k] = scenes.parse_value(v)
    if not path or not (out or files["bed"]):
        print(usage or "usage: yade -n -x yade_scripts/drum.py SCENE.toml OUT.h5 "
              "[section.key=value ...] [bed=BED.xml.bz2] [save_t1=T1.xml.bz2] "
              "[from_t1=T1.xml.bz2] (see the script's first lines)", file=sys.stderr)
        sys.exit(2)
    return path, out, overrides, files


# ---------------------------------------------------------------- the scene

def contact_law(sc, pmat, wmat):
    """([Ip2 functor], [Law2 functor]) of the scene's contact law: Hertz-Mindlin
    with restitution (and rolling moments with rolling_resistance), or the
    linear elastic-frictional law (Cundall-Strack: no damping, no rolling)."""
    p, w = sc["particles"], sc["wall"]
    match = lambda a, b: MatchMaker(matches=((pmat, pmat, a), (pmat, wmat, b)))  # noqa: E731
    friction = match(math.atan(p["friction"]), math.atan(w["friction"]))
    if scene_schema.key_value(sc, "particles.contact_law") == "linear":
        return [Ip2_FrictMat_FrictMat_FrictPhys(frictAngle=friction)], [
            Law2_ScGeom_FrictPhys_CundallStrack()]
    rolling = "rolling_resistance" in sc["scene"]["effects"]
    ip2 = Ip2_FrictMat_FrictMat_MindlinPhys(
        en=match(p["restitution"], w["restitution"]), es=match(p["restitution"], w["restitution"]),
        frictAngle=friction)
    if rolling:
        ip2.eta = p["rolling_friction"]
        ip2.krot = stability.rolling_stiffness(sc)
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
    # lifters: plates of two facets each, turning with the shell
    for a, b, c, e in bed_geometry.lifter_plates(sc):
        facets += [utils.facet([tuple(a), tuple(b), tuple(c)], material=wmat),
                   utils.facet([tuple(a), tuple(c), tuple(e)], material=wmat)]
    fids = O.bodies.append(facets)
    sites, radii = bed_geometry.fill(sc, np.random.default_rng(sc["scene"]["seed"]))
    spheres = [utils.sphere(tuple(x), r, material=pmat) for x, r in zip(sites, radii.tolist())]
    sids = O.bodies.append([thermal_state(b) for b in spheres] if conduction else spheres)
    engines = [
        ForceResetter(),
        InsertionSortCollider([Bo1_Sphere_Aabb(), Bo1_Facet_Aabb()], label="collider"),
        InteractionLoop([Ig2_Sphere_Sphere_ScGeom(), Ig2_Facet_Sphere_ScGeom()],
                        *contact_law(sc, pmat, wmat)),
    ]
    if conduction:
        engines += heat_engines(th["cold_temperature"], p["conductivity"], p["specific_heat"],
                                th["conductance_law"])
    if "rotation" in effects:
        engines.append(RotationEngine(ids=list(fids), rotationAxis=(0, 0, 1), rotateAroundZero=True,
                                      zeroPoint=(0, 0, 0), angularVelocity=0.0, label="spin"))
    gravity = (0, -scenes.GRAVITY, 0) if "gravity" in effects else (0, 0, 0)
    engines.append(NewtonIntegrator(gravity=gravity, damping=0.0, label="newton"))
    O.engines = engines
    O.dt = sc["time"]["dt"]
    return list(fids), list(sids)


def load_scene(path, out, overrides, files):
    """The validated scene; exits with status 2 and one line if it is bad
    (or if an output is an input, or if YADE runs on several threads a
    scene with the heat engine, or if a twin from t1 is not perturbed at t1)."""
    written = [out, partial_name(out)] if out else []
    try:
        refuse_overwrite([path], written + [f for k, f in files.items() if f and k != "from_t1"])
        distinct({"the output": out, "its partial file": out and partial_name(out),
                  **{f"{k}=": v for k, v in files.items()}})
        refuse_overwrite([f for f in (files["bed"], files["from_t1"]) if f],
                         written + ([files["save_t1"]] if files["save_t1"] else []))
        sc = scenes.load(path, overrides)
    except (scenes.SceneError, OutputError) as e:
        fail(e)
    tm = sc["time"]
    why = threads_refused("conduction" in sc["scene"]["effects"])
    if files["from_t1"] and not (tm["perturbation"] > 0 and tm["perturb_at"] == "t1"):
        why = ("from_t1 starts a twin from the state at t1: give time.perturbation > 0 and "
               "time.perturb_at = \"t1\"")
    if files["from_t1"] and (files["save_t1"] or files["bed"]):
        why = "from_t1 (a twin from the state at t1) takes no bed= and no save_t1="
    if why:
        fail(why)
    return sc


def spun_up(sc, bed=""):
    """The filled, settled and spun-up bed; returns (sphere ids, loaded,
    wall-clock seconds it took to make, in this run or the one that saved it).

    bed: a file of it (extrapolate.dem.save_bed).  If it exists it is loaded
    (and must have been made from a scene with the same scenes.bed_key); else the
    bed is made, saved there and loaded back, so that every run of the scene,
    the one that made it included, goes on from the same state."""
    if bed and os.path.exists(bed):
        try:
            sids, seconds = load_bed(bed, scenes.bed_key(sc))
        except ValueError as e:          # another scene's bed, or no bed file
            fail(e)
        return sids, True, seconds
    start = time.monotonic()
    der = sc["derived"]
    effects = set(sc["scene"]["effects"])
    _, sids = build(sc)
    run_steps("settle", der["settle_steps"], LOG)
    if "rotation" in effects:
        O.engines[[e.label for e in O.engines].index("spin")].angularVelocity = der["angular_velocity"]
    run_steps("spin-up", der["spin_up_steps"] - (1 if "conduction" in effects else 0), LOG)
    seconds = time.monotonic() - start
    if bed:
        save_bed(bed, scenes.bed_key(sc), sids, seconds)
    return sids, False, seconds


def decorrelate(sc, sids):
    """A replicate: the spun-up bed moved by time.perturbation (its vector
    time.twin), then time.decorrelate periods of tau run before t0, so that
    its recorded periods are not those of the other replicates of the bed."""
    tm = sc["time"]
    perturb(sids, tm["perturbation"], sc["scene"]["seed"], tm["twin"])
    run_steps("decorrelate", tm["decorrelate"] * sc["derived"]["tau_steps"], LOG)


def until_t0(sc, sids):
    """From the spun-up bed: set the hot and cold halves (and perturb a
    twin), heat the shell: the state at t0.  Returns (T(t0) K, the heated
    wall or None): the halves, given to the heat engine with conduction, and
    recorded without it (for extrapolations that conduct what the DEM did not)."""
    tm = sc["time"]
    effects = sc["scene"]["effects"]
    if "conduction" in effects:
        # the engine sets particleT0, K and Cp on its first step: the halves after it
        start_heat(sids, lambda x: bed_geometry.initial_temperatures(sc, x), LOG)
        T0 = temperatures(sids)
    else:
        T0 = bed_geometry.initial_temperatures(sc, positions(sids))
    wall = None
    if "wall_conduction" in effects:
        # the shell's exchange at the recorder's pace: once every sample_every steps;
        # lifters held at the wall temperature, or adiabatic
        lifters = lifter_facets(sc)
        heated = scene_schema.key_value(sc, "drum.lifter_thermal") == "wall"
        wall = HeatedWall(sids, [f for f in shell_facets() if heated or f not in lifters],
                          sc["wall"]["temperature"], sc["wall"]["conductivity"],
                          # contacts from positions know the shell only
                          contacts="interactions" if lifters and heated else "positions",
                          every=tm["sample_every"]).attach()
    if tm["perturbation"] > 0 and tm["perturb_at"] == "t0":
        perturb(sids, tm["perturbation"], sc["scene"]["seed"], tm["twin"])
    return T0, wall


def lifter_facets(sc):
    """Body ids of the lifters' facets: those along the drum's length (as
    the shell's) with a corner inside the shell."""
    shell = sc["drum"]["radius"] * math.cos(math.pi / sc["drum"]["segments"])
    def radius(b, u):
        v = b.state.pos + b.state.ori * u
        return math.hypot(v[0], v[1])
    return {f for f in shell_facets()
            if min(radius(O.bodies[f], u) for u in O.bodies[f].shape.vertices) < 0.99 * shell}


def inside(x, sc):
    """x (N, 3), m, unchanged if every particle is inside the drum; raises Unstable."""
    out = bed_geometry.outside_drum(x, sc)
    if out.any():
        raise Unstable(f"{out.sum()} particles left the drum at t = {O.time:.4f} s: the DEM is "
                       "unstable (reduce time.dt)")
    return x


def main():
    path, out, overrides, files = arguments()
    sc = load_scene(path, out, overrides, files)
    tm, p = sc["time"], sc["particles"]
    twin = lambda ids: perturb(ids, tm["perturbation"], sc["scene"]["seed"], tm["twin"])  # noqa: E731
    attrs = {"scene": scenes.to_json(sc), "scene_file": os.path.abspath(path),
             "tau_rotations": tm["tau"], "perturbation": tm["perturbation"],
             "perturb_at": tm["perturb_at"], "twin": tm["twin"],
             **({"decorrelate": tm["decorrelate"]} if "decorrelate" in tm else {})}
    if files["from_t1"]:
        # a twin that costs its reference periods only, perturbed at t1
        state = files["from_t1"]
        try:
            Recorder.twin(state, out, tm["reference_periods"], twin,
                          attrs={**attrs, "from_t1": os.path.abspath(state)},
                          check=lambda x: inside(x, sc), prefix=LOG,
                          same_scene=lambda recorded: scenes.twin_refused(sc, recorded))
        except ValueError as e:
            fail(e)
        return
    wall_start = time.monotonic()
    sids, loaded, seconds_bed = spun_up(sc, bed := files["bed"])
    if not out:
        print(f"[drum] the spun-up bed is {bed} ({'loaded, made before' if loaded else 'made'}, "
              f"{seconds_bed:.1f} s to make)", flush=True)
        return
    if tm["perturb_at"] == "bed":
        decorrelate(sc, sids)
    T0, wall = until_t0(sc, sids)
    attrs.update({"seconds_until_t0": time.monotonic() - wall_start,
                  "bed": os.path.abspath(bed) if bed else "", "bed_loaded": loaded,
                  "seconds_bed": seconds_bed})
    recorder = Recorder(out, sids, sc["derived"]["tau_steps"], tm["recorded_periods"],
                        tm["reference_periods"], tm["sample_every"], tm["position_every"],
                        law=sc["thermal"]["conductance_law"], wall=wall,
                        conductivity=p["conductivity"], specific_heat=p["specific_heat"],
                        check=lambda x: inside(x, sc), attrs=attrs, prefix=LOG)
    twin_at_t1 = tm["perturbation"] > 0 and tm["perturb_at"] == "t1"
    # a twin at t1: the reference periods start from t1 moved, where the extrapolation starts
    recorder.run(T0, at_t1=(lambda: twin(sids)) if twin_at_t1 else None,
                 save_t1=files["save_t1"] or None)


if __name__ == "__main__":
    with quiet_disk_full():
        main()
