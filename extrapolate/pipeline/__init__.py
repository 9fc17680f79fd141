"""The pipeline above the files and the method: a recording read, its
collision tables built (tables), and the extrapolation file written from
them (run).  It imports files and method; neither imports it."""
