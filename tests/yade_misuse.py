# Run by tests/test_yade_misuse.py:  yade -n -x tests/yade_misuse.py CASE OUT.h5
# A careless use of the library on the tiny drum (built by drum.py's own
# build, a few steps settled): each CASE makes one mistake.  A refusal raised
# by the library is printed as "refused: WHY" and ends the run with status 3;
# the Recorder's own stops end it as they do (status 2 and one line).
import os
import sys

import numpy as np

# the checkout (a copy of this script elsewhere is given it in MISUSE_ROOT)
ROOT = os.environ.get("MISUSE_ROOT", os.path.join(os.path.dirname(os.path.abspath(sys.argv[0])),
                                                  ".."))
sys.path[:0] = [ROOT, os.path.join(ROOT, "yade_scripts")]
import drum  # noqa: E402
from extrapolate.dem import Recorder, run_steps, start_heat, temperatures  # noqa: E402
from extrapolate.dem import scene as scenes  # noqa: E402
from yade import O, GlobalStiffnessTimeStepper  # noqa: E402

case, out = sys.argv[1], sys.argv[2]
effects = ["gravity", "rotation"] + ([] if case == "negative_T0" else ["conduction"])
sc = scenes.load(os.path.join(ROOT, "scenes", "tiny.toml"), {"scene.effects": effects})
fids, sids = drum.build(sc)
STEPS = 50


def recorder(path=out, ids=sids):
    heat = {} if "conduction" in effects else {"conductivity": 10.0, "specific_heat": 840.0}
    return Recorder(path, ids, STEPS, prefix="[misuse]", **heat)


if case == "uncaught":                           # a refusal the script does not catch
    Recorder(out, sids, 5, prefix="[misuse]")
try:
    if case == "script_output":
        recorder(sys.argv[0])
    elif case == "background":
        O.run()                                  # in the background, as a careless user does
        recorder()                               # refused: the script ends while it ran
    elif case == "heat_first":
        names = [type(e).__name__ for e in O.engines]
        heat = [e for e, n in zip(O.engines, names) if n in ("FlowEngine", "ThermalEngine")]
        rest = [e for e, n in zip(O.engines, names) if n not in ("FlowEngine", "ThermalEngine")]
        O.engines = rest[:2] + heat + rest[2:]   # before the InteractionLoop
        recorder()
    elif case == "stepper":
        O.engines = O.engines + [GlobalStiffnessTimeStepper(timestepSafetyCoefficient=0.8)]
        recorder()
    elif case == "short_period":                 # the default sample_every, 10, is longer
        Recorder(out, sids, 5, prefix="[misuse]")
    elif case == "never_erase":                  # a law that keeps parted contacts
        loop = next(e for e in O.engines if type(e).__name__ == "InteractionLoop")
        loop.lawDispatcher.functors[0].neverErase = True
        recorder()
    elif case == "no_engine_no_T0":              # mechanics only, the advice followed halfway
        O.engines = [e for e in O.engines if type(e).__name__ not in ("FlowEngine",
                                                                       "ThermalEngine")]
        Recorder(out, sids, STEPS, conductivity=10.0, specific_heat=840.0,
                 prefix="[misuse]").run()
    elif case == "wall_pace":                    # a HeatedWall's default pace
        from extrapolate.dem import HeatedWall, shell_facets
        given = HeatedWall(sids, shell_facets(), 350.0, 20.0)
        Recorder(out, sids, STEPS, sample_every=5, wall=given, prefix="[misuse]")
        alone = HeatedWall(sids, shell_facets(), 350.0, 20.0)
        start_heat(sids, 300.0, "[misuse]")
        alone.attach()
        print(f"wall paces {given.every} {alone.every}", flush=True)
    elif case == "facet":
        recorder(ids=[fids[-1]] + list(sids))
    elif case == "threads":                      # run with yade -j2
        recorder()
    elif case == "thermal_state_without_engine":   # ThermalStates, no heat engine, no k, Cp
        O.engines = [e for e in O.engines if type(e).__name__ not in ("FlowEngine",
                                                                       "ThermalEngine")]
        Recorder(out, sids, STEPS, prefix="[misuse]").run(T0=np.full(len(sids), 20.0))
    elif case == "start_heat_scalar":
        start_heat(sids, 300.0, "[misuse]")
        T = temperatures(sids)
        print(f"temperatures {T.min()} {T.max()} {len(T)}")
    else:
        rec = recorder()
        run_steps("settle", 20, "[misuse]")
        if case == "run_twice":
            start_heat(sids, lambda x: np.where(x[:, 0] < 0, 30.0, 10.0), "[misuse]")
            rec.run()
            print("first run complete", flush=True)
            rec.run()
        elif case == "negative_T0":
            rec.run(T0=np.full(len(sids), -5.0))
        elif case == "uniform_T0":                # one temperature, no wall
            start_heat(sids, 300.0, "[misuse]")
            rec.run()
        elif case == "no_start_heat":
            rec.run()
        elif case == "record_raises":            # the script decides: it catches the stop
            from extrapolate.dem import Stopped
            try:
                rec.run()
            except Stopped as e:
                print(f"raised Stopped, status {e.status}, hard {e.hard}: {e}", flush=True)
        elif case == "save_t1_is_output":
            start_heat(sids, 20.0, "[misuse]")
            rec.run(save_t1=out)
        else:
            sys.exit(f"unknown case {case}")
except ValueError as e:
    print(f"refused: {e}", file=sys.stderr, flush=True)
    sys.exit(3)
