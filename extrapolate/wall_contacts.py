"""Sphere-shell contacts from positions, the way YADE's facet contacts see them.

A drum's shell is a ring of triangular facets turning rigidly about the
z axis.  YADE's ``Ig2_Facet_Sphere_ScGeom`` puts a sphere in contact with a
facet where the distance from its centre to the closest point of the
triangle is below its radius, the overlap being radius minus that distance;
:class:`ShellContacts` finds the same contacts with numpy, testing each
sphere near the shell against the few facets around its angle only.
"""
from __future__ import annotations

import numpy as np


def closest_points(p, a, b, c):
    """The closest point to each p of the triangle (a, b, c); all (M, 3), m.

    The point lies in one of seven regions of the triangle's plane (a
    vertex, an edge, the face), told apart by dot products with the edges.
    """
    ab, ac, ap = b - a, c - a, p - a
    bp, cp = p - b, p - c
    dot = lambda u, v: np.einsum("ij,ij->i", u, v)  # noqa: E731
    d1, d2 = dot(ab, ap), dot(ac, ap)
    d3, d4 = dot(ab, bp), dot(ac, bp)
    d5, d6 = dot(ab, cp), dot(ac, cp)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        total = va + vb + vc
        out = a + ab * (vb / total)[:, None] + ac * (vc / total)[:, None]      # the face
        cases = [
            ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),                     # edge bc
             b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None]),
            ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * (d2 / (d2 - d6))[:, None]),   # edge ac
            ((d6 >= 0) & (d5 <= d6), c),                                        # vertex c
            ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * (d1 / (d1 - d3))[:, None]),   # edge ab
            ((d3 >= 0) & (d4 <= d3), b),                                        # vertex b
            ((d1 <= 0) & (d2 <= 0), a),                                         # vertex a
        ]
    for mask, point in cases:          # the first region that holds wins: applied last
        out = np.where(mask[:, None], point, out)
    return out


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
        local = x @ np.asarray(rotation, float)           # into the shell's frame
        rho = np.hypot(local[:, 0], local[:, 1])
        near = np.flatnonzero(rho > self.inner - self.r)
        if not len(near):
            return np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0)
        F = len(self.tri)
        if 2 * self.width >= F:               # a coarse shell: every facet
            facet = np.tile(np.arange(F), len(near))
            i = np.repeat(near, F)
        else:
            k = np.searchsorted(self.angle, np.arctan2(local[near, 1], local[near, 0]))
            offsets = np.arange(-self.width, self.width)
            facet = ((k[:, None] + offsets[None, :]) % F).ravel()
            i = np.repeat(near, len(offsets))
        t = self.tri[facet]
        d = np.linalg.norm(local[i] - closest_points(local[i], t[:, 0], t[:, 1], t[:, 2]), axis=1)
        overlap = self.r[i] - d
        hit = overlap > 0
        i, facet, overlap = i[hit], facet[hit], overlap[hit]
        order = np.lexsort((facet, i))
        return i[order], facet[order], overlap[order]
