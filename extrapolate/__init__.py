"""Long-time extrapolation of thermal DEM from one recorded period.

Pipeline, one module a stage: recording (HDF5 in) -> pairing (f_ext) ->
collisions (the collision table) -> replay (temperatures) -> motion
(positions) -> extrapolation (the driver and HDF5 out) -> cli.  The DEM
side that writes the recording is :mod:`extrapolate.dem` (a library for
YADE scripts; it imports YADE only when used).
"""
