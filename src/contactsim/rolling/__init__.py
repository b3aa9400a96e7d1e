"""Rotation in the vehicle-fixed frame: FD operators along circumferential lines, the
M-ALE operators, the reduced RollingModel, the state-space eigenproblem (RollingTyre),
closed-form Green's functions, receptance and Campbell data."""

from ._campbell import campbell
from ._fd import fornberg_weights, periodic_derivative_matrices
from ._green import GreenFunction, green_via_ifft
from ._model import RollingModel
from ._operators import circumferential_derivatives, rolling_operators
from ._tyre import RollingTyre, UnstablePoleError, damping_matrix, state_matrices

__all__ = [
    "GreenFunction",
    "RollingModel",
    "RollingTyre",
    "UnstablePoleError",
    "campbell",
    "circumferential_derivatives",
    "damping_matrix",
    "fornberg_weights",
    "green_via_ifft",
    "periodic_derivative_matrices",
    "rolling_operators",
    "state_matrices",
]
