"""The files, the only modules that open HDF5: recording (the DEM's
recording, written and read: the data contract, docs/data-contract.md),
extrapolation_file (what `run` writes, and its reader), series (the period
boundaries of either kind, and the checks that a file is what it is given
as), table_store (collision tables on disk), outputs (outputs that appear
only complete), vtk (ParaView files), synthetic (recordings of a known
answer, for tests and benchmarks).
"""
