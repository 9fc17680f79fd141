"""Sphere-shell contacts from positions, the way YADE's facet contacts see them.

A drum's shell is a ring of triangular facets turning rigidly about the
z axis.  YADE's ``Ig2_Facet_Sphere_ScGeom`` puts a sphere in contact with a
facet where the distance from its centre to the closest point of the
triangle is below its radius, the overlap being radius minus that distance;
:class:`ShellContacts` finds the same contacts (compiled), testing each
sphere near the shell against the few facets around its angle only.
"""
from __future__ import annotations

import numpy as np

from ..method.jit import njit


@njit(nogil=True, inline="always")
def _distance(px, py, pz, t):
    """Distance (m) from p to the closest point of the triangle t (3, 3): p
    lies in one of seven regions of the triangle's plane (a vertex, an edge,
    the face), told apart by dot products with the edges (scalars only: no
    allocation in the inner loop)."""
    ax, ay, az = t[0, 0], t[0, 1], t[0, 2]
    abx, aby, abz = t[1, 0] - ax, t[1, 1] - ay, t[1, 2] - az
    acx, acy, acz = t[2, 0] - ax, t[2, 1] - ay, t[2, 2] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    bpx, bpy, bpz = px - t[1, 0], py - t[1, 1], pz - t[1, 2]
    d3 = abx * bpx + aby * bpy + abz * bpz
    d4 = acx * bpx + acy * bpy + acz * bpz
    cpx, cpy, cpz = px - t[2, 0], py - t[2, 1], pz - t[2, 2]
    d5 = abx * cpx + aby * cpy + abz * cpz
    d6 = acx * cpx + acy * cpy + acz * cpz
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    if d1 <= 0 and d2 <= 0:                          # vertex a
        u, v = 0.0, 0.0
    elif d3 >= 0 and d4 <= d3:                       # vertex b
        u, v = 1.0, 0.0
    elif vc <= 0 and d1 >= 0 and d3 <= 0:            # edge ab
        u, v = d1 / (d1 - d3), 0.0
    elif d6 >= 0 and d5 <= d6:                       # vertex c
        u, v = 0.0, 1.0
    elif vb <= 0 and d2 >= 0 and d6 <= 0:            # edge ac
        u, v = 0.0, d2 / (d2 - d6)
    elif va <= 0 and d4 - d3 >= 0 and d5 - d6 >= 0:  # edge bc
        w = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        u, v = 1.0 - w, w
    else:                                            # the face
        u, v = vb / (va + vb + vc), vc / (va + vb + vc)
    qx = apx - abx * u - acx * v                     # p - (a + u ab + v ac)
    qy = apy - aby * u - acy * v
    qz = apz - abz * u - acz * v
    return np.sqrt(qx * qx + qy * qy + qz * qz)


@njit(nogil=True)
def _contacts(local, r, tri, angle, width, inner, out_i, out_f, out_o):
    """Sphere-facet contacts of spheres at `local` (shell frame) with the
    facets within `width` of their angle; returns how many were written."""
    F = len(tri)
    n = 0
    for s in range(len(local)):
        px, py, pz = local[s, 0], local[s, 1], local[s, 2]
        if np.hypot(px, py) <= inner - r[s]:
            continue
        k = np.searchsorted(angle, np.arctan2(py, px))
        lo, hi = (0, F) if 2 * width >= F else (k - width, k + width)
        for m in range(lo, hi):
            f = m % F
            overlap = r[s] - _distance(px, py, pz, tri[f])
            if overlap > 0:
                out_i[n], out_f[n], out_o[n] = s, f, overlap
                n += 1
    return n


class ShellContacts:
    """Contacts of spheres with a drum shell of facets turning about z.

    Parameters
    ----------
    triangles : (F, 3, 3) float, m: the shell's facets (three vertices each)
        at rotation zero; the drum's axis is the z axis through the origin.
    radius : (N,) float, m, of the spheres.
    """

    def __init__(self, triangles, radius):
        self.tri = np.asarray(triangles, float)
        if self.tri.ndim != 3 or self.tri.shape[1:] != (3, 3) or not len(self.tri):
            raise ValueError("triangles must be (F, 3, 3), m")
        self.r = np.asarray(radius, float)
        centre = self.tri.mean(axis=1)
        self.angle = np.arctan2(centre[:, 1], centre[:, 0])     # rad, at rotation zero
        order = np.argsort(self.angle)
        self.tri, self.angle = self.tri[order], self.angle[order]
        rho = np.hypot(self.tri[..., 0], self.tri[..., 1])
        # every facet lies beyond this distance from the axis; spheres nearer
        # than it minus their radius cannot touch the shell
        corner = np.abs(np.diff(np.unwrap(np.arctan2(self.tri[..., 1], self.tri[..., 0]),
                                          axis=1), axis=1)).max()
        self.inner = float(rho.min() * np.cos(corner / 2))
        # facets on each side of a sphere's angle that it can reach
        reach = np.arcsin(min(1.0, 1.2 * self.r.max() / self.inner)) + corner
        spacing = 2 * np.pi / len(self.tri)
        self.width = int(np.ceil(reach / spacing)) + 1

    def __call__(self, x, rotation=np.eye(3)):
        """Sphere-facet contacts at positions x (N, 3), m, with the shell
        turned by `rotation` (3, 3) (world = rotation @ shell frame):
        (i, facet, overlap) with overlap = r_i - distance > 0 (m), sorted by
        i then facet (facets numbered by angle at rotation zero)."""
        x = np.asarray(x, float)
        local = np.ascontiguousarray(x @ np.asarray(rotation, float))   # the shell's frame
        room = len(x) * min(len(self.tri), 2 * self.width)
        out_i, out_f, out_o = np.empty(room, np.int64), np.empty(room, np.int64), np.empty(room)
        n = _contacts(local, self.r, self.tri, self.angle, self.width, self.inner,
                      out_i, out_f, out_o)
        i, facet, overlap = out_i[:n], out_f[:n], out_o[:n]
        order = np.lexsort((facet, i))
        return i[order], facet[order], overlap[order]
