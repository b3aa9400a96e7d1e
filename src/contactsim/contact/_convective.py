"""Steady convective load of the static deformation (beyond the paper; off by default).

The paper's formulation has no steady-rolling correction: on a flat road a loaded basis
keeps ``f = f0`` at every speed (CONVENTIONS section 5). Physically, material flowing at
spin Omega through the static deformation ``U0 = nodes - nodes_ref`` (fixed in the vehicle
frame) is accelerated and deformed, which adds the constant modal load

``q0 = -Phi^T (Omega^2 M U0'' + Omega C U0')``,  ``' = d/dTheta`` along the circumferential
lines, with the modal damping ``Phi^T C = D_mod Phi^T M`` (Rayleigh, mass-normalised
modes); with ``damping_form="relative"`` the damped velocity is the one relative to the
rotating material, ``U0' - e_y x U0`` (G1 - E, CONVENTIONS section 3). Its steady
response ``eta = K~^-1 q0`` moves the contact nodes by the constant ``u_conv = Phi_c eta``
(m, +z up), which shifts the pressure centroid forward with damping
(the origin of rolling resistance). In the contact loop this is a constant offset of the
gap, present from the static start onwards.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["steady_convective_displacement"]


def steady_convective_displacement(
    basis: ModalBasis,  # noqa: F821
    tyre: RollingTyre,  # noqa: F821
    node_ids: ArrayLike,
    *,
    stencil: int = 7,
) -> np.ndarray:
    """Vertical displacement (m) of ``node_ids`` under the steady convective load.

    Parameters
    ----------
    basis : ModalBasis
        The basis the tyre was reduced from: ``nodes``, ``nodes_ref``, mass, lines.
    tyre : RollingTyre
        The tyre at its spin (Omega, ``D_mod``, ``K_tilde``).
    node_ids : (nc,) int array
        Basis node ids (the contact nodes).
    stencil : int
        Finite-difference stencil along the lines (as the M-ALE operators).
    """
    from ..rolling import circumferential_derivatives, cross_ey

    if tyre.model.omega.size != basis.n_modes or not np.allclose(tyre.model.omega, basis.omega):
        raise ValueError("the tyre was not reduced from this basis (different modes)")
    U0 = np.asarray(basis.nodes, float) - np.asarray(basis.nodes_ref, float)
    d1, d2, _ = circumferential_derivatives(basis, U0, stencil)
    M = basis.mass_matrix()
    phi = basis.modes.reshape(3 * basis.n_nodes, basis.n_modes)
    p1 = phi.T @ (M @ d1.reshape(-1))
    # damping of the velocity relative to the rotating material (CONVENTIONS 3: G1 - E)
    if getattr(tyre, "damping_form", "paper") == "relative":
        pd = phi.T @ (M @ (d1 - cross_ey(U0)).reshape(-1))
    else:
        pd = p1
    p2 = phi.T @ (M @ d2.reshape(-1))
    W = float(tyre.spin)
    q0 = -(W**2 * p2 + W * (tyre.D_mod @ pd))
    eta = np.linalg.solve(tyre.K_tilde, q0)
    ids = np.asarray(node_ids, dtype=np.int64)
    return basis.modes[ids, 2, :] @ eta
