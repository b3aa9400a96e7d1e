"""The state-space eigenproblem of a damped gyroscopic modal system (Eqs. 15-28).

``eta'' + D~ eta' + K~ eta = Phi^T f`` becomes ``A y' + B y = Phi_bar^T f`` with
``A = [[D~, I], [I, 0]]``, ``B = [[K~, 0], [0, -I]]``. The right eigenvectors v of
``(s A + B) v = 0`` are those of the companion matrix ``C = -A^-1 B = [[0, I], [-K~, -D~]]``;
the left eigenvectors w follow from the left eigenvectors u of C as ``w^T = u^H A^-1``, so
that ``a_r = w_r^T A v_r = u_r^H v_r``. Then (Eq. 28 with its missing 1/a_r)
``G(t) = 2 Re(L diag(exp(s t)) R)`` over one pole of each conjugate pair, with
``L = Phi_r V_top`` and ``R = diag(weight / a) U_bot^H Phi_e^T``.

Used by :class:`contactsim.rolling.RollingTyre` and by any modal system with the same
structure (e.g. :func:`contactsim.contact._synthetic.synthetic_system`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

__all__ = ["StateSpaceEigen", "solve_state_space"]


@dataclass
class StateSpaceEigen:
    """Kept poles and eigenvector blocks of a state-space eigensolution.

    Attributes
    ----------
    poles : (m,) complex ndarray
        One pole of each conjugate pair (Im s > 0) plus the real poles, sorted by |Im s|
        then Re s, 1/s.
    V_top : (N, m) complex ndarray
        Displacement block of the right eigenvectors.
    U_bot : (N, m) complex ndarray
        ``(U^H)_bottom^H`` of the biorthonormalised left eigenvectors of the companion
        matrix: ``R = diag(scale) U_bot^H Phi_e^T``.
    scale : (m,) complex ndarray
        ``weight / a_r`` (weight 1 for complex poles, 1/2 for real ones).
    diagnostics : dict
        ``offdiag_WAV`` (largest relative off-diagonal of W^T A V), cluster counts,
        ``n_real_poles``, ``min_abs_a``, ``max_re_pole`` (1/s).
    """

    poles: np.ndarray
    V_top: np.ndarray
    U_bot: np.ndarray
    scale: np.ndarray
    diagnostics: dict

    def factors(self, rows_r: np.ndarray, rows_e: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(L, R)`` with ``g(t) = 2 Re(L diag(exp(poles t)) R)``.

        Parameters
        ----------
        rows_r, rows_e : (n_r, N) and (n_e, N) ndarray
            Mode-shape rows of the response and excitation DOFs, m/sqrt(kg) per unit modal
            coordinate (mass-normalised modes).

        Returns
        -------
        L : (n_r, m) complex ndarray, m/sqrt(kg)
        R : (m, n_e) complex ndarray, 1/(sqrt(kg) s)
        """
        L = np.asarray(rows_r) @ self.V_top
        R = self.scale[:, None] * (self.U_bot.conj().T @ np.asarray(rows_e).T)
        return L, R


def solve_state_space(Dt: np.ndarray, Kt: np.ndarray, cluster_tol: float = 1e-6) -> StateSpaceEigen:
    """Eigensolution of ``eta'' + Dt eta' + Kt eta = q`` in state space (Eqs. 16-21).

    Right eigenvectors from the companion matrix ``C = [[0, I], [-Kt, -Dt]]``, left ones
    biorthonormalised within clusters of close poles (so that ``W^T A V`` is diagonal
    there), conjugate pairs reduced to the pole with Im s > 0, real poles kept at weight 1/2.

    Parameters
    ----------
    Dt : (N, N) ndarray
        Damping-plus-gyroscopic matrix D~, 1/s.
    Kt : (N, N) ndarray
        Stiffness matrix K~, 1/s^2.
    cluster_tol : float
        Relative distance below which poles form one cluster (``tol * max(|s|, 1)``).

    Returns
    -------
    StateSpaceEigen
        Kept poles, eigenvector blocks and diagnostics; :meth:`StateSpaceEigen.factors`
        gives ``(L, R)`` for any response/excitation rows.

    Raises
    ------
    RuntimeError
        If the poles do not come in conjugate pairs (the matrices are not real).
    """
    Dt = np.asarray(Dt, dtype=float)
    Kt = np.asarray(Kt, dtype=float)
    if Dt.ndim != 2 or Dt.shape[0] != Dt.shape[1] or Kt.shape != Dt.shape:
        raise ValueError(f"Dt and Kt must be square and alike, got {Dt.shape} and {Kt.shape}")
    N = Dt.shape[0]
    C = np.zeros((2 * N, 2 * N))
    C[:N, N:] = np.eye(N)
    C[N:, :N] = -Kt
    C[N:, N:] = -Dt
    s, U, V = sla.eig(C, left=True, right=True)
    # U^H C = s U^H ; a_r = u_r^H v_r ; biorthonormalise within clusters of close poles
    Y = U.conj().T @ V
    a = np.diag(Y).copy()
    scale_s = np.maximum(np.abs(s), 1.0)
    clusters = _clusters(s, cluster_tol)
    # Within a cluster replace U^H by Y_cc^-1 U_c^H so that W^T A V is the identity there
    Uh = U.conj().T
    for c in clusters:
        Ycc = Y[np.ix_(c, c)]
        Uh[c] = np.linalg.solve(Ycc, Uh[c])
        Y[c] = np.linalg.solve(Ycc, Y[c])  # rows of the new W^T A V = Uh V, without a product
        a[c] = 1.0
    d = np.abs(np.diag(Y))
    off = np.abs(Y - np.diag(np.diag(Y)))
    offdiag = float(off.max() / d.max()) if d.size else 0.0
    # conjugate-pair reduction: keep Im > 0; real poles carry weight 1/2
    tol_real = 1e-12 * scale_s
    pos = s.imag > tol_real
    real = np.abs(s.imag) <= tol_real
    if 2 * int(pos.sum()) + int(real.sum()) != 2 * N:
        raise RuntimeError("poles do not come in conjugate pairs: the state matrix is not real?")
    keep = np.flatnonzero(pos | real)
    keep_sorted = keep[np.lexsort((s[keep].real, np.abs(s[keep].imag)))]
    weight = np.where(real[keep_sorted], 0.5, 1.0)
    Uh_keep = Uh[keep_sorted]
    # rows of U^H: R = diag(weight / a) (U^H)_bottom Phi^T ; store U_bot = (U^H)_bottom^H
    U_bot = Uh_keep[:, N:].conj().T
    diagnostics = {
        "offdiag_WAV": offdiag,
        "n_clusters": len(clusters),
        "largest_cluster": max((len(c) for c in clusters), default=1),
        "n_real_poles": int(real.sum()),
        "min_abs_a": float(np.min(np.abs(a))),
        "max_re_pole": float(np.max(s.real)),
    }
    return StateSpaceEigen(
        poles=s[keep_sorted],
        V_top=V[:N, keep_sorted],
        U_bot=U_bot,
        scale=weight / a[keep_sorted],
        diagnostics=diagnostics,
    )


def _clusters(s: np.ndarray, tol: float) -> list[np.ndarray]:
    """Groups (size > 1) of poles closer than ``tol * max(|s|, 1)`` to each other."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    scale = np.maximum(np.abs(s), 1.0)
    close = np.abs(s[:, None] - s[None, :]) <= tol * np.maximum(scale[:, None], scale[None, :])
    n_comp, labels = connected_components(csr_matrix(close), directed=False)
    counts = np.bincount(labels, minlength=n_comp)
    return [np.flatnonzero(labels == c) for c in np.flatnonzero(counts > 1)]
