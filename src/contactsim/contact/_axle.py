"""A moving axle: the rim as a rigid body on a suspension (docs/axle.md).

The rim translates vertically by ``w(t)`` and carries the tyre; the modes of the basis are
rim-fixed, so the absolute displacement of every node is ``w e_z + Phi eta``. With the
participation ``p = Phi^T M 1_z`` (sqrt(kg)) and the tyre mass ``M_t = 1_z^T M 1_z`` (kg),
the rim translation is one more generalised coordinate of the rolling tyre:

    [I    p      ] [eta'']   [D~  0  ] [eta']   [K~  0  ] [eta]   [Phi_c^T]
    [p^T  m_u+M_t] [w''  ] + [0   c_s] [w'  ] + [0   k_s] [w  ] = [1^T    ] (f - f0)

(``m_u`` the unsprung mass besides the tyre, ``k_s``, ``c_s`` the suspension's spring and
damper). A uniform vertical translation has no circumferential derivative, so the M-ALE
convective terms (G1, S2) do not act on it, and modal damping acts on the deformation
``eta`` only. :func:`suspended_factors` solves this (N + 1)-DOF system with the same
state-space eigen-solution as the rim-fixed tyre and returns the factors of the contact
nodes' absolute displacement plus the rim's own row: the contact kernels then integrate
the axle exactly with the first-order hold on the force, like every other pole.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "AXLES",
    "DEFAULT_SUSPENSION",
    "RimCoupling",
    "Suspension",
    "rim_coupling",
    "suspended_factors",
]

#: axle models of :func:`contactsim.contact.prepare_run`
AXLES = ("suspension", "fixed")


@dataclass(frozen=True)
class Suspension:
    """A compact car's corner: the rim's rigid mass and the suspension holding it.

    Parameters
    ----------
    unsprung_mass : float
        Rigid mass moving with the rim besides the tyre (rim, hub, brake, knuckle, a share
        of the links), kg. The tyre's own mass enters through its mass matrix.
    stiffness : float
        Suspension spring rate at the wheel, N/m.
    damping : float
        Suspension damper rate at the wheel, N s/m.
    """

    unsprung_mass: float = 35.0
    stiffness: float = 25.0e3
    damping: float = 1.5e3

    def __post_init__(self) -> None:
        for name, v, zero_ok in (
            ("unsprung_mass (kg)", self.unsprung_mass, False),
            ("suspension_stiffness (N/m)", self.stiffness, False),
            ("suspension_damping (N s/m)", self.damping, True),
        ):
            ok = isinstance(v, int | float) and math.isfinite(v) and (v >= 0 if zero_ok else v > 0)
            if not ok:
                raise ValueError(
                    f"{name} must be finite and {'>=' if zero_ok else '>'} 0, got {v!r}"
                )


#: the documented defaults: 35 kg, 25 kN/m, 1.5 kN s/m
DEFAULT_SUSPENSION = Suspension()


@dataclass(eq=False)
class RimCoupling:
    """What a moving rim needs of a rolling tyre besides its contact factors.

    Attributes
    ----------
    D_tilde, K_tilde : (N, N) arrays
        Damping-plus-gyroscopic (1/s) and stiffness (1/s^2) matrices of the rim-fixed
        modal equations at the tyre's spin.
    phi_c : (nc, N) array
        Vertical mode rows of the contact nodes, m/sqrt(kg).
    participation : (N,) array
        ``Phi^T M 1_z``, sqrt(kg).
    tyre_mass : float
        ``1_z^T M 1_z``, kg.
    cluster_tol : float
        Pole clustering tolerance of the tyre's eigen-solution.
    """

    D_tilde: np.ndarray
    K_tilde: np.ndarray
    phi_c: np.ndarray
    participation: np.ndarray
    tyre_mass: float
    cluster_tol: float = 1e-6


def rim_coupling(tyre) -> RimCoupling | None:
    """The :class:`RimCoupling` of a ``RollingTyre``, or None when its model carries no
    rim participation (a model file written before it was stored)."""
    model = getattr(tyre, "model", None)
    if model is None or getattr(tyre, "D_tilde", None) is None:
        return None
    p = getattr(model, "rim_participation", None)
    mt = getattr(model, "tyre_mass", None)
    if p is None or mt is None:
        return None
    p = np.asarray(p, dtype=float).ravel()
    if p.size != model.n_modes or not np.all(np.isfinite(p)) or not mt > 0:
        return None
    rows = model.phi[model.contact_index, 2]
    return RimCoupling(
        D_tilde=np.asarray(tyre.D_tilde, dtype=float),
        K_tilde=np.asarray(tyre.K_tilde, dtype=float),
        phi_c=np.ascontiguousarray(rows, dtype=float),
        participation=p,
        tyre_mass=float(mt),
    )


def suspended_factors(
    rim: RimCoupling, suspension: Suspension, *, cache: bool = True
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Poles and factors of the tyre on a moving rim (the (N + 1)-DOF system above).

    With ``cache`` (default) the result is kept in the eigen cache
    (:func:`contactsim.rolling.eigen_cache_dir`), keyed by the system's matrices: a
    second run of the same tyre, speed, damping and suspension reads it instead of
    solving the (2N + 2)-state eigenproblem again.

    Returns
    -------
    poles : (m + 1,) complex array
        One pole of each conjugate pair plus the real ones, 1/s.
    L : (nc, m + 1) complex array
        Absolute vertical displacement of the contact nodes (rim translation plus the
        rim-fixed deformation), ``g(t) = 2 Re(L diag(exp(s t)) R)`` in m/(N s).
    R : (m + 1, nc) complex array
        Right factors of the contact forces.
    lw : (m + 1,) complex array
        The rim translation's row: ``w = 2 Re(lw z)``, m.
    """
    from ..rolling import eigen_cache_key, load_eigen_entry, solve_state_space, store_eigen_entry

    p = rim.participation
    N = p.size
    m_eff = suspension.unsprung_mass + rim.tyre_mass - float(p @ p)
    if not m_eff > 0:
        raise ValueError(
            f"unsprung mass + tyre mass - |Phi^T M 1_z|^2 = {m_eff:.4g} kg must be > 0"
        )
    # M_q^-1 of [[I, p], [p^T, m_u + M_t]] by its Schur complement m_eff
    Minv = np.empty((N + 1, N + 1))
    Minv[:N, :N] = np.eye(N) + np.outer(p, p) / m_eff
    Minv[:N, N] = Minv[N, :N] = -p / m_eff
    Minv[N, N] = 1.0 / m_eff
    Dq = np.zeros((N + 1, N + 1))
    Kq = np.zeros((N + 1, N + 1))
    Dq[:N, :N], Kq[:N, :N] = rim.D_tilde, rim.K_tilde
    Dq[N, N], Kq[N, N] = suspension.damping, suspension.stiffness
    nc = rim.phi_c.shape[0]
    B = np.empty((nc, N + 1))  # rows: the contact nodes' absolute displacement
    B[:, :N], B[:, N] = rim.phi_c, 1.0
    A_d, A_k, B_x = Minv @ Dq, Minv @ Kq, B @ Minv.T
    names = ("poles", "L", "R", "lw")
    key = eigen_cache_key(
        "suspended", {"D": A_d, "K": A_k, "B": B, "Bx": B_x}, {"cluster_tol": rim.cluster_tol}
    )
    if cache:
        hit = load_eigen_entry(key, names)
        if hit is not None:
            a = hit[0]
            return a["poles"], a["L"], a["R"], a["lw"]
    eig = solve_state_space(A_d, A_k, rim.cluster_tol)
    L, R = eig.factors(B, B_x)  # excitation rows (M_q^-1 B^T)^T
    e_w = np.zeros((1, N + 1))
    e_w[0, N] = 1.0
    lw = (e_w @ eig.V_top)[0]
    if cache:
        arrays = {"poles": eig.poles, "L": L, "R": R, "lw": lw}
        store_eigen_entry(key, arrays, {"kind": "suspended"})
    return eig.poles, L, R, lw
