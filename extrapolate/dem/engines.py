"""YADE engines: the heat engine as the toolkit runs it, Python callbacks
run inside the step (PyRunners), running steps with progress shown, and what
the engines were given, read back.

A PyRunner's command is a string that YADE runs in ``__main__``; a
:func:`runner` command calls a Python function registered here by its label,
so that a library (not only the script) can act inside the step.
"""
from __future__ import annotations

import threading

import numpy as np
from yade import O, FlowEngine, PyRunner, ThermalEngine, ThermalState

from ..errors import refusing
from ..files.outputs import disk_full
from ..method.conductance import ENGINE_LAWS
from ..progress import Progress
from .bodies import one_number, positions, set_temperatures

PROGRESS_SECONDS = 5.0   # wall-clock seconds between two progress lines
POLL_SECONDS = 0.05      # wall-clock seconds between two looks for a signal

#: what ThermalEngine can switch on (all but conduction off here), as recorded
THERMAL_SWITCHES = ("conduction", "advection", "fluidConduction", "thermoMech",
                    "solidThermoMech", "fluidThermoMech", "useKernMethod", "useHertzMethod")

#: label -> the function its PyRunner calls
CALLS = {}
#: a full disk met by a runner: raised by run_steps once the DEM paused
_PAUSED = []


@refusing
def heat_engines(T0, conductivity, specific_heat, law="yade"):
    """[FlowEngine, ThermalEngine] to put after the InteractionLoop: YADE's
    heat engine with conduction between spheres only (its defaults switch on
    advection, fluid conduction and thermo-mechanics: all off), explicit at
    the DEM's dt, on the conductance law "yade" (2 (k1 + k2) r1 r2 / d) or
    "kern" (the lens radius).  Both dead until :func:`start_heat`.

    T0 (K), conductivity (W/(m K)), specific_heat (J/(kg K)): what the engine
    gives every sphere on its first step.  Refused (:class:`Refused`, one
    line) on several threads, which the engine cannot conserve energy on."""
    why = threads_refused(True)
    if why:
        raise ValueError(why)
    if law not in ENGINE_LAWS:
        raise ValueError(f"conductance law {law!r}: YADE's heat engine has "
                         f"{' and '.join(ENGINE_LAWS)} only (the others conduct at replay: "
                         "extrapolate run --law)")
    for name, v, unit in (("T0", T0, "K"), ("conductivity", conductivity, "W/(m K)"),
                          ("specific_heat", specific_heat, "J/(kg K)")):
        one_number(name, v, unit)
    return [
        # ThermalEngine dereferences a FlowEngine: a dead one, never run
        FlowEngine(dead=True, label="flow"),
        ThermalEngine(label="thermal", dead=True, conduction=True, advection=False,
                      fluidConduction=False, thermoMech=False, solidThermoMech=False,
                      fluidThermoMech=False, boundarySet=True, flowTempBoundarySet=True,
                      useKernMethod=law == "kern", useHertzMethod=False,
                      particleT0=T0, particleK=conductivity, particleCp=specific_heat,
                      particleDensity=0.0, tsSafetyFactor=0, ompThreads=1),
    ]


def thermal_state(body):
    """Give a sphere (not yet in a running scene) a ThermalState, the state
    the heat engine conducts with (on a plain State, ``temp`` is a Python
    attribute the engine never sees); returns the body."""
    old, new = body.state, ThermalState()
    new.mass, new.inertia, new.pos = old.mass, old.inertia, old.pos
    new.vel, new.angVel, new.ori = old.vel, old.angVel, old.ori
    body.state = new
    return body


def live_heat_engine():
    """The ThermalEngine of O.engines that runs (not dead), or None."""
    return next((e for e in O.engines if type(e).__name__ == "ThermalEngine" and not e.dead),
                None)


def start_heat(sids, T, prefix="[dem]"):
    """The heat engine's first step (it sets particleT0, K and Cp on every
    sphere, over anything set before), then the spheres' temperatures set
    to T: (N,) K, one temperature for all (K), or a function of their
    positions (N, 3) m after that step that returns them.  Takes one DEM
    step."""
    heat = [e for e in O.engines if type(e).__name__ == "ThermalEngine"]
    if len(heat) != 1:
        raise ValueError(f"O.engines has {len(heat)} ThermalEngines, not one (heat_engines())")
    if not callable(T):
        T = np.asarray(T, float)
        if T.ndim == 0:
            T = np.full(len(sids), float(T))           # one temperature for every sphere
    check = lambda T: T.shape == (len(sids),) and (np.isfinite(T) & (T > 0)).all()  # noqa: E731
    if not callable(T) and not check(T):
        raise ValueError(f"T must be one or {len(sids)} finite absolute temperatures > 0 K, got "
                         f"shape {T.shape}")
    heat[0].dead = False
    run_steps("heat engine's first step", 1, prefix)
    if callable(T):
        T = np.asarray(T(positions(sids)), float)
        if not check(T):
            raise ValueError(f"T(positions) must return {len(sids)} finite absolute "
                             f"temperatures > 0 K, got shape {T.shape}")
    set_temperatures(sids, T)


def runner(fn, label, writes=False, **when):
    """A PyRunner (iterPeriod=..., realPeriod=..., initRun=...) calling fn().
    writes=True: a full disk inside fn pauses the DEM and is raised by
    :func:`run_steps` (not printed as YADE's traceback)."""
    if writes:
        fn = _pausing(fn)
    CALLS[label] = fn
    return PyRunner(command=_command(label), label=label, **when)


def _command(label):
    return f"__import__({__name__!r}, fromlist=['CALLS']).CALLS[{label!r}]()"


def _pausing(fn):
    def command():
        try:
            fn()
        except (OSError, RuntimeError) as e:
            if not disk_full(e):
                raise
            _PAUSED.append(e)
            O.pause()
    return command


def insert_after(engine, after):
    """Put `engine` into O.engines just after the first engine whose label
    or type name is one of `after` (tried in order)."""
    engines = list(O.engines)
    names = [e.label or type(e).__name__ for e in engines]
    types = [type(e).__name__ for e in engines]
    for a in after:
        for seq in (names, types):
            if a in seq:
                engines.insert(seq.index(a) + 1, engine)
                O.engines = engines
                return
    raise ValueError(f"O.engines has none of {', '.join(after)}")


def remove(labels):
    O.engines = [e for e in O.engines if e.label not in labels]


class _Phase:
    bar, start = None, 0

    @classmethod
    def show(cls):
        if cls.bar is not None:
            cls.bar.update(O.iter - cls.start)


def after_load():
    """After O.load of a scene saved with runners of this module: the
    progress runner's function registered again, and the others (which
    called functions of the run that saved it: a heated wall's) removed,
    to be attached anew."""
    CALLS["progress_runner"] = _Phase.show
    O.engines = [e for e in O.engines if not (
        type(e).__name__ == "PyRunner" and e.command.startswith(f"__import__({__name__!r}")
        and e.label != "progress_runner")]


def _run_interruptible(steps):
    """O.run(steps), waited for so that a signal's handler runs (Ctrl-C, or
    the Recorder's SIGTERM): O.run(steps, True) waits in YADE's C++ in this
    thread, and a stop asked for then is seen only when the steps are done
    (a whole period: hours at large sizes).  Here a helper thread waits in
    YADE (O.wait(), which raises what YADE's own thread met, a runner's
    error) and this one in Python; on a stop the DEM is paused first."""
    O.run(steps)
    failed = []

    def wait():
        try:
            O.wait()
        except BaseException as e:          # noqa: B902 - handed to this thread
            failed.append(e)
    waiter = threading.Thread(target=wait, daemon=True)
    waiter.start()
    try:
        while waiter.is_alive():
            waiter.join(POLL_SECONDS)
    except BaseException:
        O.pause()
        waiter.join()
        raise
    if failed:
        raise failed[0]


def run_steps(phase, steps, prefix="[dem]"):
    """Run `steps` DEM steps, printing a progress line every PROGRESS_SECONDS
    (a PyRunner labelled progress_runner, appended to O.engines if absent);
    none for steps <= 0."""
    if isinstance(steps, (bool, np.bool_)) or not isinstance(steps, (int, np.integer)):
        raise ValueError(f"{phase}: steps must be a whole number, got {steps!r}")
    print(f"{prefix} {phase}: {steps} steps of {O.dt:g} s", flush=True)
    shown = [e for e in O.engines if e.label == "progress_runner"]
    CALLS["progress_runner"] = _Phase.show
    if shown:
        shown[0].command = _command("progress_runner")   # a bed saved by other code
    else:
        O.engines = O.engines + [runner(_Phase.show, "progress_runner",
                                        realPeriod=PROGRESS_SECONDS)]
    _Phase.bar = Progress(max(1, steps), f"{prefix} {phase}:", every=0, lines=True,
                          clock=lambda: f"t = {O.time:.4f} s")
    _Phase.start = O.iter
    try:
        if steps > 0:
            _run_interruptible(steps)
    finally:
        _Phase.bar = None          # steps run by anything else are not this phase's
    if _PAUSED:
        raise _PAUSED.pop()


def engine_settings():
    """What YADE was actually given, read back from the live engines: the
    engines that run, gravity, the contact law, rolling resistance and the
    heat engine's effect switches."""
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


def running_refused():
    """Why a Recorder is refused while O.run() runs in the background, or
    None.  The run is paused first (O.pause(), O.wait()): a script that
    ends on the refusal while YADE's thread still steps the scene (its
    PyRunners in Python) dies by a signal instead of its error."""
    if not O.running:
        return None
    O.pause()
    O.wait()
    return ("O.run() was running in the background (it is paused now): make the Recorder and "
            "call its run() with the DEM paused (O.pause(), O.wait()); it runs the steps it "
            "records itself")


def dead_heat_engine():
    """Why a recording is refused when O.engines has a ThermalEngine that
    never started (start_heat not called), or None."""
    if any(type(e).__name__ == "ThermalEngine" and e.dead for e in O.engines):
        return ("O.engines has a ThermalEngine that has not started: call start_heat(sids, T0) "
                "before Recorder.run() (the engine's first step, then T(t0))")
    return None


def engines_refused():
    """Why O.engines cannot be recorded, or None: a heat engine on several
    threads (whether started or not), a heat engine before the
    InteractionLoop (it would conduct through the previous step's contacts,
    which the recorder does not see), or a variable time step (the
    recording's samples are DEM steps of one O.dt)."""
    names = [type(e).__name__ for e in O.engines]
    heat = [k for k, n in enumerate(names) if n == "ThermalEngine"]
    if heat and O.numThreads > 1:
        return threads_refused(True)
    loop = names.index("InteractionLoop") if "InteractionLoop" in names else None
    if heat and loop is not None and heat[0] < loop:
        return ("O.engines has the ThermalEngine before the InteractionLoop: put "
                "heat_engines(...) after it (the engine must conduct through the contacts of "
                "its own step, the ones the recorder samples)")
    stepper = next((n for e, n in zip(O.engines, names) if "TimeStepper" in n and not e.dead),
                   None)
    if stepper:
        return (f"O.engines has a {stepper} (a variable time step): a "
                "recording's samples are steps of one O.dt; set O.dt and remove it (or make it "
                "dead) before recording")
    return None


#: words of YADE's contact laws that keep a contact beyond zero overlap
#: (cohesion, capillary bridges, lubrication, ...): not seen from positions
KEEPS_APART = ("Coh", "Cpm", "JCFpm", "Capillar", "WirePM", "Bubble", "Lubrication",
               "ViscElCap", "Mortar", "Inelast")


def laws_refused(contacts):
    """Why contacts found from positions ("positions") cannot be YADE's
    with the InteractionLoop's contact laws, or None: a law with
    neverErase, or one of KEEPS_APART, holds contacts at zero overlap or
    beyond, which positions do not see."""
    if contacts != "positions":
        return None
    loops = [e for e in O.engines if type(e).__name__ == "InteractionLoop"]
    laws = [f for e in loops for f in e.lawDispatcher.functors]
    keeps = [type(f).__name__ for f in laws if getattr(f, "neverErase", False)
             or any(w in type(f).__name__ for w in KEEPS_APART)]
    if keeps:
        return (f"the contact law {keeps[0]} keeps contacts at zero overlap or beyond (or "
                "neverErase), which positions do not see: record with contacts='interactions'")
    return None


def threads_refused(heat):
    """Why this run is refused, or None: YADE on several threads with a heat
    engine (heat: bool), whose loops add to the bodies' heat fluxes without
    synchronisation, whatever ompThreads says (the tiny drum with -j2: sum
    C T off by 4.8e-6 at t1; exact on one thread)."""
    if O.numThreads > 1 and heat:
        return (f"yade runs on {O.numThreads} threads (-j{O.numThreads}), and its heat "
                "engine does not conserve energy on more than one: run without -j")
    return None
