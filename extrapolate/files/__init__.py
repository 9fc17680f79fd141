"""The files: recording (the DEM's recording, written and read: the data
contract, docs/data-contract.md), outputs (outputs that appear only
complete), vtk (ParaView files), synthetic (recordings of a known answer,
for tests and benchmarks).
"""
