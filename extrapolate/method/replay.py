"""Temperature replay of a collision table (the paper's Algorithm 3).

Every scheme moves heat between the two particles of a row and nothing else,
and writes each exchange as "the energy q (J) leaves one particle and enters
the other", so the sum of C_i T_i is conserved to round-off by construction.
A heated (or cooled) wall is one more node, index N, of fixed temperature
T_w and infinite heat capacity: its rows (i, N) move heat between particle i
and the wall only, and the heat that entered through it is counted
(``Scheme.wall_heat``), so that the change of sum C_i T_i equals it to
round-off.  The schemes (``paper``, ``exact``, ``dem``) are the classes
below, found by name in :data:`SCHEMES`.
"""
from __future__ import annotations

import numpy as np

from .jit import njit

#: the dem scheme sub-steps a slot at most this many times; stiffer slots are
#: applied contact by contact with the exact two-body solution
MAX_SUBSTEPS = 64


@njit(nogil=True)
def _row_weights(ci, cj, w):
    """(alpha, beta) of a row whose difference T_i - T_j falls by the
    fraction w: T_i -= alpha d and T_j += beta d, C_i alpha = C_j beta
    (energy moves, none is made).  Against the wall (cj infinite) T_w does
    not move: beta is then the energy per kelvin of difference, C_i alpha
    (J/K), that leaves i into the wall."""
    if cj == np.inf:
        return w, ci * w
    q = w / (ci + cj)
    return q * cj, q * ci


@njit(nogil=True)
def _pair_weights(C, i, j, h, slots, slot, explicit):
    """Per row, the weights (alpha, beta) of :func:`_row_weights` for a row
    lasting slots x slot seconds; and the number of rows the explicit
    scheme could not honour (taken exactly instead)."""
    n = len(i)
    alpha = np.empty(n)
    beta = np.empty(n)
    fallback = 0
    for r in range(n):
        ci = C[i[r]]
        cj = C[j[r]]
        x = h[r] * (slots[r] * slot) * (1.0 / ci + 1.0 / cj)
        if explicit and x <= 1.0:
            w = x                      # explicit Euler: 1 - (1 - x)
        else:
            w = -np.expm1(-x)          # exact: 1 - exp(-x)
            if explicit:
                fallback += 1
        alpha[r], beta[r] = _row_weights(ci, cj, w)
    return alpha, beta, fallback


@njit(nogil=True, inline="always")
def _exchange(T, a, b, alpha, beta, wall):
    """One row's update: T_a -= alpha d, T_b += beta d (d = T_a - T_b); the
    node `wall` keeps its temperature.  Returns the heat that entered
    through the wall, J (0 for a row between particles)."""
    d = T[a] - T[b]
    T[a] -= alpha * d
    if b == wall:
        return -beta * d
    T[b] += beta * d
    return 0.0


@njit(nogil=True)
def pairwise_updates(T, i, j, alpha, beta, wall):
    """Sequential pair updates, rows in order; node `wall` (-1: none) keeps
    its temperature.  Returns the heat that entered through the wall, J."""
    heat = 0.0
    for r in range(len(i)):
        heat += _exchange(T, i[r], j[r], alpha[r], beta[r], wall)
    return heat


@njit(nogil=True)
def _jacobi(T, C, i, j, h, start, dt, flux, sumh, wall):
    """All rows of a slot at once (explicit Euler over dt), slot after slot;
    node `wall` (-1: none, else C[wall] is infinite) keeps its temperature.
    Returns (the number of sub-stepped slots, the heat that entered through
    the wall, J)."""
    substepped = 0
    heat = 0.0
    n_rows = len(i)
    r = 0
    while r < n_rows:
        e = r
        while e < n_rows and start[e] == start[r]:
            e += 1
        worst = 0.0
        for k in range(r, e):
            sumh[i[k]] += h[k]
            sumh[j[k]] += h[k]
        for k in range(r, e):
            for p in (i[k], j[k]):
                if sumh[p] > 0.0:
                    worst = max(worst, dt * sumh[p] / C[p])
                    sumh[p] = 0.0
        n_sub = 1
        if worst > 1.0:
            substepped += 1
            if worst > MAX_SUBSTEPS:
                # stiffer than sub-stepping can afford: each contact of the
                # slot as the exact two-body solution over dt
                for k in range(r, e):
                    ci = C[i[k]]
                    cj = C[j[k]]
                    al, be = _row_weights(ci, cj, -np.expm1(-h[k] * dt * (1.0 / ci + 1.0 / cj)))
                    heat += _exchange(T, i[k], j[k], al, be, wall)
                r = e
                continue
            n_sub = int(np.ceil(worst))
        step = dt / n_sub
        for _ in range(n_sub):
            for k in range(r, e):
                f = h[k] * (T[j[k]] - T[i[k]])     # W, into i
                flux[i[k]] += f
                flux[j[k]] -= f
            for k in range(r, e):
                for p in (i[k], j[k]):
                    if flux[p] != 0.0:
                        if p == wall:
                            heat -= step * flux[p]
                        else:
                            T[p] += step * flux[p] / C[p]
                        flux[p] = 0.0
        r = e
    return substepped, heat


class Scheme:
    """A replay scheme bound to the particles' heat capacities, the slot and
    the wall.

    Each scheme says which table it needs (:meth:`table_slots`), whether its
    chunks must hold whole slots, which table columns it reads (``columns``),
    prepares a chunk (``row_bytes`` a row in memory) of table rows (dict of
    COLUMNS arrays) once, ``prepare(chunk)``, replays it on T in place,
    ``apply(T, chunk)`` (T float64 K by recorded place, from
    :meth:`with_wall`; a raw chunk is prepared first), and words what it
    could not honour (:meth:`warning`).  Choose one by name with
    :func:`scheme`.

    heat_capacity : (N,) float, J/K, of the particle in each recorded place.
    slot : float, s, duration of one slot.
    wall_temperature : K, of the wall node N that rows (i, N) exchange heat
        with (None: no wall; such rows are refused).  ``wall_heat`` adds up
        the heat that entered through it, J.
    """
    name = ""
    whole_slots = False      # chunks cut only between slots
    uses_max_duration = True     # False: its table is the same whatever the maximum
    unhonoured_what = ""     # what `unhonoured` counts, for the warning
    columns = ("i", "j", "slots", "conductance")     # the table columns it reads
    row_bytes = 24           # memory a prepared row takes

    def __init__(self, heat_capacity, slot, wall_temperature=None):
        C = np.ascontiguousarray(heat_capacity, np.float64)
        if not np.all(np.isfinite(C)) or np.any(C <= 0):
            raise ValueError("heat capacities must be finite and > 0 J/K")
        if not slot > 0:
            raise ValueError(f"slot duration must be > 0 s, got {slot}")
        if wall_temperature is not None and not np.isfinite(wall_temperature):
            raise ValueError(f"wall temperature must be finite (K), got {wall_temperature}")
        self.n, self.slot = len(C), float(slot)
        self.wall_temperature = None if wall_temperature is None else float(wall_temperature)
        self.wall = -1 if wall_temperature is None else self.n     # the wall's node
        # with a wall, node N: infinite heat capacity
        self.C = C if self.wall < 0 else np.append(C, np.inf)
        self.unhonoured = 0       # rows or slots not taken as given
        self.wall_heat = 0.0      # J, through the wall, over every apply

    def with_wall(self, T):
        """A float64 copy of T (N,) K, with the wall's node after it if
        there is a wall: the array :meth:`apply` works on."""
        T = np.asarray(T, np.float64)
        if T.shape != (self.n,):
            raise ValueError(f"T has shape {T.shape}, heat capacities ({self.n},)")
        return T.copy() if self.wall < 0 else np.append(T, self.wall_temperature)

    def replay(self, T, chunks):
        """One pass of `chunks` (a table: a TableStore, or a list of raw or
        prepared chunks) on a copy of T (N,) K, by recorded place; the heat
        through the wall adds to ``wall_heat``.  Returns T after, (N,) K."""
        T = self.with_wall(T)
        for chunk in chunks:
            self.apply(T, chunk)
        return T[:self.n]

    def _indices(self, chunk):
        i = np.ascontiguousarray(chunk["i"], np.int32)
        j = np.ascontiguousarray(chunk["j"], np.int32)
        if len(j) and j.max() >= len(self.C):
            raise ValueError(f"table rows with j = {j.max()} >= {len(self.C)}: "
                             + ("rows against a wall need its temperature" if self.wall < 0
                                else "past the wall's node"))
        return i, j

    @staticmethod
    def table_slots(max_slots):
        """Longest piece, in slots, of the table this scheme replays when
        asked for pieces of at most max_slots (None: whole collisions)."""
        return max_slots

    def warning(self):
        """What was not taken as given, in words, or None."""
        if not self.unhonoured:
            return None
        return (f"scheme {self.name}: {self.unhonoured} {self.unhonoured_what} "
                "(of one pass over the table)")


class _Pairwise(Scheme):
    """One collision at a time, in order of appearance: each row moves the
    fractions (alpha, beta) of its pair's difference."""
    explicit = False

    def prepare(self, chunk):
        i, j = self._indices(chunk)
        alpha, beta, fallback = _pair_weights(
            self.C, i, j, np.ascontiguousarray(chunk["conductance"], np.float64),
            np.ascontiguousarray(chunk["slots"], np.int32), self.slot, self.explicit)
        self.unhonoured += fallback       # counted once per table
        return (i, j, alpha, beta)

    def apply(self, T, chunk):
        self.wall_heat += pairwise_updates(T, *(self.prepare(chunk) if isinstance(chunk, dict)
                                         else chunk), self.wall)
        return T


class Paper(_Pairwise):
    """Eqs. 7-8: explicit, one collision at a time in order of appearance,
    one step of the collision's duration m.  Where m H (1/C_i + 1/C_j) > 1
    the explicit step would overshoot (the paper's CFL condition): such rows
    are applied with the exact two-body solution instead, and counted."""
    name = "paper"
    explicit = True
    unhonoured_what = ("collisions broke the explicit limit m H (1/Ci + 1/Cj) <= 1 and were "
                       "applied exactly")


class Exact(_Pairwise):
    """One collision at a time, each as the exact solution of the isolated
    pair: the difference decays by exp(-m H (1/C_i + 1/C_j)); it can neither
    overshoot nor go unstable, whatever the duration."""
    name = "exact"


class Dem(Scheme):
    """The DEM engine's own scheme (YADE's ThermalEngine): explicit Euler,
    all contacts of one sample at once, on a table of one-slot rows.  A
    slot whose explicit step would break the maximum principle (dt sum_j
    H_ij / C_i > 1 for some i) is sub-stepped, and counted; one that would
    need more than MAX_SUBSTEPS sub-steps is applied contact by contact with
    the exact two-body solution instead (also counted)."""
    name = "dem"
    whole_slots = True
    uses_max_duration = False
    unhonoured_what = "slots were sub-stepped"
    columns = ("i", "j", "start", "slots", "conductance")

    def __init__(self, heat_capacity, slot, wall_temperature=None):
        super().__init__(heat_capacity, slot, wall_temperature)
        self._flux = np.zeros(len(self.C))
        self._sumh = np.zeros(len(self.C))

    @staticmethod
    def table_slots(max_slots):
        return 1                          # one-slot rows, whatever is asked

    def prepare(self, chunk):
        if len(chunk["slots"]) and chunk["slots"].max() > 1:
            raise ValueError("the dem scheme replays one-slot rows: build the "
                             "table with max_slots=1")
        i, j = self._indices(chunk)
        return (i, j, np.ascontiguousarray(chunk["conductance"], np.float64),
                np.ascontiguousarray(chunk["start"], np.int64))

    def apply(self, T, chunk):
        i, j, h, start = self.prepare(chunk) if isinstance(chunk, dict) else chunk
        sub, heat = _jacobi(T, self.C, i, j, h, start, self.slot, self._flux, self._sumh,
                            self.wall)
        self.unhonoured += sub
        self.wall_heat += heat
        return T


#: the schemes, by name: the one place a scheme's name is looked up
SCHEMES = {s.name: s for s in (Paper, Exact, Dem)}


def scheme_class(name):
    """The Scheme subclass called `name` (ValueError if there is none)."""
    if name not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; choose one of {', '.join(SCHEMES)}")
    return SCHEMES[name]


def scheme(name, heat_capacity, slot, wall_temperature=None) -> Scheme:
    """The scheme called `name`, for these heat capacities (J/K), slot (s)
    and wall temperature (K; None: no wall)."""
    return scheme_class(name)(heat_capacity, slot, wall_temperature)


def replay(T, heat_capacity, table, slot, name="exact", wall_temperature=None):
    """Replay a whole in-memory table once on a copy of T with the scheme
    `name`.

    T : (N,) float, K; heat_capacity : (N,) J/K; table : dict of COLUMNS
    (rows with j = N exchange with the wall); slot : s; wall_temperature :
    K.  Returns (T_after (N,) float64 K, the Scheme after the pass: its
    ``unhonoured`` rows or slots and the heat through the wall, J,
    ``wall_heat``).
    """
    rp = scheme(name, heat_capacity, slot, wall_temperature)
    return rp.replay(T, [table]), rp
