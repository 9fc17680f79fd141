"""Temperature replay of a collision table (the paper's Algorithm 3).

Every scheme moves heat between the two particles of a row and nothing else,
and writes each exchange as "the energy q (J) leaves one particle and enters
the other", so the sum of C_i T_i is conserved to round-off by construction.

Schemes, by name:

``paper``
    Eqs. 7-8: explicit, one collision at a time in order of appearance, with
    a single step equal to the collision's duration m.  Where m H (1/C_i +
    1/C_j) > 1 the explicit step would overshoot (the paper's CFL condition);
    such rows are applied with the exact two-body solution instead and counted.
``exact``
    one collision at a time, each applied as the exact solution of the
    isolated pair: the difference decays by exp(-m H (1/C_i + 1/C_j)).  It can
    neither overshoot nor go unstable, whatever the duration.
``dem``
    the DEM engine's own scheme (YADE's ThermalEngine): explicit Euler, all
    contacts of one sample at once.  Needs a table of one-slot rows (built with
    ``max_slots=1``).  A sample whose explicit step would break the maximum
    principle (dt sum_j H_ij / C_i > 1 for some i) is sub-stepped, and counted;
    one that would need more than MAX_SUBSTEPS sub-steps is applied contact by
    contact with the exact two-body solution instead (also counted).
"""
from __future__ import annotations

from .jit import njit
import numpy as np

SCHEMES = ("paper", "exact", "dem")
#: the dem scheme sub-steps a slot at most this many times; stiffer slots are
#: applied contact by contact with the exact two-body solution
MAX_SUBSTEPS = 64
_CODE = {"paper": 0, "exact": 1}


def _pair_weights(C, i, j, h, dur, code):
    """Per row, the fractions (alpha, beta) of the difference T_i - T_j that
    leave i and enter j (T_i -= alpha d, T_j += beta d, C_i alpha = C_j beta:
    energy moves, none is made); and the number of rows the explicit
    scheme could not honour (taken exactly instead)."""
    ci, cj = C[i], C[j]
    x = h * dur * (1.0 / ci + 1.0 / cj)
    w = -np.expm1(-x)                  # exact: 1 - exp(-x)
    fallback = 0
    if code == 0:
        explicit = x <= 1.0            # explicit Euler: 1 - (1 - x)
        w[explicit] = x[explicit]
        fallback = int(np.count_nonzero(~explicit))
    q = w / (ci + cj)
    return q * cj, q * ci, fallback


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


class Replayer:
    """Replays table chunks on a temperature array, one scheme.

    Parameters
    ----------
    heat_capacity : (N,) float, J/K, of the particle in each recorded place.
    slot : float, s, duration of one slot.
    scheme : one of :data:`SCHEMES`.
    """

    def __init__(self, heat_capacity, slot, scheme="exact"):
        if scheme not in SCHEMES:
            raise ValueError(f"unknown scheme {scheme!r}; choose one of {', '.join(SCHEMES)}")
        C = np.ascontiguousarray(heat_capacity, np.float64)
        if not np.all(np.isfinite(C)) or np.any(C <= 0):
            raise ValueError("heat capacities must be finite and > 0 J/K")
        if not slot > 0:
            raise ValueError(f"slot duration must be > 0 s, got {slot}")
        self.C, self.slot, self.scheme = C, float(slot), scheme
        self.unhonoured = 0      # rows prepared (paper) or slots replayed (dem) not
                                 # taken as given
        if scheme == "dem":
            self._flux = np.zeros(len(C))
            self._sumh = np.zeros(len(C))

    def prepare(self, chunk):
        """What the kernel needs of one chunk of table rows (dict of COLUMNS
        arrays): computed once, replayed every period.  For ``paper`` the
        rows that break the explicit limit are counted here, once per table."""
        i = np.ascontiguousarray(chunk["i"], np.int64)
        j = np.ascontiguousarray(chunk["j"], np.int64)
        h = np.ascontiguousarray(chunk["conductance"], np.float64)
        if self.scheme == "dem":
            if len(chunk["slots"]) and chunk["slots"].max() > 1:
                raise ValueError("the dem scheme replays one-slot rows: build the "
                                 "table with max_slots=1")
            return ("dem", i, j, h, np.ascontiguousarray(chunk["start"], np.int64))
        dur = chunk["slots"].astype(np.float64) * self.slot
        alpha, beta, fallback = _pair_weights(self.C, i, j, h, dur, _CODE[self.scheme])
        self.unhonoured += fallback
        return ("pair", i, j, alpha, beta)

    def apply(self, T, chunk):
        """Replay one chunk on T in place: a dict of COLUMNS arrays or what
        :meth:`prepare` made of one.

        T : (N,) float64, K, temperatures of the particles in the recorded
        places.  For ``dem`` a chunk must hold whole slots.
        """
        kind, i, j, a, b = chunk if isinstance(chunk, tuple) else self.prepare(chunk)
        if kind == "dem":
            self.unhonoured += _jacobi(T, self.C, i, j, a, b, self.slot, self._flux, self._sumh)
        else:
            _pairwise(T, i, j, a, b)
        return T


def replay(T, heat_capacity, table, slot, scheme="exact"):
    """Replay a whole in-memory table once on a copy of T.

    T : (N,) float, K; heat_capacity : (N,) J/K; table : dict of COLUMNS;
    slot : s.  Returns (T_after (N,) float64 K, number of unhonoured rows or
    slots, see :class:`Replayer`).
    """
    rp = Replayer(heat_capacity, slot, scheme)
    out = np.array(T, dtype=np.float64)
    if out.shape != rp.C.shape:
        raise ValueError(f"T has shape {out.shape}, heat capacities {rp.C.shape}")
    rp.apply(out, table)
    return out, rp.unhonoured
