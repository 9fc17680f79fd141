"""What is judged from the files (with extrapolate.observables): compare
(an extrapolation against the DEM and its twins), heating (a bed heated
through its wall), study and sweep (many extrapolations of one recording),
timing (what the DEM and the extrapolation cost), trust (the check of a
recording's assumption).
"""
