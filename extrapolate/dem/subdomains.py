"""Record a drum run on YADE's MPI (``yade.mpy``): a part per rank, merged.

Run under ``mpiexec -n K yade -n -x SCRIPT`` (K >= 2): rank 0, YADE's
master, keeps the walls (the facets and their RotationEngine); the spheres
are cut into K - 1 slabs along the drum's axis, one per worker.  Each
worker samples, in a PyRunner after the InteractionLoop every
`sample_every` steps, the contacts of its spheres from positions (its own
spheres and the other workers' spheres whose states it receives: mpy's
``mirrorIntersections``) and keeps the ones it owns (both spheres its own,
or the other in a higher slab): each contact is written once, by one rank.
Parts and merge: :mod:`extrapolate.files.parts`.

Mechanics only: the heat engine is not run (its conduction is done by the
extrapolation from the recorded overlaps), so the recording carries T(t0)
and no T(t1).  What mpy needs here (measured, docs/results.md): its
``ERASE_REMOTE`` set False (with its default, spheres leave the drum); rank
0's walls moved in each worker (mpy's workers leave them standing); and t0
`lead_steps` after the split, which renews the contacts across ranks.  On
this machine's two cores, two workers are x1.10 faster than one process at
20,000 spheres, one worker x1.51 slower.
"""
from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
import uuid

import numpy as np
from yade import O, Quaternion

from ..files.parts import PartWriter, merge, write_head
from ..method.conductance import LAWS
from .bodies import check_ids, particles, positions, sphere_data
from .contacts import ContactFinder, stacked
from .decomposition import owned, slabs
from .engines import engine_settings, insert_after, live_heat_engine, runner
from .recorder import FLUSH_SECONDS, checked_attrs, finite, per_sphere, whole

def stop_lines(prefix, path):
    """From now until the process ends, a SIGINT, SIGTERM or SIGHUP ends
    this MPI rank at once with one line of the project's on stderr (the
    signal, the rank, what is left on disk), status 130 or 128 + the
    signal.  YADE steps the DEM in C++ while the main thread waits, so a
    Python handler would run only when the step loop returns, after mpiexec
    has killed the ranks: the signal is read from the interpreter's wakeup
    fd by a thread of its own instead.  Once per process (the first
    prefix and path are said)."""
    global _watched
    if _watched:
        return
    _watched = True
    r, w = os.pipe()
    os.set_blocking(w, False)
    signal.set_wakeup_fd(w)
    for s in STOPS:
        signal.signal(s, lambda signum, frame: None)      # the wakeup fd tells the thread

    def watch():
        signum = os.read(r, 1)[0]
        rank = os.environ.get("OMPI_COMM_WORLD_RANK", "?")
        what = ("interrupted (Ctrl-C)" if signum == signal.SIGINT else
                f"stopped by {signal.Signals(signum).name}")
        print(f"{prefix} {what} on rank {rank}: the complete parts stay on disk, {path} is as "
              "it was", file=sys.stderr, flush=True)
        # the first rank to end makes mpiexec kill the others: give them the
        # time to say theirs (on a busy machine one rank's line was lost)
        time.sleep(SAY_SECONDS)
        os._exit(130 if signum == signal.SIGINT else 128 + signum)
    threading.Thread(target=watch, name="stop-lines", daemon=True).start()


#: seconds a stopped rank waits, its line said, before it ends (:func:`stop_lines`)
SAY_SECONDS = 2.0
#: the signals that stop a rank (:func:`stop_lines`)
STOPS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
_watched = False

#: DEM steps run on MPI before t0: the split's loss of contact histories
#: (a one-step shear spike, then a kick) falls before the recording
LEAD_STEPS = 200


class SubdomainRecorder:
    """Records R periods of the running scene from t0 (the call of
    :meth:`run`) on YADE's MPI into `path` (docs/data-contract.md): every
    rank makes one, with the same arguments.

    Parameters
    ----------
    path : the recording (.h5), merged from OUT.part-k.h5 by rank 0 at t1.
    sids : the spheres' body ids (consecutive).
    period_steps, recorded_periods : DEM steps of one period, and R.
    sample_every, position_every : DEM steps between contact samples, and
        between position samples (a multiple of sample_every).
    law : the conductance law of the recorded conductances, "yade" or "kern".
    conductivity, specific_heat : W/(m K), J/(kg K), a value or one per sphere.
    check : a function of a worker's positions (n, 3) that returns them or
        raises (default: finite).
    attrs : more root attributes of the recording.
    lead_steps : DEM steps from the call of :meth:`run` to t0, on MPI (the
        split's kick before the recording).
    """

    def __init__(self, path, sids, period_steps, recorded_periods=1, sample_every=1,
                 position_every=200, law="yade", conductivity=None, specific_heat=None,
                 check=finite, attrs=None, lead_steps=LEAD_STEPS, prefix="[record]"):
        for name, v in (("period_steps", period_steps), ("recorded_periods", recorded_periods),
                        ("sample_every", sample_every), ("position_every", position_every),
                        ("lead_steps", lead_steps)):
            whole(name, v, 1)
        if position_every % sample_every:
            raise ValueError(f"position_every ({position_every}) must be a multiple of "
                             f"sample_every ({sample_every}) under MPI: the positions are "
                             "taken with the contacts")
        if law not in LAWS:
            raise ValueError(f"unknown conductance law {law!r}; choose one of {', '.join(LAWS)}")
        if conductivity is None or specific_heat is None:
            raise ValueError("give conductivity (W/(m K)) and specific_heat (J/(kg K)): "
                             "no heat engine runs under MPI")
        if live_heat_engine() is not None:
            raise ValueError("a heat engine runs: under MPI the DEM records mechanics only "
                             "(leave the effect conduction out; the extrapolation conducts "
                             "from the recorded overlaps)")
        self.path, self.sids = path, check_ids(sids)
        per_sphere("conductivity", conductivity, len(self.sids))
        per_sphere("specific_heat", specific_heat, len(self.sids))
        self.period_steps, self.R = int(period_steps), int(recorded_periods)
        self.sample_every, self.position_every = int(sample_every), int(position_every)
        self.law, self.check, self.prefix = law, check, prefix
        self.attrs = checked_attrs(attrs)
        n = len(self.sids)
        self.k = np.broadcast_to(np.asarray(conductivity, float), (n,)).copy()
        self.cp = np.broadcast_to(np.asarray(specific_heat, float), (n,)).copy()
        self.lead_steps = int(lead_steps)
        self.engines = engine_settings()                # before mpy adds its own
        self.made = time.monotonic()
        stop_lines(self.prefix, self.path)          # a signal: one line, at once, on every rank

    def run(self, T0):
        """Record [t0, t1]: t0 is `lead_steps` from now.  T0: a function of
        the bed's positions at t0 (N, 3) m that returns its temperatures
        (N,) K.  Rank 0 merges the parts into `path` and every rank ends its
        process: status 0, or 1 after one line if any rank failed (the
        others are stopped by MPI_Abort; the complete parts stay on disk)."""
        from yade import mpy
        mpy.VERBOSE_OUTPUT, mpy.ERASE_REMOTE = False, False
        mpy.configure()
        self.rank, self.size = mpy.rank, mpy.numThreads
        try:
            if self.size < 2:
                raise ValueError("one MPI rank: run under mpiexec -n K with K >= 2 (rank 0 "
                                 "keeps the walls, K - 1 workers the spheres)")
            self._record(mpy, T0)
            mpy.comm.Barrier()
            if self.rank == 0:
                wall = time.monotonic()
                merge(self.path)
                print(f"{self.prefix} merged {self.size - 1} parts into {self.path} in "
                      f"{time.monotonic() - wall:.1f} s (complete)", flush=True)
            mpy.comm.Barrier()
        except BaseException as e:                 # noqa: B902 - every rank must stop
            print(f"{self.prefix} error: {type(e).__name__}: {e} on rank {self.rank}: the "
                  f"complete parts stay on disk, {self.path} is as it was", file=sys.stderr,
                  flush=True)
            sys.stdout.flush()
            mpy.comm.Abort(1)
        sys.stdout.flush()
        mpy.MPI.Finalize()
        os._exit(0)              # YADE's exit would call MPI after its finalisation

    def _record(self, mpy, T0):
        # the whole bed, before the split: slabs, and the particles
        self.sub = slabs(positions(self.sids), self.size - 1)
        for b, s in zip(self.sids, self.sub):
            O.bodies[b].subdomain = int(s)
        self.r, mass, material = sphere_data(self.sids)
        self.local = np.flatnonzero(self.sub == self.rank)
        self.walls = [b.id for b in O.bodies if b.subdomain == 0 and not b.isSubdomain]
        self.writer, self.it0 = None, None
        insert_after(runner(self._sample, "mpi_recorder", iterPeriod=1), ("InteractionLoop",))
        insert_after(runner(self._move_walls, "mpi_walls", iterPeriod=1), ("NewtonIntegrator",))
        # the split: mpy makes anew every contact of a sphere with another
        # rank's body (a wall, a sphere of the next slab), losing its
        # history (Mindlin's shear, rolling): a kick to those spheres, here
        # before t0
        if self.rank == 0:
            print(f"{self.prefix} the split into {self.size - 1} slabs: {self.lead_steps} "
                  "steps before t0", flush=True)
        mpy.mpirun(self.lead_steps)
        run = mpy.comm.bcast(uuid.uuid4().hex if self.rank == 0 else None, root=0)
        x = self.check(self._local_positions()) if self.rank else np.zeros((0, 3))
        gathered = mpy.comm.gather((self.local, x), root=0)
        if self.rank == 0:                               # t0
            x0 = np.empty((len(self.sids), 3))
            for loc, xl in gathered:
                x0[loc] = xl
            attrs = {"dt": O.dt, "t0": O.time,
                     "t1": O.time + self.period_steps * self.R * O.dt,
                     "recorded_periods": self.R, "sample_every": self.sample_every,
                     "seconds_until_t0": time.monotonic() - self.made, **self.attrs,
                     "threads": O.numThreads, "mpi_ranks": self.size,
                     "mpi_lead_steps": self.lead_steps, "engines": json.dumps(self.engines)}
            write_head(self.path, self.size,
                       particles(self.sids, self.r, mass, material, self.k, self.cp),
                       attrs, x0, T0(x0), self.law, run)
        else:
            self.writer = PartWriter(self.path, self.rank, self.size, self.local, run)
        self.buf, self.times, self.count, self.it0 = [], [], 0, O.iter
        self.last_flush = time.monotonic()
        start = time.monotonic()
        for r in range(1, self.R + 1):
            mpy.mpirun(self.period_steps)
            if self.writer is not None:
                self._flush()
                x = self.check(self._local_positions())
                if r < self.R:
                    self.writer.add_position("boundaries", O.time, x)
                else:
                    self.writer.set_t1(x)
            if self.rank == 0:
                print(f"{self.prefix} recorded period {r}/{self.R} on {self.size - 1} workers: "
                      f"t = {O.time:.4f} s, {time.monotonic() - start:.1f} s", flush=True)
        if self.writer is not None:
            self.writer.f.attrs["seconds_record"] = time.monotonic() - start
            self.writer.close(True)

    def _move_walls(self):
        """The rank-0 bodies (the walls) a worker holds moved as rank 0's
        NewtonIntegrator moves them: mpy's workers integrate their own
        bodies only and receive no states from rank 0 (its
        MASTER_UPDATE_STATES = True deadlocks at its barrier), so the shell
        would stand still in them, turning only its surface velocity (set by
        the RotationEngine every rank runs).  Checked: the facets' positions
        equal rank 0's, their orientations to 3e-16 rad, after 400 steps."""
        if self.rank == 0:
            return
        dt = O.dt
        for i in self.walls:
            b = O.bodies[i]
            if b is None:                           # not near this worker's spheres
                continue
            st = b.state
            st.pos = st.pos + st.vel * dt
            w = st.angVel.norm()
            if w > 0:
                q = Quaternion(st.angVel / w, w * dt) * st.ori
                q.normalize()
                st.ori = q

    def _local_positions(self):
        s0 = self.sids[0]
        return np.array([O.bodies[s0 + int(p)].state.pos for p in self.local])

    def _sample(self):
        """This worker's contacts now (after the InteractionLoop) every
        sample_every steps from t0, and every position_every steps its
        spheres' positions."""
        if self.writer is None or (O.iter - self.it0) % self.sample_every:
            return
        s0, n = self.sids[0], len(self.sids)
        mirror = np.fromiter((b for ids in O.subD.mirrorIntersections for b in ids), int) - s0
        seen = np.union1d(self.local, mirror[(mirror >= 0) & (mirror < n)])
        x = np.array([O.bodies[s0 + int(p)].state.pos for p in seen]).reshape(-1, 3)
        i, j, overlap = ContactFinder(self.r[seen])(x)
        a, b = seen[i], seen[j]                      # a < b: `seen` is sorted
        own = owned(self.sub, a, b, self.rank)
        self.buf.append((a[own], b[own], overlap[own]))
        self.times.append(O.time)
        if (O.iter - self.it0) % self.position_every == 0:
            mine = np.isin(seen, self.local)
            self.writer.add_position("positions", O.time, self.check(x[mine]))
        if time.monotonic() - self.last_flush > FLUSH_SECONDS:
            self._flush()

    def _flush(self):
        if self.times:
            self.writer.add_samples(np.array(self.times), *stacked(self.buf, self.count))
            self.count += len(self.times)
        self.buf, self.times = [], []
        self.last_flush = time.monotonic()


