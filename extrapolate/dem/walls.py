"""Heat exchanged between the spheres and facets held at a temperature.

YADE's heat engine conducts between spheres only (facets are adiabatic).
:class:`HeatedWall` adds the exchange of each sphere touching one of a set
of facets with a wall held at T_w (infinite heat capacity), with the law
against a body of infinite radius (2 (k + k_w) r), in the engine's explicit
step: the flux is computed from the step's temperatures before the engine
runs (after the InteractionLoop) and added after it.  Every step (every=1),
T(n+1) = T(n) + dt (sphere fluxes + wall fluxes)(T(n)) / C, the replay's
dem scheme with the wall's rows; or once every `every` steps, with a heat
step of every x dt: the pace of a recorder sampling every `every` steps,
whose wall rows are then the exchanges the DEM applied, each over its slot.
"""
from __future__ import annotations

import math

import numpy as np
from yade import O

from ..errors import RecorderMismatch, refusing
from ..method.conductance import wall_conductance
from .bodies import check_ids, one_number, positions
from .engines import insert_after, runner
from .wall_contacts import ShellContacts

#: how wall contacts are found
CONTACTS = ("positions", "interactions")


class HeatedWall:
    """The facets `facet_ids` held at `temperature` (K), of conductivity
    `conductivity` (W/(m K)), exchanging heat with the spheres `sids`.

    contacts: "positions" (compiled, from the centres and the facets'
    rotation; for facets that turn rigidly about the z axis, as a drum's
    shell: checked against YADE's interactions by the recorder) or
    "interactions" (YADE's own sphere-facet interactions: any facets, any
    motion).  every: DEM steps between exchanges, each of
    every x dt; by default (None) the pace of the Recorder it is given to
    (its sample_every: each exchange is a Python call, which every step
    makes a small drum's DEM several times slower), or every step where it
    is attached without one.  :meth:`attach`
    it at t0, after :func:`~extrapolate.dem.start_heat` (the Recorder
    attaches its wall).  ``heat``: J through the wall since it was attached.
    """

    @refusing
    def __init__(self, sids, facet_ids, temperature, conductivity, contacts="positions",
                 every=None):
        if contacts not in CONTACTS:
            raise ValueError(f"contacts must be one of {', '.join(CONTACTS)}, got {contacts!r}")
        temperature = one_number("the wall temperature (absolute)", temperature, "K")
        conductivity = one_number("the wall conductivity", conductivity, "W/(m K)", strict=False)
        if every is not None and (isinstance(every, bool) or not isinstance(
                every, (int, float, np.integer, np.floating)) or not np.isfinite(every)
                or int(every) != every or every < 1):
            raise ValueError(f"every must be a whole number of DEM steps >= 1 (or None: the "
                             f"recorder's sample_every), got {every!r}")
        self.every = None if every is None else int(every)
        self.sids = check_ids(sids)
        self.Tw, self.kw, self.mode = float(temperature), float(conductivity), contacts
        self.facet_ids = [int(f) for f in facet_ids]
        if not self.facet_ids:
            raise ValueError("no facet ids given")
        for f in self.facet_ids:
            b = O.bodies[f] if 0 <= f < len(O.bodies) else None
            if b is None or type(b.shape).__name__ != "Facet":
                raise ValueError(f"body {f} is not a facet")
        self.attached = False

    def attach(self):
        """From now (the heat engine started): the spheres' radius,
        conductivity and heat capacity read from YADE, the facets' frame
        taken as it is, and two PyRunners into O.engines: the flux after the
        InteractionLoop, its addition after the heat engine (once)."""
        if self.attached:
            return self
        if self.every is None:                   # attached by itself: every step
            self.every = 1
        bodies = [O.bodies[i] for i in self.sids]
        self.r = np.array([b.shape.radius for b in bodies])
        self.k = np.array([b.state.k for b in bodies])
        self.states = [b.state for b in bodies]      # read and written every step
        self.C = np.array([st.mass * st.Cp for st in self.states])
        # a sphere touches two facets at most: their exchange must not overshoot T_w
        most = 2 * self.every * O.dt * wall_conductance(self.r, self.k, self.kw, 0.0) / self.C
        if most.max() > 1:
            raise ValueError(f"a heat step of {self.every} x {O.dt:.3g} s against the wall "
                             f"overshoots its temperature (every x dt x 2 H_wall / C = "
                             f"{most.max():.3g} > 1): exchange more often (every)")
        facets = [(f, np.array([b.state.pos + b.state.ori * u for u in b.shape.vertices]))
                  for f, b in ((f, O.bodies[f]) for f in self.facet_ids)]
        self.ref = O.bodies[facets[0][0]]
        self.ori0 = self.ref.state.ori            # the facets' frame: as it is now
        if self.mode == "positions":
            self.find = ShellContacts(np.array([v for _, v in facets]), self.r)
            # facet body id of each of the finder's facets (numbered by angle)
            angle = [math.atan2(*v.mean(axis=0)[[1, 0]]) for _, v in facets]
            self.facet_id = np.array([facets[k][0] for k in np.argsort(angle)])
        else:
            self.facet_id = np.array([f for f, _ in facets])
        self.heat, self.q, self.attached = 0.0, None, True
        insert_after(runner(self.apply, "wall_apply", iterPeriod=self.every, initRun=True),
                     ("ThermalEngine",))
        insert_after(runner(self.flux, "wall_flux", iterPeriod=self.every, initRun=True),
                     ("InteractionLoop",))
        return self

    def rotation(self):
        """(3, 3): the facets' rotation since this object was made."""
        m = (self.ref.state.ori * self.ori0.conjugate()).toRotationMatrix()
        return np.array([[m[r, c] for c in range(3)] for r in range(3)])

    def _contacts(self):
        """(sphere index, facet index, overlap m), sorted by sphere."""
        if self.mode == "positions":
            return self.find(self.x, self.rotation())
        i, f, o = yade_wall_contacts(self.sids, self.facet_id)
        order = np.lexsort((f, i))
        return i[order], f[order], o[order]

    def touching(self):
        """The indices of the spheres touching the wall now (their positions
        read now)."""
        self.x = positions(self.sids)
        return np.unique(self._contacts()[0])

    def flux(self):
        """After the InteractionLoop, before the heat engine: this step's
        wall contacts and the heat each sphere gets over every x dt, J."""
        self.x = positions(self.sids)            # this step's, for the recorder too
        i, facet, overlap = self.contacts = self._contacts()
        h = wall_conductance(self.r[i], self.k[i], self.kw, overlap)
        # one row per sphere: parallel contacts with the same wall add up
        rows, at = np.unique(i, return_index=True)
        H = np.add.reduceat(h, at) if len(i) else np.zeros(0)
        self.found = (rows, H, np.maximum.reduceat(overlap, at) if len(i) else np.zeros(0))
        states = self.states
        T = np.array([states[k].temp for k in rows.tolist()])
        q = self.every * O.dt * H * (self.Tw - T)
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
        real sphere-facet interactions with these facets (overlaps to 1e-12 m)."""
        if self.mode == "interactions":
            return
        i, facet, overlap = self.contacts
        ours = sorted(zip(i.tolist(), self.facet_id[facet].tolist(), overlap.tolist()))
        a, b, o = yade_wall_contacts(self.sids, self.facet_id)
        got = sorted(zip(a.tolist(), self.facet_id[b].tolist(), o.tolist()))
        if [g[:2] for g in got] != [c[:2] for c in ours] or not np.allclose(
                [g[2] for g in got], [c[2] for c in ours], rtol=0, atol=1e-12):
            raise RecorderMismatch(f"at t = {O.time:.6f} s the {len(ours)} wall contacts found "
                                   f"from positions are not YADE's {len(got)} real sphere-facet "
                                   "interactions with the heated facets")


def yade_wall_contacts(sids, facet_id):
    """YADE's real sphere-facet interactions with the facets facet_id:
    (sphere index, index into facet_id, overlap m)."""
    where = {int(f): k for k, f in enumerate(facet_id)}
    first, n = sids[0], len(sids)
    rows = []
    for I in O.interactions.all(True):
        a, b = I.id1, I.id2
        if a in where and 0 <= b - first < n:
            rows.append((b - first, where[a], I.geom.penetrationDepth))
        elif b in where and 0 <= a - first < n:
            rows.append((a - first, where[b], I.geom.penetrationDepth))
    rows = np.array(rows, float).reshape(-1, 3)
    return rows[:, 0].astype(np.int64), rows[:, 1].astype(np.int64), rows[:, 2]


def shell_facets():
    """Body ids of the facets that span a length along z (a drum's shell
    about the z axis, not its flat end caps)."""
    ids = []
    for b in O.bodies:
        if type(b.shape).__name__ == "Facet":
            z = [(b.state.pos + b.state.ori * u)[2] for u in b.shape.vertices]
            if max(z) - min(z) > 1e-9:
                ids.append(b.id)
    return ids
