"""Temperature replay of a collision table (the paper's Algorithm 3).

Every scheme moves heat between the two particles of a row and nothing else,
and writes each exchange as "the energy q (J) leaves one particle and enters
the other", so the sum of C_i T_i is conserved to round-off by construction.
The schemes (``paper``, ``exact``, ``dem``) are the classes below, found by
name in :data:`SCHEMES`.
"""
from __future__ import annotations

import numpy as np

from .jit import njit

#: the dem scheme sub-steps a slot at most this many times; stiffer slots are
#: applied contact by contact with the exact two-body solution
MAX_SUBSTEPS = 64


@njit(nogil=True)
def _pair_weights(C, i, j, h, slots, slot, explicit):
    """Per row, the fractions (alpha, beta) of the difference T_i - T_j that
    leave i and enter j (T_i -= alpha d, T_j += beta d, C_i alpha = C_j beta:
    energy moves, none is made), for a row lasting slots x slot seconds; and
    the number of rows the explicit scheme could not honour (taken exactly
    instead)."""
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
        q = w / (ci + cj)
        alpha[r] = q * cj
        beta[r] = q * ci
    return alpha, beta, fallback


@njit(nogil=True)
def _pairwise(T, i, j, alpha, beta):
    """Sequential pair updates, rows in order."""
    for r in range(len(i)):
        a = i[r]
        b = j[r]
        d = T[a] - T[b]
        T[a] -= alpha[r] * d
        T[b] += beta[r] * d


@njit(nogil=True)
def _jacobi(T, C, i, j, h, start, dt, flux, sumh):
    """All rows of a slot at once (explicit Euler over dt), slot after slot;
    returns the number of sub-stepped slots."""
    substepped = 0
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
                ci = C[i[r:e]]
                cj = C[j[r:e]]
                q = -np.expm1(-h[r:e] * dt * (1.0 / ci + 1.0 / cj)) / (ci + cj)
                _pairwise(T, i[r:e], j[r:e], q * cj, q * ci)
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
                        T[p] += step * flux[p] / C[p]
                        flux[p] = 0.0
        r = e
    return substepped


class Scheme:
    """A replay scheme bound to the particles' heat capacities and the slot.

    Each scheme says which table it needs (:meth:`table_slots`), whether its
    chunks must hold whole slots, which table columns it reads (``columns``),
    prepares a chunk (``row_bytes`` a row in memory) of table rows (dict of
    COLUMNS arrays) once, ``prepare(chunk)``, replays it on T in place,
    ``apply(T, chunk)`` (T (N,) float64 K by recorded place; a raw chunk is
    prepared first), and words what it could not honour (:meth:`warning`).
    Choose one by name with :func:`scheme`.

    heat_capacity : (N,) float, J/K, of the particle in each recorded place.
    slot : float, s, duration of one slot.
    """
    name = ""
    whole_slots = False      # chunks cut only between slots
    uses_max_duration = True     # False: its table is the same whatever the maximum
    unhonoured_what = ""     # what `unhonoured` counts, for the warning
    columns = ("i", "j", "slots", "conductance")     # the table columns it reads
    row_bytes = 24           # memory a prepared row takes

    def __init__(self, heat_capacity, slot):
        C = np.ascontiguousarray(heat_capacity, np.float64)
        if not np.all(np.isfinite(C)) or np.any(C <= 0):
            raise ValueError("heat capacities must be finite and > 0 J/K")
        if not slot > 0:
            raise ValueError(f"slot duration must be > 0 s, got {slot}")
        self.C, self.slot = C, float(slot)
        self.unhonoured = 0       # rows or slots not taken as given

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
        i = np.ascontiguousarray(chunk["i"], np.int32)
        j = np.ascontiguousarray(chunk["j"], np.int32)
        alpha, beta, fallback = _pair_weights(
            self.C, i, j, np.ascontiguousarray(chunk["conductance"], np.float64),
            np.ascontiguousarray(chunk["slots"], np.int32), self.slot, self.explicit)
        self.unhonoured += fallback       # counted once per table
        return (i, j, alpha, beta)

    def apply(self, T, chunk):
        _pairwise(T, *(self.prepare(chunk) if isinstance(chunk, dict) else chunk))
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

    def __init__(self, heat_capacity, slot):
        super().__init__(heat_capacity, slot)
        self._flux = np.zeros(len(self.C))
        self._sumh = np.zeros(len(self.C))

    @staticmethod
    def table_slots(max_slots):
        return 1                          # one-slot rows, whatever is asked

    def prepare(self, chunk):
        if len(chunk["slots"]) and chunk["slots"].max() > 1:
            raise ValueError("the dem scheme replays one-slot rows: build the "
                             "table with max_slots=1")
        return tuple(np.ascontiguousarray(chunk[k], t) for k, t in (
            ("i", np.int32), ("j", np.int32), ("conductance", np.float64), ("start", np.int64)))

    def apply(self, T, chunk):
        i, j, h, start = self.prepare(chunk) if isinstance(chunk, dict) else chunk
        self.unhonoured += _jacobi(T, self.C, i, j, h, start, self.slot, self._flux, self._sumh)
        return T


#: the schemes, by name: the one place a scheme's name is looked up
SCHEMES = {s.name: s for s in (Paper, Exact, Dem)}


def scheme_class(name):
    """The Scheme subclass called `name` (ValueError if there is none)."""
    if name not in SCHEMES:
        raise ValueError(f"unknown scheme {name!r}; choose one of {', '.join(SCHEMES)}")
    return SCHEMES[name]


def scheme(name, heat_capacity, slot) -> Scheme:
    """The scheme called `name`, for these heat capacities (J/K) and slot (s)."""
    return scheme_class(name)(heat_capacity, slot)


def replay(T, heat_capacity, table, slot, name="exact"):
    """Replay a whole in-memory table once on a copy of T with the scheme
    `name`.

    T : (N,) float, K; heat_capacity : (N,) J/K; table : dict of COLUMNS;
    slot : s.  Returns (T_after (N,) float64 K, number of unhonoured rows or
    slots, see :class:`Scheme`).
    """
    rp = scheme(name, heat_capacity, slot)
    out = np.array(T, dtype=np.float64)
    if out.shape != rp.C.shape:
        raise ValueError(f"T has shape {out.shape}, heat capacities {rp.C.shape}")
    rp.apply(out, table)
    return out, rp.unhonoured
