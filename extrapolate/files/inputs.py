"""What an analysis reads, each file opened once: the recording (its
header, root attributes and full-DEM reference boundaries), each
extrapolation of it (root attributes, boundaries, the tables it chained,
the recorded periods replayed) and each twin DEM (its reference
boundaries, checked as a twin of the recording).  The analyses (compare,
heating, plot, the answer's interval, the timing table) take these loaded
objects, never paths; only where an interval is measured anew are the
recording's contact rows read, from disk, as the tables are built.
Units: s, K, m.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import FileError
from .extrapolation_file import extrapolation_in, spans_in
from .pooled import paths_of, pool
from .recording import Recording, open_hdf5, recording_in
from .series import Series, refuse_repeated, run_id, series_in


@dataclasses.dataclass
class Extrapolated:
    """An extrapolation as the analyses read it: `attrs`, its root
    attributes; `boundaries`, its period boundaries (/periods, from t1);
    `spans`, (L, 2) the recorded periods [s, e) of each table it chained;
    `recorded_period`, (N,) K, the recorded periods replayed from T(t0)
    (None where it has none)."""
    path: str
    attrs: dict
    boundaries: Series
    spans: np.ndarray
    recorded_period: np.ndarray | None

    @property
    def tables(self) -> int:
        """The collision tables the extrapolation chained."""
        return len(self.spans)


@dataclasses.dataclass
class Inputs:
    """The files of one analysis, loaded: `recording` (a Recording, its
    contact rows on disk), its root attributes `attrs`, its reference
    boundaries `reference` (a Series; None where not asked for),
    {label: Extrapolated} `extrapolations` and {label: Series} `twins`,
    each in the order given; `replicates`, ((path, root attributes), ...)
    of the recordings pooled with it (files.pooled)."""
    recording: Recording
    attrs: dict
    reference: Series | None
    extrapolations: dict
    twins: dict
    replicates: tuple = ()

    @property
    def series(self):
        """{label: Series}: the boundaries of every extrapolation, then of
        every twin, as the analyses compare them with the reference."""
        return {**{k: e.boundaries for k, e in self.extrapolations.items()}, **self.twins}

    @property
    def extrapolation(self) -> Extrapolated:
        """The one extrapolation (FileError where there is not exactly one)."""
        if len(self.extrapolations) != 1:
            raise FileError(f"{len(self.extrapolations)} extrapolations given, one expected")
        return next(iter(self.extrapolations.values()))


def _labelled(paths, label):
    """{label: path}: a dict as it is; a list labelled `label` for one, else
    `label`1, `label`2, ..."""
    if isinstance(paths, dict):
        return dict(paths)
    paths = list(paths)
    return ({label: paths[0]} if len(paths) == 1 else
            {f"{label}{k + 1}": p for k, p in enumerate(paths)})


def open_inputs(recording, extrapolations=(), twins=(), reference=True, own_case=True,
                rows=False):
    """The :class:`Inputs` of the files at these paths, each opened once and
    checked: the recording (with its /reference boundaries: `reference`
    True, refused where it has none; "optional", None where it has none;
    False, not read; rows: its rows' sample index checked too, as
    :func:`~extrapolate.files.recording.read_recording` does, for an
    analysis that builds tables), extrapolations made from it ({label: path}, or
    paths labelled extrapolated, or extrapolated1, 2, ...; of its own
    thermal case unless own_case is False) and twins of it ({label: path},
    or paths labelled twin, or twin1, 2, ...; each a DEM run of its own).
    The recording may be several: paths of replicates of one scene, pooled
    (:func:`~extrapolate.files.pooled.pool`, each read with its rows), the
    first the one whose reference, twins and extrapolations these are.
    Errors name the file (FileError, RecordingError)."""
    recording, *replicates = paths_of(recording)
    with open_hdf5(recording) as f:
        rec = recording_in(f, recording, rows=rows or bool(replicates))
        attrs = dict(f.attrs)
        ref = (series_in(f, recording) if reference is True or
               (reference == "optional" and "reference" in f) else None)
    pooled = []
    for path in replicates:
        with open_hdf5(path) as f:
            pooled.append((recording_in(f, path), (str(path), dict(f.attrs))))
    rec = pool([rec] + [r for r, _ in pooled])
    extrapolated = {}
    for label, path in _labelled(extrapolations, "extrapolated").items():
        with open_hdf5(path) as f:
            # its boundaries first: a file that is no extrapolation is told so
            b = series_in(f, path, made_from=rec) if own_case else _boundaries(f, path)
            e = extrapolation_in(f, path, made_from=rec, own_case=own_case)
            extrapolated[label] = Extrapolated(str(path), e.attrs, b, spans_in(f),
                                               e.recorded_period)
    loaded, ids = {}, []
    for label, path in _labelled(twins, "twin").items():
        with open_hdf5(path) as f:
            loaded[label] = series_in(f, path, twin_of=rec)
            ids.append(run_id(f, path))
    refuse_repeated([s.path for s in loaded.values()], ids)
    return Inputs(rec, attrs, ref, extrapolated, loaded, tuple(a for _, a in pooled))


def _boundaries(f, path):
    """The /periods boundaries of an extrapolation, of any thermal case,
    temperatures or not (open h5py.File f), as a Series."""
    if "periods" not in f:
        raise FileError(f"{path}: no /periods: not an extrapolation (give the file "
                        "`extrapolate run` wrote)")
    g = f["periods"]
    time = g["time"][()]
    return Series(str(path), time, g["temperature"][()] if "temperature" in g else None,
                  g["position"][()] if "position" in g else None)
