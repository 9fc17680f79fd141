"""Long-time extrapolation of thermal DEM from a few recorded periods.

The pipeline, one subpackage a stage: :mod:`extrapolate.dem` (the YADE side
that runs the DEM and writes the recording; it imports YADE only when used)
-> :mod:`extrapolate.files` (the recording and extrapolation files)
-> :mod:`extrapolate.method` (pairing, collision tables, replay, chains, the
period loop, on arrays) -> :mod:`extrapolate.pipeline` (the tables built
from a recording, and `run`, which writes the extrapolation file)
-> :mod:`extrapolate.analysis` (comparison with the DEM and its
twins, heating, studies, the trust check) -> :mod:`extrapolate.cli`
(the console script ``extrapolate``, or ``python3 -m extrapolate``).
docs/architecture.md draws it.
"""
