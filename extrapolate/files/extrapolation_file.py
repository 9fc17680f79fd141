"""The extrapolation file (its names: docs/data-contract.md): written by
:func:`extrapolate.pipeline.run.run` through an
:class:`ExtrapolationWriter`, read back by :func:`read_extrapolation`.
Units: s, K, m.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json

import h5py
import numpy as np

from ..errors import FileError
from .outputs import replacing
from .recording import open_hdf5
from .table_store import storage_bytes


#: the unit of each root attribute `run` prints (docs/data-contract.md); "1": a
#: pure number, a count or a ratio
ATTRIBUTE_UNITS = {
    "pairing_period": "s", "recorded_period_max_error": "K", "energy_relative_drift": "1",
    "seconds_pairing": "s", "seconds_table": "s", "seconds_recorded_period": "s",
    "seconds_replay": "s", "seconds_per_period": "s", "table_rows": "rows",
    "pairing_cycles": "1", "pairing_longest_cycle": "particles", "recorded_periods": "1",
    "spread_decay_per_period": "1 (std(T) of a period over the one before)",
    "period_map_second_eigenvalue": "1", "wall_temperature": "K", "wall_heat": "J",
    "conductance_scale": "1", "unhonoured": "rows or slots not taken as given",
}
#: the root attributes `run` prints: its measures (with their units above) and
#: the chain it chose
PRINTED = (*ATTRIBUTE_UNITS, "chain", "tables_in_memory")


@dataclasses.dataclass
class Extrapolation:
    """What ``run`` wrote but the period boundaries (those are a
    :class:`~extrapolate.files.series.Series`): its root attributes and the
    recorded periods replayed (``recorded_period``, (N,) K, or None) and,
    if asked for, the stored boundaries' times (K,) s and temperatures
    (K, N) K."""
    path: str
    attrs: dict
    recorded_period: np.ndarray | None
    time: np.ndarray | None = None
    temperature: np.ndarray | None = None


def read_extrapolation(path, made_from=None, own_case=True, temperatures=False):
    """The complete extrapolation at `path` (made from the Recording
    `made_from`, if given: checked by its identity; of the recording's own
    thermal case unless own_case is False)."""
    with open_hdf5(path) as f:
        return extrapolation_in(f, path, made_from, own_case, temperatures)


def extrapolation_in(f, path, made_from=None, own_case=True, temperatures=False):
    """:func:`read_extrapolation` of the file `path` already open (h5py.File f)."""
    check_extrapolation(f, path, made_from, own_case)
    T = f["recorded_period/temperature"][:] if "recorded_period/temperature" in f else None
    out = Extrapolation(str(path), dict(f.attrs), T)
    if temperatures:
        out.time, out.temperature = f["/periods/time"][()], f["/periods/temperature"][()]
    return out


def spans_in(f):
    """(L, 2) int: the recorded periods [s, e) of each table the
    extrapolation (open h5py.File f) chained (/chain/spans; one table where
    it has none)."""
    return f["chain/spans"][()] if "chain/spans" in f else np.array([[0, 1]])


def check_extrapolation(f, path, made_from=None, own_case=True):
    """Refuse an extrapolation file (open h5py.File f) that did not finish,
    that was not made from the recording `made_from` (if given), or (if
    own_case) that was made for another thermal case than its DEM's."""
    complete = f.attrs.get("complete")
    if not (isinstance(complete, (bool, np.bool_)) and complete):
        raise FileError(f"{path}: the extrapolation is incomplete (its run stopped before "
                        "the end): nothing to compare or export")
    case = str(f.attrs.get("thermal_case", "{}"))
    if own_case and case not in ("", "{}"):
        raise FileError(f"{path}: extrapolated for another thermal case than the "
                        f"recording's DEM ({case}): the DEM's reference is not its reference")
    if made_from is not None:
        theirs = f.attrs.get("recording_id")
        if theirs is None:
            raise FileError(f"{path}: no recording_id (written by an older version): "
                            "run `extrapolate run` again")
        if str(theirs) != made_from.identity:
            raise FileError(f"{path}: made from another recording ({f.attrs.get('recording')}"
                            f", id {theirs}), not from {made_from.path} (id "
                            f"{made_from.identity})")
        pooled = json.loads(str(f.attrs.get("pooled_ids", "[]")))
        if pooled != list(made_from.pooled_ids):
            given = ", ".join(p.path for p in made_from.parts[:-1]) or "none"
            theirs = ", ".join(json.loads(str(f.attrs.get("pooled_recordings", "[]"))))
            raise FileError(f"{path}: made from {made_from.path} pooled with "
                            f"{theirs or 'none'} (pooled_recordings), not with {given}: give "
                            "the recordings it was made from, in its order")


class ExtrapolationWriter:
    """The extrapolation file's layout, written into the open HDF5 file f;
    ``attrs``: its root attributes."""

    def __init__(self, f):
        self.f, self.attrs = f, f.attrs

    def put(self, name, data, units, meaning=None, shape=None):
        """A dataset with its units: `data`, or an empty one of `shape`
        (float64, one chunk per period boundary) to fill."""
        f = self.f
        d = (f.create_dataset(name, data=data) if shape is None else
             f.create_dataset(name, shape=shape, dtype=np.float64, chunks=(1,) + shape[1:]))
        d.attrs["units"] = units
        if meaning:
            d.attrs["meaning"] = meaning
        return d

    def create_group(self, name):
        """An empty group for a collision table (``table``, ``tables/q``, ``lead_in``)."""
        return self.f.create_group(name)

    def pairing(self, f_ext, distance):
        self.put("/pairing/f_ext", f_ext, "1", meaning=(
            "f_ext[j] = i: particle i, at t1, takes the place particle j had at the start of "
            "the first table and plays j's recorded role in the next period"))
        self.put("/pairing/distance", distance, "m")

    def chain(self, chain):
        """The plan of a chain of several tables (nothing for one)."""
        if len(chain.spans) > 1:
            f = self.f
            f["/chain/spans"] = chain.spans
            f["/chain/sequence"] = chain.sequence
            moves = sorted(chain.pairing)
            f["/chain/transitions"] = np.array(moves, np.int64).reshape(-1, 2)
            f["/chain/pairing"] = np.array([chain.pairing[m] for m in moves])

    def recorded_period(self, T):
        self.put("/recorded_period/temperature", T, "K", meaning=(
            "the recorded periods of the tables replayed in order from the DEM's "
            "temperatures at their start (for another thermal case, from its T(t0)): "
            "compared with the DEM's T(t1), what sampling and collision splitting cost"))

    def periods(self, radius, saved, times, thermal):
        """The datasets of the stored boundaries k = saved at `times` (s):
        (positions (K, N, 3) m, temperatures (K, N) K or None) to fill."""
        n = len(radius)
        self.put("/particles/radius", radius, "m")
        self.f["/periods/k"] = np.array(saved)
        self.put("/periods/time", times, "s")
        pos = self.put("/periods/position", None, "m", shape=(len(saved), n, 3))
        temp = self.put("/periods/temperature", None, "K", shape=(len(saved), n)) if thermal \
            else None
        return pos, temp


@contextlib.contextmanager
def writing(path, need=None):
    """An ExtrapolationWriter of a file that appears at `path` only when
    the block ends without error (:func:`~extrapolate.files.outputs.replacing`)."""
    with replacing(path, need=need) as tmp, h5py.File(tmp, "w") as f:
        yield ExtrapolationWriter(f)


def table_bytes(path):
    """Bytes on disk of the collision tables of the extrapolation at `path`."""
    with open_hdf5(path) as f:
        groups = [f["table"]] if "table" in f else list(f["tables"].values()) \
            if "tables" in f else []
        return sum(storage_bytes(g) for g in groups)
