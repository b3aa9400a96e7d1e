"""Residual flexibility of a truncated modal basis at the contact nodes (docs/residual.md).

With the rim fixed and mass-normalised modes, the static compliance of the tyre is the sum
over all its modes, ``K^-1 = sum_j phi_j phi_j^T / omega_j^2``. A basis keeps the lowest N;
the part it drops at the contact nodes' vertical DOFs is

``R = K^-1[c, c] - Phi_c diag(1 / omega^2) Phi_c^T``  (nc x nc, m/N),

the sum over the truncated modes, symmetric and positive semi-definite. It is what the
truncation misses quasi-statically; the contact loop adds it to the instantaneous
compliance (the truncated modes lie above the excitation band, so they respond
statically).
"""

from __future__ import annotations

import numpy as np

__all__ = ["residual_flexibility", "residual_summary"]


def residual_flexibility(
    compliance: np.ndarray, phi_c: np.ndarray, omega: np.ndarray
) -> np.ndarray:
    """``R = compliance - phi_c diag(1/omega^2) phi_c^T``, symmetrised, m/N.

    Parameters
    ----------
    compliance : (nc, nc) array
        Static compliance ``K^-1`` of the tangent the modes come from at the contact DOFs,
        m/N.
    phi_c : (nc, N) array
        Mass-normalised mode rows of those DOFs, kg^-1/2.
    omega : (N,) array
        Angular eigenfrequencies, rad/s.

    Returns
    -------
    (nc, nc) ndarray
        The residual flexibility, m/N (symmetric part).
    """
    compliance = np.asarray(compliance, dtype=float)
    phi_c = np.asarray(phi_c, dtype=float)
    omega = np.asarray(omega, dtype=float)
    nc = compliance.shape[0]
    if compliance.shape != (nc, nc) or phi_c.shape != (nc, omega.size):
        raise ValueError(
            f"compliance must be (nc, nc) and phi_c (nc, N): got {compliance.shape}, "
            f"{phi_c.shape} with N = {omega.size}"
        )
    R = compliance - (phi_c / omega**2) @ phi_c.T
    return 0.5 * (R + R.T)


def residual_summary(R: np.ndarray, compliance: np.ndarray | None = None) -> dict[str, float]:
    """Eigenvalue range of a residual flexibility (and its share of the full compliance).

    Parameters
    ----------
    R : (nc, nc) array
        Residual flexibility, m/N.
    compliance : (nc, nc) array, optional
        The full static compliance it came from, m/N.

    Returns
    -------
    dict
        ``eig_min``, ``eig_max`` (m/N), ``eig_min_rel`` (= eig_min / eig_max; a value
        below about -1e-8 means R is not positive semi-definite: a K that is not the one
        the modes come from), ``diag_share`` (mean of diag(R) / diag(compliance)).
    """
    ev = np.linalg.eigvalsh(0.5 * (R + R.T))
    out = {
        "eig_min": float(ev[0]),
        "eig_max": float(ev[-1]),
        "eig_min_rel": float(ev[0] / ev[-1]) if ev[-1] > 0 else float("nan"),
    }
    if compliance is not None:
        out["diag_share"] = float(np.mean(np.diag(R) / np.diag(compliance)))
    return out
