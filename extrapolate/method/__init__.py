"""The method: from a recording to temperatures, period after period, on arrays.

pairing (the bijection f_ext between a period's end and a start), collisions
(the recorded contacts as a table of collisions), replay (the schemes that
integrate conduction through a table), chain (which recorded period follows
which), motion (positions carried by the pairing), conductance (the contact
laws), thermal_case (a new initial field or material on the same
recording), extrapolation (the settings, the period kernel, the replay of
the recorded periods).  Nothing here opens a file: extrapolate.pipeline
joins the method to the files.
"""
