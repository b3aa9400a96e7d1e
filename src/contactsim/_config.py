"""Numba flags, cache settings and physical defaults (with units) in one place.

Nothing here imports Numba: the kernels modules import :data:`NJIT_FLAGS` and call
``numba.njit(**NJIT_FLAGS)``, so importing :mod:`contactsim` stays light.
"""

from __future__ import annotations

import os

__all__ = [
    "NJIT_FLAGS",
    "FASTMATH_FLAGS",
    "DEFAULT_ALPHA",
    "DEFAULT_BETA",
    "DEFAULT_STENCIL",
    "DEFAULT_TREAD_MODULUS",
    "DEFAULT_TREAD_THICKNESS",
    "KMH",
]

#: fastmath flags without ``nnan``/``ninf``: kernels that check for NaN/Inf stay correct.
FASTMATH_FLAGS = {"nsz", "arcp", "contract", "afn", "reassoc"}

#: Flags for every serial ``@njit`` kernel of the package. Caching is on unless
#: ``CONTACTSIM_NUMBA_CACHE=0``; set ``NUMBA_CACHE_DIR`` to keep the cache in a stable place.
NJIT_FLAGS = {
    "cache": os.environ.get("CONTACTSIM_NUMBA_CACHE", "1") != "0",
    "fastmath": FASTMATH_FLAGS,
    "nogil": True,
    "error_model": "numpy",
}

#: Rayleigh mass coefficient of the paper, 1/s.
DEFAULT_ALPHA = 30.0
#: Rayleigh stiffness coefficient of the paper, s.
DEFAULT_BETA = 1.0e-4
#: Finite-difference stencil width along circumferential lines (points).
DEFAULT_STENCIL = 7
#: Tread rubber Young's modulus for the Winkler layer, Pa.
DEFAULT_TREAD_MODULUS = 5.0e6
#: Tread rubber thickness for the Winkler layer, m.
DEFAULT_TREAD_THICKNESS = 8.0e-3
#: One km/h in m/s.
KMH = 1.0 / 3.6
