"""Shared numerics with no physics attached: finite-difference weights on non-uniform grids
(Fornberg) and periodic derivative operators along closed lines.

Used by :mod:`contactsim.rolling` (M-ALE operators, rolling radius) and
:mod:`contactsim.tyres.ring` (loaded ring's rolling radius); imports only NumPy and SciPy.
"""

from ._fd import fornberg_weights, periodic_derivative_matrices

__all__ = ["fornberg_weights", "periodic_derivative_matrices"]
