"""Record a running YADE scene for extrapolation: the data contract's file.

From now (t0), :class:`Recorder` runs R periods of the DEM and records, in
the same step as the heat engine, every contact every ``sample_every`` steps
with the conductance the engine uses, the positions every
``position_every`` steps, the state at each period's end, then the reference
periods of full DEM after t1.  The file is written as ``NAME.partial.h5``
and renamed ``NAME.h5`` when complete: a run that dies leaves the partial
file with every complete sample (complete = false) and an earlier NAME.h5
as it was.  See docs/data-contract.md for every name.

Contacts, two ways: "positions" (the pairs whose spheres overlap, from the
centres: fast, and what contact laws that erase a contact at zero overlap
keep real, as Hertz-Mindlin and Cundall-Strack do; checked against YADE's
interactions at the first sample and at every flush), or "interactions"
(YADE's own real sphere-sphere interactions with their ScGeom penetration depth, which is
what the heat engine conducts through: any contact law; it costs reading
the interactions one by one).
"""
from __future__ import annotations

import atexit
import contextlib
import json
import operator
import os
import shutil
import signal
import sys
import time
import traceback

import numpy as np
from yade import O

from ..errors import PaceTooCoarse, RecorderMismatch, Stopped, Unstable, refusing
from ..files.outputs import disk_full, partial_name, refuse_overwrite, size_text
from ..files.recording import read_recording
from ..files.recording_writer import RecordingWriter
from ..method.conductance import LAWS, conductance
from ..observables import has_spread
from .bed import load_scene, save_scene
from .bodies import check_ids, particles, positions, sphere_data, temperatures
from .contacts import ContactFinder, stacked
from .engines import (after_load, dead_heat_engine, engine_settings, engines_refused,
                      insert_after, laws_refused, live_heat_engine, remove, run_steps,
                      running_refused, runner, threads_refused)
from .walls import CONTACTS, HeatedWall

CONTACT = operator.attrgetter("id1", "id2", "geom.penetrationDepth")
FLUSH_SECONDS = 2.0      # wall-clock seconds between two writes of buffered samples
# a contact row on disk in a compact recording: 2.4 bytes measured on the tiny
# drum at n = 1, 2.7 on the demo drum at n = 10, everything in
# (benchmarks/recording_size.py); 28 in the full format
ROW_BYTES = 2.5
# a wall row (its sample and overlap; the sphere's index and conductance are
# stored too but compress to almost nothing): 5.8 bytes on the tiny drum's
# heated shell at n = 1
WALL_ROW_BYTES = 6.0
# the first recorded period's contacts, conducting at the recorder's pace, may
# part from YADE's temperatures by this fraction of the bed's range at t0 at
# most (its shipped scenes: 0.05 % at n = 10, 0.2 % at n = 20; a pace of 5,000
# steps on a soft drum of 200 spheres, 11 %)
PACE_TOLERANCE = 0.01
# the contact search's margin, in largest radii, per DEM step between two
# samples, up to SKIN_MAX: the Verlet list is then rebuilt every few samples
# whatever the pace (at the old fixed 0.2 and n = 10, every other sample on
# the tiny drum); the contacts found do not depend on it
SKIN_PER_STEP, SKIN_MAX = 0.2, 1.0


#: root attributes the Recorder writes itself (attrs= may not give them)
OWN_ATTRS = ("dt", "t0", "t1", "recorded_periods", "sample_every", "threads", "engines",
             "wall_temperature", "wall_conductivity", "wall_exchange_every", "recording_id",
             "complete", "conductance_law", "overlap_quantum", "overlap_key_every")


def whole(name, v, low):
    """Raise ValueError unless v is a whole number >= low (not a bool)."""
    if (isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.integer, np.floating))
            or not np.isfinite(v) or int(v) != v or v < low):
        raise ValueError(f"{name} must be a whole number >= {low}, got {v!r}")


def per_sphere(name, value, n):
    """Raise ValueError unless value is one or n finite numbers > 0."""
    try:
        v = np.broadcast_to(np.asarray(value, float), (n,))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be one value or one per sphere ({n}), got "
                         f"{np.shape(value)}") from None
    if not (np.isfinite(v) & (v > 0)).all():
        raise ValueError(f"{name} must be finite and > 0, got {v.min():g} to {v.max():g}")


def checked_attrs(attrs):
    """attrs (a mapping of root attributes, or None) as a dict; ValueError
    for one the Recorder writes itself, or a value HDF5 cannot store."""
    if attrs is not None and not isinstance(attrs, dict):
        raise TypeError(f"attrs must be a dict of root attributes, got {type(attrs).__name__}")
    attrs = dict(attrs or {})
    own = sorted(set(attrs) & set(OWN_ATTRS))
    if own:
        raise ValueError(f"attrs: {', '.join(own)} the Recorder writes itself (from the scene "
                         "at t0): leave them out")
    for k, v in attrs.items():
        if not isinstance(k, str) or isinstance(v, (dict, set)) or (
                not isinstance(v, (str, bytes)) and np.asarray(v).dtype.kind not in "biuf"):
            raise ValueError(f"attrs[{k!r}] = {v!r}: an HDF5 attribute is text or numbers "
                             "(json.dumps what else you keep)")
    return attrs


def finite(x):
    """x (N, 3), m, unchanged if every position is finite; raises Unstable."""
    bad = ~np.isfinite(x).all(axis=1)
    if bad.any():
        raise Unstable(f"{bad.sum()} particles have non-finite positions at t = {O.time:.4f} s: "
                       "the DEM is unstable (reduce O.dt)")
    return x


class Recorder:
    """Records the scene into `path` from the call of :meth:`run` (t0); see
    the module docstring.  Made before the DEM runs, it checks its settings
    and output at once (and reads the spheres only at t0).

    Parameters
    ----------
    path : str, the recording (.h5); written as its .partial.h5 until complete.
    sids : the spheres' body ids (consecutive).
    period_steps : DEM steps of one period (tau / O.dt).
    recorded_periods, reference_periods : R periods recorded in [t0, t1],
        then P periods of full DEM after t1 (positions and temperatures at
        each end: the yardstick of `extrapolate compare`).
    sample_every, position_every : DEM steps between contact samples, and
        between position samples in [t0, t1].  The default sample_every,
        10, keeps the recorder to +8 % of a heated step on the demo drum
        (1,000 spheres) and +16 to +26 % on the 200-sphere tiny drum (+112 %
        at 1, +15 % at 20), while the heating times extrapolated move by less than
        0.05 % from those of every step (the recorded period's replay
        against YADE's T(t1): 2e-2 K instead of 8e-4 K on the tiny drum;
        docs/results.md); 1 records every step (a replay of the recorded
        period exact to round-off).
    law : the heat engine's conductance law, "yade" or "kern".
    contacts : "positions" or "interactions".
    wall : a HeatedWall (attached by :meth:`run` if it is not yet), or None.
    conductivity, specific_heat : W/(m K) and J/(kg K), a value or one per
        sphere; by default YADE's at t0 (ThermalState.k, .Cp), which are the
        engine's; needed without a heat engine (the conductances are then the
        law's, for extrapolations that conduct what the DEM did not).
    check : a function of the positions (N, 3) that returns them or raises
        Unstable (default: finite).
    attrs : more root attributes (the scene, its file, ...: text or
        numbers; not those the Recorder writes itself, OWN_ATTRS);
        seconds_until_t0 is by default the wall clock from this object's
        making to t0 (make it before the DEM runs).
    prefix : what the progress lines start with.
    uniform_t0 : record a bed at one temperature at t0 with no heated wall
        (nothing conducts: for ``extrapolate run --initial`` only); by
        default refused at t0, before the first recorded step.

    A mistake in these is refused when the Recorder is made (a
    :class:`~extrapolate.errors.Refused`: one line, "refused: WHY", where a
    script does not catch it), before any DEM step: the engines' order, the
    threads, a variable time step, a contact law that positions cannot
    read.
    """

    @refusing
    def __init__(self, path, sids, period_steps, recorded_periods=1, reference_periods=0,
                 sample_every=10, position_every=200, law="yade", contacts="positions", wall=None,
                 conductivity=None, specific_heat=None, check=finite, attrs=None,
                 prefix="[record]", uniform_t0=False):
        for name, v, low in (("period_steps", period_steps, 1),
                             ("recorded_periods", recorded_periods, 1),
                             ("reference_periods", reference_periods, 0),
                             ("sample_every", sample_every, 1),
                             ("position_every", position_every, 1)):
            whole(name, v, low)
        if sample_every > period_steps:
            raise ValueError(f"sample_every = {sample_every} DEM steps is longer than the "
                             f"period of {period_steps} steps: give sample_every <= "
                             "period_steps (the default is 10)")
        if law not in LAWS:
            raise ValueError(f"unknown conductance law {law!r}; choose one of {', '.join(LAWS)}")
        if contacts not in CONTACTS:
            raise ValueError(f"contacts must be one of {', '.join(CONTACTS)}, got {contacts!r}")
        if wall is not None and not isinstance(wall, HeatedWall):
            raise TypeError(f"wall must be a HeatedWall or None, got {type(wall).__name__}")
        if not callable(check):
            raise TypeError(f"check must be a function of the positions, got {check!r}")
        # a wall's default pace (None) is the recorder's
        every = None if wall is None else sample_every if wall.every is None else wall.every
        if wall is not None and every not in (1, sample_every):
            raise ValueError(f"the wall exchanges heat every {every} steps and the recorder "
                             f"samples every {sample_every}: the wall's rows are those it "
                             "applied only at every step or at the recorder's pace")
        if not isinstance(path, (str, os.PathLike)) or not str(path):
            raise ValueError(f"path must name the recording's file (OUT.h5), got {path!r}")
        self.path, self.partial = path, partial_name(path)
        refuse_overwrite(running_script(), [path, self.partial])
        self.sids = check_ids(sids)
        for name, v in (("conductivity", conductivity), ("specific_heat", specific_heat)):
            if v is not None:
                per_sphere(name, v, len(self.sids))
        attrs = checked_attrs(attrs)
        if not any(type(e).__name__ == "ThermalEngine" for e in O.engines) and (
                conductivity is None or specific_heat is None):
            raise ValueError("O.engines has no heat engine: give conductivity= (W/(m K)) and "
                             "specific_heat= (J/(kg K)) here and T0= (K) to run() for a "
                             "recording that conducts by the law, or put heat_engines(...) "
                             "after the InteractionLoop")
        why = engines_refused() or laws_refused(contacts) or running_refused()
        if why:
            raise ValueError(why)
        self.period_steps, self.R, self.P = int(period_steps), int(recorded_periods), \
            int(reference_periods)
        self.sample_every, self.position_every = int(sample_every), int(position_every)
        self.law, self.mode, self.wall, self.check = law, contacts, wall, check
        if wall is not None:
            wall.every = int(every)
        self.attrs, self.prefix, self.uniform_t0 = attrs, str(prefix), bool(uniform_t0)
        self.given = {"k": conductivity, "Cp": specific_heat}
        self.made = time.monotonic()             # seconds_until_t0 counts from here
        self.buf, self.wall_buf, self.times, self.count = [], [], [], 0
        self.position_times, self.position_buf = [], []      # written with the samples
        self.failure, self.writer, self.shadow, self.stop_line = None, None, None, None
        # the spheres' data, read at t0 (after start_heat: the engine's), by _spheres
        self.r = self.mass = self.material = self.k = self.cp = self.find = None
        self.last_flush = time.monotonic()

    def _spheres(self):
        """The spheres' radius, mass, material, conductivity and specific heat, now."""
        self.r, self.mass, self.material = sphere_data(self.sids)
        heat = live_heat_engine() is not None
        self.k = self._per_sphere(self.given["k"], "k", "conductivity", heat)
        self.cp = self._per_sphere(self.given["Cp"], "Cp", "specific_heat", heat)
        skin = min(SKIN_PER_STEP * self.sample_every, SKIN_MAX) * self.r.max()
        self.find = ContactFinder(self.r, skin) if self.mode == "positions" else None

    def _per_sphere(self, value, attr, name, heat):
        """The given value per sphere, or YADE's ThermalState.`attr`; a
        given value must be YADE's when its heat engine runs."""
        try:
            yade_value = np.array([getattr(O.bodies[i].state, attr) for i in self.sids])
        except AttributeError:                   # a plain State
            yade_value = None
        if value is None:
            if yade_value is None:
                raise ValueError(f"the spheres have no ThermalState: give {name}")
            if not heat and not (yade_value > 0).all():
                raise ValueError(f"the spheres' ThermalState.{attr} is {yade_value.min():g} "
                                 f"(no heat engine ran to set it): give {name} (the recording "
                                 "stores it for extrapolations that conduct)")
            return yade_value
        v = np.broadcast_to(np.asarray(value, float), (len(self.sids),)).copy()
        if heat and not np.array_equal(v, yade_value):
            raise ValueError(f"{name} differs from the heat engine's (ThermalState.{attr}): "
                             "leave it out to record the engine's")
        return v

    # ------------------------------------------------------------ sampling

    def sample(self):
        """Called by a PyRunner after the InteractionLoop, before the heat
        engine, every `sample_every` steps from t0: the contacts it sees are
        the ones the engine uses at this step."""
        if self.mode == "interactions":
            found = self.interactions()
        else:
            found = self.find(positions(self.sids) if self.wall is None else self.wall.x)
        if self.mode == "positions" and self.count + len(self.times) == 0:
            self.check_positions(*found)        # the first sample, whatever the pace
        self.buf.append(found)
        if self.shadow is not None:
            self._shadow_step(found)
        if self.wall is not None:               # this step's, found by the wall's runner
            self.wall_buf.append(self.wall.found)
        self.times.append(O.time)
        if time.monotonic() - self.last_flush > FLUSH_SECONDS:
            if self.mode == "positions":
                self.check_positions(*found)
            if self.wall is not None:
                self.wall.check()
            self.flush()

    def interactions(self):
        """YADE's real sphere-sphere interactions now: (i, j, overlap m),
        i < j sphere indices, sorted."""
        rows = np.array(list(map(CONTACT, O.interactions.all(True))), float).reshape(-1, 3)
        a = rows[:, 0].astype(np.int64) - self.sids[0]
        b = rows[:, 1].astype(np.int64) - self.sids[0]
        n = len(self.sids)
        spheres = (a >= 0) & (b >= 0) & (a < n) & (b < n)
        a, b, o = np.minimum(a, b)[spheres], np.maximum(a, b)[spheres], rows[spheres, 2]
        order = np.lexsort((b, a))
        return a[order], b[order], o[order]

    def check_positions(self, i, j, overlap):
        """Raises RecorderMismatch unless (i, j, overlap) are the real
        sphere-sphere interactions YADE holds now (overlaps to 1e-15 m)."""
        a, b, o = self.interactions()
        if not (np.array_equal(a, i) and np.array_equal(b, j)
                and np.allclose(o, overlap, rtol=0, atol=1e-15)):
            self.buf, self.wall_buf, self.times = [], [], []   # keep only checked samples
            self.failure = (f"at t = {O.time:.6f} s the {len(i)} contacts found from positions "
                            f"are not YADE's {len(a)} real sphere-sphere interactions: with "
                            "this scene's contact law, overlapping is not the same as in "
                            "contact (record with contacts='interactions')")
            raise RecorderMismatch(self.failure)

    def flush(self):
        """The buffered position and contact samples written (contacts
        checked: conductances finite)."""
        if self.position_times:
            self.writer.add_positions(self.position_times, np.array(self.position_buf))
            self.position_times, self.position_buf = [], []
        if not self.times:
            return
        sample, i, j, overlap = stacked(self.buf, self.count)
        H = conductance(self.r[i], self.r[j], self.k[i], self.k[j], overlap, self.law)
        if not np.isfinite(H).all():
            self.failure = (f"at t = {O.time:.6f} s a contact's {self.law} conductance is not "
                            "finite (spheres apart: the kern law has no lens; YADE's engine "
                            "conducts NaN there too)")
            raise RecorderMismatch(self.failure)
        self.writer.add_samples(np.array(self.times), sample, i, j, H, overlap,
                                None if self.wall is None else stacked(self.wall_buf, self.count))
        self.count += len(self.times)
        self.buf, self.wall_buf, self.times = [], [], []
        self.last_flush = time.monotonic()

    def snapshot(self, conduction):
        """Positions (checked) and temperatures now."""
        return self.check(positions(self.sids)), temperatures(self.sids) if conduction else None

    # ------------------------------------------------------------ running

    def record(self, T0=None, at_t1=None, save_t1=None):
        """Record from now; returns the recording's path when complete.

        T0: (N,) K, the temperatures at t0 to record when no heat engine runs
        (with one, YADE's are recorded); None without either: motion only.
        at_t1: called at t1 before the reference periods (a twin's
        perturbation: they start from t1 moved, where the extrapolation
        starts).  save_t1: a file to save the scene to at t1 (before at_t1),
        from which :meth:`twin` runs twins that cost only their reference
        periods (if YADE cannot save it there, one line says so and the
        recording goes on).  A run refused at t0, or that stops (Ctrl-C,
        SIGTERM, an unstable DEM, an error in a PyRunner, a full disk),
        prints its one line on stderr and raises
        :class:`~extrapolate.errors.Stopped` with the status a script ends
        with (uncaught, it ends the script so: status 1, 2 for a refusal or
        a full disk); after a full disk (`hard`) the process ends by
        os._exit when the interpreter exits, its HDF5 library state cannot
        be freed."""
        if self.writer is not None:
            self._stop("this Recorder recorded before (run() or record()): a Recorder records "
                       "once (make a new one, with another output, to record again)", 2)
        if save_t1 is not None:
            try:
                refuse_overwrite([self.path, self.partial, *running_script()], [save_t1])
            except ValueError as e:
                self._stop(f"save_t1: {e}", 2)
        heat = self._start()
        if not heat and T0 is None:
            self._stop("no heat engine runs and no T0 was given: give run(T0=...) (one "
                       "temperature per sphere at t0, K) for a recording that conducts by the "
                       "law's conductances, or heat_engines(...) in O.engines and "
                       "start_heat(sids, T) before run()", 2)
        if not heat and T0 is not None:
            T0 = np.asarray(T0, float)
            if T0.shape != (len(self.sids),) or not (np.isfinite(T0) & (T0 > 0)).all():
                self._stop(f"T0 must be {len(self.sids)} finite absolute temperatures > 0 K "
                           f"(one per sphere), got shape {T0.shape} from {T0.min():g} to "
                           f"{T0.max():g} K" if T0.size else "T0 is empty", 2)
        T_t0 = temperatures(self.sids) if heat else T0
        if T_t0 is not None and self.wall is None and not self.uniform_t0 \
                and not has_spread(T_t0):
            self._stop(f"T(t0) is one temperature ({float(np.max(T_t0)):g} K) and no HeatedWall "
                       "heats the bed: the DEM conducts nothing to extrapolate; give start_heat "
                       "a function of the positions (e.g. hot and cold halves), or a wall, or "
                       "Recorder(uniform_t0=True) to record it for `extrapolate run --initial`",
                       2)
        try:
            self.writer = self._open(T_t0, heat)
        except Unstable as e:
            self._stop(e, 1)
        print(f"{self.prefix} {self.size_text()}", flush=True)

        def periods(timing):
            x1, T1 = self._record(timing)
            if save_t1 is not None:
                try:
                    save_state(save_t1, self)
                except (OSError, RuntimeError) as e:      # the recording is worth more
                    print(f"{self.prefix} warning: the state at t1 was not saved to {save_t1} "
                          f"({type(e).__name__}: {e}): the recording goes on without it (no "
                          "twins from t1 of this run)", file=sys.stderr, flush=True)
            if at_t1 is not None:
                at_t1()
                x1 = self.check(positions(self.sids))
            self._reference(timing, x1, T1)
        return self._guarded(periods)

    #: the name the scripts use: the same method
    run = record

    @classmethod
    def twin(cls, state, path, reference_periods, at_t1, recording=None, attrs=None,
             check=finite, prefix="[record]", same_scene=None):
        """A twin of a recording from its scene saved at t1 (`state`, by
        run(save_t1=...)): loads it, calls at_t1(sphere ids) (the
        perturbation), and runs `reference_periods` periods of DEM after t1
        into `path`, which holds them, the recording's particles and root
        attributes, and the recording's id and path (twin_of, twin_of_file:
        by default the recording the state names, or its .partial.h5 while
        its DEM still runs the reference periods), not its recorded periods.
        same_scene: a function of the recording's
        scene attribute (text) that returns why this twin's settings are
        not that scene's, or None (checked before any step).  The heat
        engine's first step after a load
        re-applies its particleT0 to every sphere: that step's conduction is
        done here instead (YADE's law on YADE's interactions of that step,
        the same explicit step), and the spheres' T, k and Cp set back.  A
        stop raises Stopped as :meth:`record`'s does."""
        refuse_overwrite([state], [path, partial_name(path)])
        load_scene(state, "the state at t1")
        try:
            sids = json.loads(O.tags["sphere_ids"])
            recording = recording or O.tags["recording"]
            O.tags["state_of"]
        except KeyError:
            raise ValueError(f"{state}: a scene YADE saved, but not a state at t1 (save_t1=, "
                             "Recorder.run(save_t1=...))") from None
        if not os.path.exists(recording) and os.path.exists(partial_name(recording)):
            recording = partial_name(recording)     # its DEM still runs its reference periods
        if not os.path.exists(recording):
            raise ValueError(f"{state} is the state at t1 of {recording}, which does not exist")
        rec = read_recording(recording, rows=False)
        if rec.T1 is None:
            raise ValueError(f"{recording}: no temperatures (a DEM without a heat engine): "
                             "nothing for a twin to compare")
        dt, tau, x1, T1 = rec.dt, rec.tau, rec.x1, rec.T1
        if O.tags["state_of"] != rec.identity:
            raise ValueError(f"{state} is not the state at t1 of {recording} (another run)")
        why = same_scene and same_scene(rec.scene)
        if why:
            raise ValueError(f"{state} is the state at t1 of {recording}: {why}")
        if not (np.array_equal(positions(sids), x1) and np.array_equal(temperatures(sids), T1)):
            raise ValueError(f"{state}: its positions and temperatures are not {recording}'s at t1")
        after_load()             # the run's wall runners dropped: attached anew below
        wall = json.loads(O.tags["heated_wall"])
        if wall:
            wall = HeatedWall(sids, wall["facets"], wall["temperature"], wall["conductivity"],
                              wall["contacts"], wall.get("every", 1))
        # the recording's pace (which the wall's exchange keeps), not the library's default
        twin = cls(path, sids, round(tau / dt), 1, reference_periods,
                   sample_every=rec.sample_every, law=O.tags["law"],
                   contacts=O.tags["contacts"], wall=wall or None, check=check, attrs=attrs,
                   prefix=prefix)
        return twin._twin_record(recording, at_t1)

    def _twin_record(self, recording, at_t1):
        """The twin's reference periods from the state at t1 loaded (see
        :meth:`twin`); raises Stopped as :meth:`record` does."""
        heat = self._start()
        if heat:
            self._restart_heat()
        refuse_overwrite([recording], [self.path, self.partial])
        at_t1(self.sids)
        self.writer = RecordingWriter.twin_of(recording, self.partial, self.attrs)

        def periods(timing):
            self._reference(timing, self.check(positions(self.sids)), temperatures(self.sids)
                            if heat else None)
        return self._guarded(periods)

    def _start(self):
        """At t0 (or after a load): checks, the wall attached, the spheres
        read; whether a heat engine runs."""
        heat = live_heat_engine() is not None
        why = (threads_refused(heat) or engines_refused() or running_refused()
               or (not heat and dead_heat_engine()))
        if why:
            self._stop(why, 2)
        if self.wall is not None and not self.wall.attached:
            self.wall.attach()
        try:
            self._spheres()
        except ValueError as e:
            self._stop(e, 2)
        return heat

    def _restart_heat(self):
        """A PyRunner just after the heat engine, run once: the spheres'
        temperatures T + dt (sum of H (T_j - T_i)) / C of this step's real
        interactions, and their k and Cp, set back over the engine's first
        step after a load (which conducted nothing from particleT0)."""
        law = "kern" if live_heat_engine().useKernMethod else "yade"
        T, k, cp, n = temperatures(self.sids), self.k.copy(), self.cp.copy(), len(self.sids)
        C = self.mass * cp

        def restart():
            i, j, overlap = self.interactions()
            q = conductance(self.r[i], self.r[j], k[i], k[j], overlap, law) * (T[j] - T[i])
            new = T + O.dt * (np.bincount(i, q, n) - np.bincount(j, q, n)) / C
            for b, t, kk, c in zip(self.sids, new, k, cp):
                st = O.bodies[b].state
                st.temp, st.k, st.Cp = float(t), float(kk), float(c)
        insert_after(runner(restart, "restart_heat", iterPeriod=1, nDo=1, initRun=True),
                     ("ThermalEngine",))

    def _guarded(self, periods):
        """periods(timing) run with the file closed (complete only if it
        returned) and renamed into place; a stop is one line (see run)."""
        base = os.path.getsize(self.partial)
        ok, timing, full = False, {}, []
        t0 = O.time
        old = signal.signal(signal.SIGTERM, _stop_on_sigterm)
        try:
            periods(timing)
            ok = True
        except (KeyboardInterrupt, OSError, RuntimeError) as e:
            if disk_full(e):
                full.append(e)
            elif isinstance(e, OSError):
                raise
            else:
                self._report_stop(e)
        finally:
            signal.signal(signal.SIGTERM, old)
            if not ok and not full:
                with contextlib.suppress(Exception):
                    self.flush()
            try:
                self.writer.close(complete=ok, **{k: np.asarray(v) for k, v in timing.items()})
            except (OSError, RuntimeError) as e:
                if not disk_full(e):
                    raise
                full.append(e)
        if full:
            self._stop_on_full_disk(t0, base)
        if not ok:
            print(f"{self.prefix} wrote {self.partial} (INCOMPLETE)", flush=True)
            raise stopped(self.stop_line, 1)
        os.replace(self.partial, self.path)
        print(f"{self.prefix} wrote {self.path} (complete)", flush=True)
        return self.path

    def size_text(self):
        """What the recording will take on disk, estimated at t0 from the
        contacts now (ROW_BYTES a contact row, WALL_ROW_BYTES a sphere
        touching the wall), the positions and the boundaries, as one line."""
        found = (self.interactions() if self.mode == "interactions" else
                 self.find(positions(self.sids)))
        samples = self.R * self.period_steps // self.sample_every
        n = len(self.sids)
        rows = len(found[0]) * samples * ROW_BYTES
        touching = 0 if self.wall is None else len(self.wall.touching())
        walls = touching * samples * WALL_ROW_BYTES
        # positions in [t0, t1], then every boundary's positions and temperatures
        other = (self.R * self.period_steps // self.position_every * 24
                 + (self.R + self.P + 1) * 32) * n + samples * 8
        wall_text = (f", {touching} spheres on the wall x {samples} samples x "
                     f"{WALL_ROW_BYTES:g} bytes" if self.wall is not None else "")
        return (f"the recording will take about {size_text(rows + walls + other)} "
                f"({len(found[0])} contacts now x {samples} samples of every "
                f"{self.sample_every} step(s) x {ROW_BYTES} bytes{wall_text}, and the "
                "positions): a larger sample_every makes it smaller")

    def _open(self, T0, heat):
        """The recording's writer, with everything known at t0."""
        x0 = self.check(positions(self.sids))
        attrs = {"dt": O.dt, "t0": O.time,
                 "t1": O.time + self.period_steps * self.R * O.dt,
                 "recorded_periods": self.R, "sample_every": self.sample_every,
                 "seconds_until_t0": time.monotonic() - self.made,
                 **self.attrs, "threads": O.numThreads,
                 **({"wall_temperature": self.wall.Tw, "wall_conductivity": self.wall.kw}
                    if self.wall else {}),
                 **({"wall_exchange_every": self.wall.every}
                    if self.wall and self.wall.every > 1 else {}),
                 "engines": json.dumps(engine_settings())}
        return RecordingWriter(self.partial, particles(self.sids, self.r, self.mass, self.material,
                                                       self.k, self.cp),
                               attrs, x0, T0, reference=self.P > 0,
                               dem_temperatures=heat, wall=self.wall is not None,
                               law=self.law)

    def _record(self, timing):
        """[t0, t1]; returns (x1, T1) at t1 (T1 None without a heat engine)."""
        conduction = self.writer.dem_temperatures
        # after the InteractionLoop (and after the wall's flux: its contacts of this step)
        insert_after(runner(self.sample, "recorder_runner", writes=True,
                            iterPeriod=self.sample_every, initRun=True),
                     ("wall_flux", "InteractionLoop"))
        O.engines = O.engines + [runner(self._add_position, "positions_runner", writes=True,
                                        iterPeriod=self.position_every, initRun=True)]
        wall = time.monotonic()
        # the first period conducted again from the samples alone (the dem scheme)
        self.shadow = temperatures(self.sids).copy() if conduction else None
        T0 = self.shadow
        for r in range(1, self.R + 1):
            run_steps("record [t0, t1]" if self.R == 1 else f"record period {r}/{self.R}",
                      self.period_steps, self.prefix)
            if r == 1 and T0 is not None:
                self._check_pace(T0)
            if r < self.R:
                self.writer.add_boundary(O.time, *self.snapshot(conduction))
        timing["seconds_record"] = time.monotonic() - wall
        if self.wall is not None:
            timing["dem_wall_heat"] = self.wall.heat     # J, through the wall over [t0, t1]
        remove(("recorder_runner", "positions_runner"))
        self.flush()
        x1, T1 = self.snapshot(conduction)
        self.writer.set_t1(x1, T1)
        return x1, T1

    def _shadow_step(self, found):
        """The first period's replay from its samples: every sample's
        contacts conduct for sample_every x dt (the replay's dem scheme),
        the wall's rows too."""
        i, j, overlap = found
        T, n = self.shadow, len(self.sids)
        q = conductance(self.r[i], self.r[j], self.k[i], self.k[j], overlap, self.law) \
            * (T[j] - T[i])
        # (bincount of no contacts gives integers: a bed of one sphere)
        flux = (np.bincount(i, q, n) - np.bincount(j, q, n)).astype(float)
        if self.wall is not None:
            rows, H, _ = self.wall.found
            flux[rows] += H * (self.wall.Tw - T[rows])
        T += self.sample_every * O.dt * flux / (self.mass * self.cp)

    def _check_pace(self, T0):
        """At the first recorded boundary: PaceTooCoarse where the samples'
        replay of the period parts from YADE's temperatures by more than
        PACE_TOLERANCE of the bed's range at t0 (what the extrapolation's
        recorded_period_max_error would show)."""
        error = float(np.abs(self.shadow - temperatures(self.sids)).max())
        span = float(np.ptp(T0) if self.wall is None else np.abs(self.wall.Tw - T0).max())
        self.shadow = None
        if error > PACE_TOLERANCE * span:
            self.failure = (f"the contacts sampled every {self.sample_every} DEM steps conduct "
                            f"the first recorded period {error:.3g} K away from YADE's "
                            f"temperatures ({error / span:.1%} of the bed's {span:.3g} K): "
                            "collisions are shorter than the pace; record with a smaller "
                            "sample_every")
            raise PaceTooCoarse(self.failure)
        print(f"{self.prefix} the first period's contacts, sampled every {self.sample_every} "
              f"step(s), conduct within {error:.3g} K of YADE's temperatures "
              f"({error / span:.2%} of the bed's {span:.3g} K)", flush=True)

    def _add_position(self):
        self.position_times.append(O.time)
        self.position_buf.append(positions(self.sids))

    def _reference(self, timing, x1, T1):
        """The full DEM's reference periods after t1, a snapshot at each end."""
        if self.P:
            self.writer.add_reference(O.time, x1, T1)
        for k in range(1, self.P + 1):
            wall = time.monotonic()
            run_steps(f"reference period {k}/{self.P}", self.period_steps, self.prefix)
            timing.setdefault("seconds_reference_periods", []).append(time.monotonic() - wall)
            self.writer.add_reference(O.time, *self.snapshot(self.writer.dem_temperatures))

    # ------------------------------------------------------------ stopping

    def _stop(self, why, status):
        raise stopped(f"{self.prefix} error: {why}", status)

    def _report_stop(self, e):
        """The line of a run stopped by Ctrl-C, SIGTERM, an unstable DEM or an
        error in a PyRunner (YADE's "PyRunner error."; ours are named by the
        recorder), kept in stop_line; the traceback of an error that is not
        ours is printed."""
        why = self.failure or str(e) or ("Ctrl-C" if isinstance(e, KeyboardInterrupt)
                                         else type(e).__name__)
        if isinstance(e, RuntimeError) and not isinstance(e, Unstable) and why is e:
            traceback.print_exc()                # not one of ours: show where
        self.stop_line = (f"{self.prefix} stopped ({why}): {self.partial} keeps every complete "
                          f"sample, complete = false; {self.path} is as it was")

    def _stop_on_full_disk(self, t0, base):
        """The disk filled: the partial recording (unreadable where its last
        writes failed) is removed to give the space back, one line says what
        it needs, as a hard Stopped of status 2 (the process must end by
        os._exit: the HDF5 library still holds the failed file and crashes
        freeing it)."""
        partial, out = self.partial, self.path
        written = os.path.getsize(partial) if os.path.exists(partial) else 0
        done = min(1.0, (O.time - t0) / (self.period_steps * self.R * O.dt))
        # at this pace from the file's size at t0 (`base`, bytes), with [t0, t1] whole
        needs = (f"needs about {size_text(base + (written - base) / done)} for [t0, t1]"
                 if done >= 0.05 else "needs more for [t0, t1]")
        with contextlib.suppress(OSError):
            os.remove(partial)
        folder = os.path.dirname(os.path.abspath(out))
        # the removed file's space comes back when this process ends
        free = shutil.disk_usage(folder).free + written
        raise stopped(f"{self.prefix} error: {out}: the disk is full (No space left on "
                      f"device) at t = {O.time:.4f} s: the recording had reached "
                      f"{size_text(written)} and {needs} (positions and temperatures of the "
                      f"reference periods on top); {folder} has {size_text(free)} free; "
                      f"{partial} removed, {out} is as it was: free some space or write "
                      "elsewhere", 2, hard=True)


def stopped(line, status, hard=False):
    """The :class:`~extrapolate.errors.Stopped` of a run that stops on
    `line`, which is printed on stderr now (where the run stops, caught or
    not); where `hard`, the process is set to end by os._exit with
    `status` when the interpreter exits (the HDF5 library still holds the
    file whose writes failed, and crashes freeing it)."""
    print(line, file=sys.stderr, flush=True)
    if hard:
        atexit.register(_end_hard, status)
    return Stopped(line, status, hard)


def _end_hard(status):
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)


def running_script():
    """[the path of the script YADE runs] (sys.argv[0], under ``yade -x``),
    or [] in an interactive session: an input no output may replace."""
    script = sys.argv[0] if sys.argv else ""
    return [script] if script and os.path.isfile(script) else []


def save_state(path, recorder):
    """The scene now (t1) saved to `path` (a temporary name in its folder,
    then renamed), tagged with what :meth:`Recorder.twin` needs: the
    recording it is the t1 of, the sphere ids, the law, the contacts' source
    and the heated wall."""
    wall = recorder.wall
    O.tags["state_of"] = recorder.writer.f.attrs["recording_id"]
    O.tags["recording"] = os.path.abspath(recorder.path)
    O.tags["sphere_ids"] = json.dumps(recorder.sids)
    O.tags["law"], O.tags["contacts"] = recorder.law, recorder.mode
    O.tags["heated_wall"] = json.dumps(wall and {"facets": wall.facet_ids, "temperature": wall.Tw,
                                                 "conductivity": wall.kw, "contacts": wall.mode,
                                                 "every": wall.every})
    save_scene(path)


def _stop_on_sigterm(signum, frame):
    raise KeyboardInterrupt(f"signal {signum}")
