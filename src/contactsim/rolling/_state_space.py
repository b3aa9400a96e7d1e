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

from ._blas import eigen_blas_threads

__all__ = ["EIG_METHODS", "StateSpaceEigen", "solve_state_space", "state_space_poles"]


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


#: eigenvector routes of :func:`solve_state_space`
EIG_METHODS = ("right", "left")


def solve_state_space(
    Dt: np.ndarray, Kt: np.ndarray, cluster_tol: float = 1e-6, method: str = "left"
) -> StateSpaceEigen:
    """Eigensolution of ``eta'' + Dt eta' + Kt eta = q`` in state space (Eqs. 16-21).

    Right eigenvectors V of the companion matrix ``C = [[0, I], [-Kt, -Dt]]``; the rows of
    the left eigenvectors that the factors need come from one of two routes:

    ``"right"`` (what :class:`RollingTyre` uses)
        ``U^H = V^-1``: one LU factorisation of V and a solve for the N columns of the
        bottom block, ``(U^H)_bottom = V^-1 [0; I]``. Biorthonormal by construction
        (``W^T A V = I``, also within clusters of close poles); about half the work of
        the left route (LAPACK computes no left eigenvectors).
    ``"left"`` (default here, so that existing callers get the same bits)
        Left and right eigenvectors from LAPACK, biorthonormalised within clusters of
        close poles (so that ``W^T A V`` is diagonal there).

    Conjugate pairs are reduced to the pole with Im s > 0; real poles are kept at
    weight 1/2. LAPACK runs on ``$CONTACTSIM_EIGEN_THREADS`` BLAS threads (default 1:
    :mod:`contactsim.rolling._blas`).

    Parameters
    ----------
    Dt : (N, N) ndarray
        Damping-plus-gyroscopic matrix D~, 1/s.
    Kt : (N, N) ndarray
        Stiffness matrix K~, 1/s^2.
    cluster_tol : float
        Relative distance below which poles form one cluster (``tol * max(|s|, 1)``).
    method : {"right", "left"}
        Route to the left eigenvector rows (see above).

    Returns
    -------
    StateSpaceEigen
        Kept poles, eigenvector blocks and diagnostics; :meth:`StateSpaceEigen.factors`
        gives ``(L, R)`` for any response/excitation rows. ``diagnostics["offdiag_WAV"]``
        is the largest relative off-diagonal of ``W^T A V`` (route ``"left"``) or the
        relative error of ``V^-1 V z = z`` over 4 random probes z (route ``"right"``);
        ``min_abs_a`` is the smallest ``|u_r^H v_r|`` of unit eigenvectors, the reciprocal
        condition number of the worst-conditioned pole.

    Raises
    ------
    RuntimeError
        If the poles do not come in conjugate pairs (the matrices are not real).
    """
    Dt = np.asarray(Dt, dtype=float)
    Kt = np.asarray(Kt, dtype=float)
    if Dt.ndim != 2 or Dt.shape[0] != Dt.shape[1] or Kt.shape != Dt.shape:
        raise ValueError(f"Dt and Kt must be square and alike, got {Dt.shape} and {Kt.shape}")
    if method not in EIG_METHODS:
        raise ValueError(f"method must be one of {EIG_METHODS}, got {method!r}")
    N = Dt.shape[0]
    C = _companion(Dt, Kt)
    with eigen_blas_threads():
        if method == "left":
            s, U, V = sla.eig(C, left=True, right=True, overwrite_a=True, check_finite=False)
        else:
            s, V = sla.eig(C, left=False, right=True, overwrite_a=True, check_finite=False)
        clusters = _clusters(s, cluster_tol)
        keep, weight, n_real = _kept_poles(s, N)
        if method == "left":
            Uh_bot, a_keep, offdiag, min_a = _left_route(s, U, V, clusters, keep, N)
        else:
            Uh_bot, offdiag, min_a = _right_route(s, V, Dt, keep, N)
            a_keep = np.ones(keep.size)
    diagnostics = {
        "offdiag_WAV": offdiag,
        "n_clusters": len(clusters),
        "largest_cluster": max((len(c) for c in clusters), default=1),
        "n_real_poles": n_real,
        "min_abs_a": min_a,
        "max_re_pole": float(np.max(s.real)),
        "method": method,
    }
    return StateSpaceEigen(
        poles=s[keep],
        V_top=V[:N, keep],
        U_bot=Uh_bot.conj().T,
        scale=weight / a_keep,
        diagnostics=diagnostics,
    )


def _companion(Dt: np.ndarray, Kt: np.ndarray) -> np.ndarray:
    N = Dt.shape[0]
    C = np.zeros((2 * N, 2 * N))
    C[:N, N:] = np.eye(N)
    C[N:, :N] = -Kt
    C[N:, N:] = -Dt
    return C


def state_space_poles(
    Dt: np.ndarray, Kt: np.ndarray, cache: bool = False
) -> tuple[np.ndarray, str]:
    """The kept poles of :func:`solve_state_space` without eigenvectors.

    ``scipy.linalg.eigvals`` of the companion matrix (about a third of the work of the
    eigensolution with vectors; the poles agree with it to rounding), optionally through
    the on-disk eigen cache (:mod:`contactsim.rolling._factor_cache`).

    Parameters
    ----------
    Dt : (N, N) ndarray
        D~, 1/s.
    Kt : (N, N) ndarray
        K~, 1/s^2.
    cache : bool
        Read and write the eigen cache.

    Returns
    -------
    poles : (m,) complex ndarray
        One pole of each conjugate pair plus the real poles, sorted by |Im s| then Re s,
        1/s.
    source : {"cache", "computed"}
    """
    from ._factor_cache import cache_key, load_entry, store_entry

    Dt = np.asarray(Dt, dtype=float)
    Kt = np.asarray(Kt, dtype=float)
    if Dt.ndim != 2 or Dt.shape[0] != Dt.shape[1] or Kt.shape != Dt.shape:
        raise ValueError(f"Dt and Kt must be square and alike, got {Dt.shape} and {Kt.shape}")
    key = None
    if cache:
        key = cache_key("poles", {"Dt": Dt, "Kt": Kt}, {"method": "eigvals"})
        hit = load_entry(key, ("poles",))
        if hit is not None:
            poles = hit[0]["poles"]
            if poles.ndim == 1 and np.iscomplexobj(poles) and np.all(np.isfinite(poles)):
                return poles, "cache"
    with eigen_blas_threads():
        s = sla.eigvals(_companion(Dt, Kt), overwrite_a=True, check_finite=False)
    keep, _, _ = _kept_poles(s, Dt.shape[0])
    poles = s[keep]
    if key is not None:
        store_entry(key, {"poles": poles}, {})
    return poles, "computed"


def _kept_poles(s: np.ndarray, N: int) -> tuple[np.ndarray, np.ndarray, int]:
    """Indices of the kept poles (Im s > 0 and the real ones), sorted by |Im s| then Re s,
    their weights (1 complex, 1/2 real) and the number of real poles."""
    tol_real = 1e-12 * np.maximum(np.abs(s), 1.0)
    pos = s.imag > tol_real
    real = np.abs(s.imag) <= tol_real
    if 2 * int(pos.sum()) + int(real.sum()) != 2 * N:
        raise RuntimeError("poles do not come in conjugate pairs: the state matrix is not real?")
    keep = np.flatnonzero(pos | real)
    keep = keep[np.lexsort((s[keep].real, np.abs(s[keep].imag)))]
    return keep, np.where(real[keep], 0.5, 1.0), int(real.sum())


def _left_route(s, U, V, clusters, keep, N):
    """``(U^H)_bottom`` rows of the kept poles from LAPACK's left eigenvectors,
    biorthonormalised within clusters; ``a_r``, off-diagonal of W^T A V, min |a|."""
    # U^H C = s U^H ; a_r = u_r^H v_r ; biorthonormalise within clusters of close poles
    Y = U.conj().T @ V
    a = np.diag(Y).copy()
    min_a = float(np.min(np.abs(a)))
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
    return Uh[keep, N:], a[keep], offdiag, min_a


def _right_route(s, V, Dt, keep, N):
    """``(U^H)_bottom = (V^-1)[keep, N:]`` by one LU of V; probe error of V^-1 V = I and
    the smallest reciprocal pole condition number of the kept poles."""
    lu = sla.lu_factor(V, check_finite=False)
    rhs = np.zeros((2 * N, N), dtype=V.dtype)
    rhs[N:] = np.eye(N)
    Uh_bot = sla.lu_solve(lu, rhs, check_finite=False)[keep]
    z = np.random.default_rng(0).standard_normal((2 * N, 4))
    back = sla.lu_solve(lu, V @ z, check_finite=False)
    offdiag = float(np.abs(back - z).max() / np.abs(z).max())
    # top block of the left rows from the bottom one: u_top^H = u_bot^H (s I + Dt)
    Uh_top = s[keep, None] * Uh_bot + Uh_bot @ Dt
    row_norm = np.sqrt(np.sum(np.abs(Uh_top) ** 2 + np.abs(Uh_bot) ** 2, axis=1))
    col_norm = np.linalg.norm(V[:, keep], axis=0)
    min_a = float(np.min(1.0 / (row_norm * col_norm))) if keep.size else 1.0
    return Uh_bot, offdiag, min_a


def _clusters(s: np.ndarray, tol: float) -> list[np.ndarray]:
    """Groups (size > 1) of poles closer than ``tol * max(|s|, 1)`` to each other."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    scale = np.maximum(np.abs(s), 1.0)
    close = np.abs(s[:, None] - s[None, :]) <= tol * np.maximum(scale[:, None], scale[None, :])
    n_comp, labels = connected_components(csr_matrix(close), directed=False)
    counts = np.bincount(labels, minlength=n_comp)
    return [np.flatnonzero(labels == c) for c in np.flatnonzero(counts > 1)]
