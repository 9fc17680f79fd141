"""The bed's geometry, from a validated scene: the loose fill the drum
starts from (a lattice, or a random mixture of sizes), the lifter plates,
which spheres are outside the drum, and T(t0) by position.  Units: m, K.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from ..errors import SceneError
from .scene_schema import radius_range, size_classes


#: lattice spacing of the initial fill, in diameters
FILL_SPACING = 1.05


#: a size mixture's random fill: candidate places tried per particle, in batches
FILL_TRIES, FILL_BATCH = 20000, 100


def lifter_plates(scene):
    """[(4, 3) m]: each lifter's corners, a flat plate in a plane through
    the axis (zero thickness: two facets), from inside the shell (its
    facets' mid-radius) to drum.lifter_height from the shell, along the whole
    length; lifter k at the angle 2 pi k / drum.lifters."""
    d = scene["drum"]
    n = d.get("lifters", 0)
    outer = d["radius"] * math.cos(math.pi / d["segments"])
    inner = d["radius"] - d.get("lifter_height") if n else outer
    plates = []
    for k in range(n):
        c, s = math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)
        plates.append(np.array([[outer * c, outer * s, 0.0], [inner * c, inner * s, 0.0],
                                [inner * c, inner * s, d["length"]],
                                [outer * c, outer * s, d["length"]]]))
    return plates


def clear_of_lifters(x, r, scene):
    """(N,) bool: spheres (centres x (N, 3) m, radii r m) farther than a
    tenth of their radius beyond touching from every lifter plate."""
    ok = np.ones(len(x), bool)
    for p in lifter_plates(scene):
        a, b = p[0, :2], p[1, :2]                   # the plate in the cross-section
        ab = b - a
        t = np.clip((x[:, :2] - a) @ ab / (ab @ ab), 0, 1)
        d = np.linalg.norm(x[:, :2] - (a + t[:, None] * ab), axis=1)
        ok &= d > 1.1 * np.broadcast_to(r, len(x))
    return ok


def lattice_sites(scene):
    """(M, 3) float, m: the loose lattice the drum is filled from, lowest first.

    A cubic lattice of spacing FILL_SPACING diameters inside the cylinder
    (axis z from 0 to length, centred on x = y = 0), keeping one radius plus a
    gap from the wall and the end caps."""
    r, R, L = radius_range(scene)[1], scene["drum"]["radius"], scene["drum"]["length"]
    s = FILL_SPACING * 2 * r
    inner = R - r * (1 + 2 * (FILL_SPACING - 1)) - facet_sag(scene)
    g = np.arange(-inner, inner + 1e-12, s)
    z = np.arange(r * FILL_SPACING, L - r * FILL_SPACING + 1e-12, s)
    X, Y, Z = np.meshgrid(g, g, z, indexing="ij")
    sites = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    sites = sites[np.hypot(sites[:, 0], sites[:, 1]) <= inner]
    return sites[np.lexsort((sites[:, 0], sites[:, 2], sites[:, 1]))]


def fill(scene, rng):
    """(sites (N, 3) m, radii (N,) m): where the particles start, loose,
    before they settle.  One size: the lowest sites of :func:`lattice_sites`,
    moved by up to 2 % of the radius at random (rng) to break the lattice's
    symmetry.  A size mixture: placed at random in the drum (rng), the
    largest first, each kept clear of the wall, the end caps and the others
    by a tenth of its radius: the classes mixed at random."""
    classes = size_classes(scene)
    if len(classes) == 1:
        r, n = classes[0]
        sites = free_sites(scene)[:n]
        return sites + rng.uniform(-0.02, 0.02, sites.shape) * r, np.full(n, r)
    radii = np.sort(np.repeat([r for r, _ in classes], [n for _, n in classes]))[::-1]
    R, L = scene["drum"]["radius"] - facet_sag(scene), scene["drum"]["length"]
    x = np.empty((len(radii), 3))
    tree, m = None, 0       # the first m placed in a k-d tree, the rest checked one by one
    for k, r in enumerate(radii.tolist()):
        if k - m > max(64, m):
            tree, m = cKDTree(x[:k]), k
        gap, rho_max = 0.1 * r, R - 1.1 * r
        if rho_max <= 0 or L - 2.2 * r <= 0:
            raise SceneError(f"particles of radius {r} m do not fit a drum of radius "
                             f"{scene['drum']['radius']} m and length {L} m")
        for _ in range(FILL_TRIES // FILL_BATCH):
            rho = rho_max * np.sqrt(rng.uniform(size=FILL_BATCH))
            phi = rng.uniform(0, 2 * np.pi, FILL_BATCH)
            c = np.column_stack([rho * np.cos(phi), rho * np.sin(phi),
                                 rng.uniform(1.1 * r, L - 1.1 * r, FILL_BATCH)])
            # within reach: every placed sphere that could be too close
            near = (tree.query_ball_point(c, radii[0] + r + gap + 1e-9 * R) if tree is not None
                    else [[]] * len(c))
            for i in np.flatnonzero(clear_of_lifters(c, r, scene)).tolist():
                j = np.concatenate([np.asarray(near[i], np.int64), np.arange(m, k)])
                if np.all(np.linalg.norm(c[i] - x[j], axis=1) >= radii[j] + r + gap):
                    x[k] = c[i]
                    break
            else:
                continue
            break
        else:
            raise SceneError(f"the fill does not fit the drum: {k} of {len(radii)} particles "
                             f"placed, none more of radius {r} m in {FILL_TRIES} tries (a "
                             "larger drum, or fewer particles)")
    return x, radii


def free_sites(scene):
    """:func:`lattice_sites` clear of the lifters, lowest first."""
    sites = lattice_sites(scene)
    if scene["drum"].get("lifters", 0):
        sites = sites[clear_of_lifters(sites, radius_range(scene)[1], scene)]
    return sites


def facet_sag(scene):
    """How far the polygonal drum wall comes inside the ideal circle, m."""
    return scene["drum"]["radius"] * (1 - math.cos(math.pi / scene["drum"]["segments"]))


def check_fill(scene, derived):
    n = scene["particles"]["count"]
    r, R, L = radius_range(scene)[1], scene["drum"]["radius"], scene["drum"]["length"]
    if 2 * r * FILL_SPACING > L - 2 * r:
        raise SceneError(f"particles of radius {r} m do not fit a drum {L} m long")
    mixture = len(size_classes(scene)) > 1
    sites = free_sites(scene)
    if not mixture and len(sites) < n:
        raise SceneError(f"the fill does not fit the drum: {n} particles of radius {r} m, "
                         f"room for {len(sites)} in the initial lattice of a "
                         f"drum of radius {R} m and length {L} m")
    if derived["fill_fraction"] > 0.9:
        raise SceneError(f"the settled bed would fill {derived['fill_fraction']:.0%} of the drum "
                         "(at most 90%)")
    if mixture:
        fill(scene, np.random.default_rng(scene["scene"]["seed"]))     # raises if it does not


def initial_temperatures(sc, x):
    """T(t0) (N,) K of spheres at x (N, 3) m: hot, the half of the particles
    on the left (smaller x), cold the rest (or the whole bed cold:
    thermal.initial = "uniform")."""
    th = sc["thermal"]
    if th["initial"] == "uniform":
        return np.full(len(x), th["cold_temperature"])
    return np.where(x[:, 0] < np.median(x[:, 0]), th["hot_temperature"], th["cold_temperature"])


def outside_drum(x, scene):
    """(N,) bool: the particles (centres x (N, 3), m) outside the drum's
    cylinder (radius, 0 <= z <= length) or at a non-finite position."""
    r = np.hypot(x[:, 0], x[:, 1])
    z = x[:, 2]
    return ~(np.isfinite(r) & np.isfinite(z)) | (r > scene["drum"]["radius"]) | (z < 0) | \
        (z > scene["drum"]["length"])


def whole_spacings(sc, periods):
    """Whether `periods` periods of time.tau turn the drum by a whole number
    of its lifters' spacing (1/L of a turn; always without lifters: the
    shell taken as round): the bed then comes back to the lifters' angle."""
    L = int(sc["drum"].get("lifters", 0) or 0)
    turns = periods * float(sc["time"]["tau"]) * L
    return L == 0 or abs(turns - round(turns)) < 1e-9


def decorrelation(sc, least):
    """The periods a replicate runs from the bed before its t0: the fewest,
    at least `least`, that turn the drum by whole lifter spacings
    (:func:`whole_spacings`), so that each replicate's periods start with
    the lifters where the others' do (a seam pairs two beds: at the same
    angle); None where none up to 1000 periods does."""
    return next((d for d in range(least, 1001) if whole_spacings(sc, d)), None)
