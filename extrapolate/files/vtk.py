"""ParaView files: particles at each period boundary, with their temperature.

One VTK XML PolyData file (``.vtp``) per boundary, the particles as points
with ``radius`` (m), ``temperature`` (K) and ``index`` (the particle index
p of the data contract) as point data, and one ``.pvd`` collection that
ParaView opens as a time series (File > Open the .pvd; Glyph filter, Sphere,
scale by ``radius``, colour by ``temperature``).  Plain text, no dependency.
"""
from __future__ import annotations

import contextlib
import os
from xml.sax.saxutils import quoteattr

import numpy as np

from ..errors import OutputError
from ..progress import Progress
from .outputs import refuse_overwrite, replacing
from .series import load_series


def _array(name, values, components=1, fmt="%.9g"):
    text = " ".join(fmt % v for v in np.ravel(values))
    kind = "Int64" if np.issubdtype(np.asarray(values).dtype, np.integer) else "Float64"
    return (f'<DataArray type="{kind}" Name="{name}" NumberOfComponents="{components}" '
            f'format="ascii">{text}</DataArray>\n')


def write_vtp(path, x, T, radius):
    """One boundary: x (N, 3) m, T (N,) K, radius (N,) m, to `path`."""
    n = len(x)
    with open(path, "w") as f:
        f.write('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="0.1" '
                'byte_order="LittleEndian">\n<PolyData>\n'
                f'<Piece NumberOfPoints="{n}" NumberOfVerts="{n}">\n<Points>\n')
        f.write(_array("position", x, 3))
        f.write('</Points>\n<PointData Scalars="temperature">\n')
        f.write(_array("temperature", T))
        f.write(_array("radius", radius))
        f.write(_array("index", np.arange(n), fmt="%d"))
        f.write("</PointData>\n<Verts>\n")
        f.write(_array("connectivity", np.arange(n), fmt="%d"))
        f.write(_array("offsets", np.arange(1, n + 1), fmt="%d"))
        f.write("</Verts>\n</Piece>\n</PolyData>\n</VTKFile>\n")


def export(path, outdir, name, radius=None, progress=True):
    """Every boundary of a recording's reference run or an extrapolation's
    periods as ``outdir/name_KKKK.vtp`` plus ``outdir/name.pvd``; returns the
    .pvd path.  radius (N,) m: read from the file's /particles/radius if None.
    The series is written under temporary names and renamed into place, the
    .pvd last, only once every file is written: an interrupted export leaves
    an earlier series as it was.  progress: a progress line on stderr."""
    s = load_series(path)
    if radius is None:
        if s.radius is None:
            raise ValueError(f"{path}: no /particles/radius")
        radius = s.radius
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise OutputError(f"{outdir}: a file, not a folder: give the folder to write the "
                          ".vtp and .pvd files in")
    os.makedirs(outdir, exist_ok=True)
    files = [f"{name}_{k:04d}.vtp" for k in range(len(s.time))]
    pvd = os.path.join(outdir, f"{name}.pvd")
    refuse_overwrite([path], [pvd] + [os.path.join(outdir, file) for file in files])
    bar = Progress(len(files), f"{name}: .vtp files", enabled=progress)
    with contextlib.ExitStack() as stack:
        stack.callback(bar.close)
        pvd_tmp = stack.enter_context(replacing(pvd))       # renamed last
        for k, (file, x, T) in enumerate(zip(files, s.position, s.temperature), 1):
            write_vtp(stack.enter_context(replacing(os.path.join(outdir, file))), x, T, radius)
            bar.update(k)
        entries = [f'<DataSet timestep="{t:.9g}" file={quoteattr(file)}/>'
                   for t, file in zip(s.time, files)]
        with open(pvd_tmp, "w") as f:
            f.write('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n'
                    "<Collection>\n" + "\n".join(entries) + "\n</Collection>\n</VTKFile>\n")
    return pvd

