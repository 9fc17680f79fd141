"""numba's njit with an on-disk cache where one can be written.

numba refuses ``cache=True`` at import time when neither the package's
``__pycache__`` nor the user-wide cache folder is writable (a read-only
install, a home without a cache folder); the kernels then compile at first
use in every process instead (a few seconds) rather than failing.
"""
from __future__ import annotations

import numba


def njit(**options):
    """numba.njit(cache=True, **options), or without the cache if numba
    finds nowhere to write it."""
    def decorate(fn):
        try:
            return numba.njit(cache=True, **options)(fn)
        except RuntimeError as e:            # "cannot cache function ...: no locator available"
            if "cannot cache" not in str(e):
                raise
            return numba.njit(**options)(fn)
    return decorate
