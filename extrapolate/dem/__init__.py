"""The DEM side: what a YADE script uses to record a drum for extrapolation.

One entry point per task (each imports YADE when first used, so that the
rest of the package stays importable without it):

- :func:`heat_engines`: YADE's heat engine with every effect but conduction
  off (and the dead FlowEngine it needs), to put in ``O.engines``;
  :func:`thermal_state` gives a sphere the state it conducts with;
- :func:`start_heat`: the heat engine's first step, then T(t0) set;
- :class:`Recorder`: attached to a running scene, records R periods of
  contacts (from positions, or from YADE's interactions for any contact
  law) and the reference periods after them into the data contract's file
  (docs/data-contract.md), crash-safely; on a stop ``run()`` prints one
  line and raises :class:`Stopped` (its status), which, uncaught, ends the
  script with that status;
- :class:`SubdomainRecorder`: the same recording, mechanics only, on
  YADE's MPI (a part per rank, merged at t1; ``yade_scripts/drum_mpi.py``);
- :class:`HeatedWall`: heat exchanged with a set of facets held at T_w;
- :func:`save_bed`, :func:`load_bed`: a spun-up bed that several runs
  share; :func:`perturb`: a twin's displacement.

Pure-numpy helpers that need no YADE: :mod:`.contacts` (sphere-sphere
contacts from positions), :mod:`.wall_contacts` (sphere-shell contacts),
:mod:`.decomposition` (the MPI slabs, and which rank writes a contact) and
:mod:`.scene` (the TOML scenes of ``yade_scripts/drum.py``: their schema
:mod:`.scene_schema`, the bed's geometry :mod:`.bed_geometry`, the stability
limits :mod:`.stability`).  Units: SI.
"""

#: public name -> the submodule that defines it
_WHERE = {"Recorder": "recorder", "RecorderMismatch": "recorder", "Stopped": "recorder",
          "SubdomainRecorder": "subdomains",
          "HeatedWall": "walls", "shell_facets": "walls",
          "heat_engines": "engines", "start_heat": "engines", "thermal_state": "engines",
          "engine_settings": "engines", "run_steps": "engines", "insert_after": "engines",
          "positions": "bodies", "temperatures": "bodies", "perturb": "bodies",
          "save_bed": "bed", "load_bed": "bed", "BedMismatch": "bed"}

__all__ = sorted(_WHERE)


def __dir__():
    return sorted(set(globals()) | set(__all__))


def _find_yade():
    """Put the YADE Debian installs (``/usr/lib/<arch>/yade*/py``, where the
    `yade` launcher finds it; under $YADE_PREFIX if set) on sys.path, so that
    ``/usr/bin/python3`` outside `yade` reads the library (``help(Recorder)``);
    ImportError in words if there is none."""
    import glob
    import os
    import sys
    prefix = os.environ.get("YADE_PREFIX", "/usr")
    found = sorted(glob.glob(os.path.join(prefix, "lib", "*", "yade*", "py", "yade",
                                          "__init__.py")))
    if not found:
        raise ImportError("extrapolate.dem needs YADE (apt install yade), run by `yade -n -x "
                          "script.py` or /usr/bin/python3") from None
    sys.path.append(os.path.dirname(os.path.dirname(found[0])))


def __getattr__(name):
    if name not in _WHERE:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    import importlib
    try:
        module = importlib.import_module(f".{_WHERE[name]}", __name__)
    except ModuleNotFoundError as e:
        if e.name != "yade":
            raise
        _find_yade()                              # outside the `yade` launcher
        module = importlib.import_module(f".{_WHERE[name]}", __name__)
    return getattr(module, name)
