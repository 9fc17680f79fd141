"""Sphere-shell contacts from positions (extrapolate.dem.wall_contacts): the
closest point of a triangle against brute force, the shell's candidate
facets against every facet."""
import numpy as np
import pytest

from extrapolate.dem.wall_contacts import ShellContacts


def closest_points(p, a, b, c):
    """The oracle, vectorised: the point of each triangle (a, b, c) closest
    to each p (all (M, 3)), the first region that holds winning (Ericson's
    tests, written independently of the package's compiled ones)."""
    ab, ac, ap = b - a, c - a, p - a
    bp, cp = p - b, p - c
    dot = lambda u, v: np.einsum("ij,ij->i", u, v)  # noqa: E731
    d1, d2, d3, d4, d5, d6 = (dot(ab, ap), dot(ac, ap), dot(ab, bp), dot(ac, bp),
                              dot(ab, cp), dot(ac, cp))
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        total = va + vb + vc
        out = a + ab * (vb / total)[:, None] + ac * (vc / total)[:, None]
        cases = [((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0),
                  b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))[:, None]),
                 ((vb <= 0) & (d2 >= 0) & (d6 <= 0), a + ac * (d2 / (d2 - d6))[:, None]),
                 ((d6 >= 0) & (d5 <= d6), c),
                 ((vc <= 0) & (d1 >= 0) & (d3 <= 0), a + ab * (d1 / (d1 - d3))[:, None]),
                 ((d3 >= 0) & (d4 <= d3), b),
                 ((d1 <= 0) & (d2 <= 0), a)]
    for mask, point in cases:
        out = np.where(mask[:, None], point, out)
    return out


def test_the_oracle_is_the_nearest_point_of_the_triangle():
    rng = np.random.default_rng(0)
    a, b, c = np.array([0.0, 0, 0]), np.array([1.0, 0.2, 0]), np.array([0.3, 0.9, 0.1])
    p = rng.uniform(-1, 2, (400, 3))
    q = closest_points(p, *(np.broadcast_to(v, p.shape) for v in (a, b, c)))
    # q is in the triangle: barycentric coordinates >= 0
    T = np.column_stack([b - a, c - a])
    uv = np.linalg.lstsq(T, (q - a).T, rcond=None)[0]
    assert np.all(uv >= -1e-12) and np.all(uv.sum(axis=0) <= 1 + 1e-12)
    np.testing.assert_allclose(T @ uv + a[:, None], q.T, atol=1e-12)   # in the plane
    # and no point of a fine sampling of the triangle is nearer
    u, v = np.meshgrid(np.linspace(0, 1, 201), np.linspace(0, 1, 201))
    keep = u + v <= 1
    grid = a + np.outer(u[keep], b - a) + np.outer(v[keep], c - a)
    dist = np.linalg.norm(p - q, axis=1)
    brute = np.min(np.linalg.norm(p[:, None] - grid[None], axis=2), axis=1)
    assert np.all(dist <= brute + 1e-12)
    assert np.all(brute - dist < 0.01)                # the sampling's resolution


def shell(radius=0.06, length=0.05, segments=24):
    """Two triangles per segment, as a facet cylinder (axis z)."""
    t = np.linspace(0, 2 * np.pi, segments + 1) + 0.1
    p = np.column_stack([radius * np.cos(t), radius * np.sin(t)])
    tri = []
    for k in range(segments):
        a0, a1 = np.append(p[k], 0), np.append(p[k + 1], 0)
        b0, b1 = np.append(p[k], length), np.append(p[k + 1], length)
        tri += [[a0, a1, b1], [a0, b1, b0]]
    return np.array(tri)


@pytest.mark.parametrize("segments", [6, 24, 96])
def test_shell_contacts_are_those_of_every_facet(segments):
    rng = np.random.default_rng(segments)
    tri = shell(segments=segments)
    n, r = 3000, 0.005
    phi = rng.uniform(0, 2 * np.pi, n)
    rho = rng.uniform(0.045, 0.062, n)
    x = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), rng.uniform(-0.004, 0.054, n)])
    radius = rng.uniform(0.6 * r, r, n)
    angle = 0.7
    rot = np.array([[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0],
                    [0, 0, 1]])
    finder = ShellContacts(tri, radius)
    i, f, overlap = finder(x, rot)
    assert len(i) > 100
    # brute force: every sphere against every facet, turned
    world = tri @ rot.T
    F = len(tri)
    ii, ff = np.repeat(np.arange(n), F), np.tile(np.arange(F), n)
    q = closest_points(x[ii], world[ff, 0], world[ff, 1], world[ff, 2])
    ov = radius[ii] - np.linalg.norm(x[ii] - q, axis=1)
    hit = ov > 0
    facet_of = np.argsort(np.argsort(np.arctan2(*tri.mean(axis=1)[:, [1, 0]].T)))
    bi, bf, bo = ii[hit], facet_of[ff[hit]], ov[hit]
    order = np.lexsort((bf, bi))
    np.testing.assert_array_equal(i, bi[order])
    np.testing.assert_array_equal(f, bf[order])
    np.testing.assert_allclose(overlap, bo[order], rtol=0, atol=1e-15)
