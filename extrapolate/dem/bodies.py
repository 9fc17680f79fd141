"""The spheres' state read from and written to a running YADE scene.

Sphere ids are YADE body ids, consecutive (as ``O.bodies.append`` of a list
gives them): the bulk getters read every body, and the spheres are one slice.
"""
from __future__ import annotations

import numpy as np
from yade import O, Vector3, utils


def one_number(name, v, unit, low=0.0, strict=True):
    """v as a float, or ValueError in the library's words unless it is one
    finite number (not a bool, not text) > low (>= low with strict False)."""
    if (isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, float, np.number))
            or not np.isfinite(v) or not (v > low if strict else v >= low)):
        raise ValueError(f"{name} must be one number {'>' if strict else '>='} {low:g} {unit}, "
                         f"got {v!r}")
    return float(v)


def check_ids(sids):
    """The sphere ids as a list, or ValueError unless they are consecutive
    body ids of spheres."""
    sids = list(sids)
    bad = [i for i in sids
           if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer))]
    if bad:
        raise ValueError(f"sphere ids are whole body ids (int), got {bad[0]!r}")
    sids = [int(i) for i in sids]
    if not sids:
        raise ValueError("no sphere ids given")
    if sids != list(range(sids[0], sids[0] + len(sids))):
        raise ValueError("the sphere ids must be consecutive body ids (append the spheres "
                         "as one list: O.bodies.append([...]))")
    if sids[0] < 0 or sids[-1] >= len(O.bodies):
        raise ValueError(f"sphere ids {sids[0]}..{sids[-1]}: this scene's bodies are "
                         f"0..{len(O.bodies) - 1}")
    other = [i for i in sids if type(O.bodies[i].shape).__name__ != "Sphere"]
    if other:
        raise ValueError(f"{len(other)} of the ids are not spheres (body {other[0]} is a "
                         f"{type(O.bodies[other[0]].shape).__name__}): give the spheres' ids only")
    return sids


def positions(sids):
    """(N, 3) m, the spheres' centres, from YADE's bulk getter (all bodies in
    id order; the spheres' ids are consecutive)."""
    x = np.array([utils.coordsAndDisplacements(axis)[0] for axis in range(3)]).T
    if len(x) != len(O.bodies):
        raise RuntimeError("coordsAndDisplacements skipped bodies: positions would be misread")
    if not 0 <= sids[0] <= sids[-1] < len(x):
        raise ValueError(f"sphere ids {sids[0]}..{sids[-1]}: this scene's bodies are "
                         f"0..{len(x) - 1}")
    return x[sids[0]:sids[-1] + 1]


def sphere_data(sids):
    """The spheres' radius (N,) m, mass (N,) kg and material index (N,)
    (0, 1, ... in the order of YADE's material ids), now."""
    bodies = [O.bodies[i] for i in sids]
    _, material = np.unique([b.material.id for b in bodies], return_inverse=True)
    return (np.array([b.shape.radius for b in bodies]),
            np.array([b.state.mass for b in bodies]), material)


def particles(sids, radius, mass, material, conductivity, specific_heat):
    """The recording's /particles (docs/data-contract.md): radius m, mass kg,
    YADE body id, material, heat capacity J/K (mass x specific heat, J/(kg
    K)) and conductivity W/(m K), each (N,)."""
    return {"radius": radius, "mass": mass, "body_id": np.array(sids),
            "material": material.astype(np.int32),
            "heat_capacity": mass * specific_heat, "conductivity": conductivity}


def temperatures(sids):
    """(N,) K, the spheres' temperatures (ThermalState.temp)."""
    return np.array([O.bodies[i].state.temp for i in sids])


def set_temperatures(sids, T):
    for i, t in zip(sids, T):
        O.bodies[i].state.temp = float(t)


def perturb(sids, size, seed, twin=0):
    """Move every sphere by a random vector of length `size` (m): a twin run
    that differs from the original only by this, the yardstick of chaos.
    twin: which of independent vectors (0 is the first twin's)."""
    if not (np.isfinite(size) and size >= 0):
        raise ValueError(f"the perturbation is a length >= 0 m, got {size!r}")
    sids = check_ids(sids)
    rng = np.random.default_rng([seed, 1] + ([twin] if twin else []))
    u = rng.normal(size=(len(sids), 3))
    u *= size / np.linalg.norm(u, axis=1)[:, None]
    for i, d in zip(sids, u):
        O.bodies[i].state.pos = O.bodies[i].state.pos + Vector3(*d)
