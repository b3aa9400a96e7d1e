"""The eigen stage: linearisation of the tyre about its current (static) state, contact
removed, and its lowest eigenpairs.

The tangent stiffness of the solids and of the follower pressure (N/m) and the consistent
mass (kg) are assembled at the deformed state, the rim DOFs removed, both symmetrised, and
``eigsh`` runs in shift-invert mode about ``-(2 pi 5 Hz)^2`` with one sparse factorisation
(:func:`~._linalg.factorize`) as ``OPinv``. Modes are mass-normalised (kg^-1/2).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import scipy.sparse as sp

from ._linalg import factorize
from ._model import TyreModel
from ._progress import Progress

__all__ = ["ModalResult", "eigen", "tangent_compliance", "tangent_stiffness"]


class ModalResult(NamedTuple):
    """Eigenpairs of the linearised tyre.

    Attributes
    ----------
    omega : (n_modes,) ndarray
        Angular eigenfrequencies, rad/s, ascending.
    modes : (n_points, 3, n_modes) ndarray
        Mass-normalised mode shapes (zero on the rim), kg^-1/2.
    mass : (3 n_points, 3 n_points) csr_matrix
        Consistent mass of the tyre, kg (all DOFs, rim included).
    asymmetry : float
        ``||K - K^T|| / ||K||`` (Frobenius) of the tangent before symmetrisation.
    n_solves : int
        Shift-invert solves ARPACK asked for.
    compliance : (k, k) ndarray or None
        Static compliance ``K^-1`` of the same (symmetrised, rim-fixed) tangent at the
        DOFs asked for by ``compliance_dofs``, m/N (None when none were asked for).
    """

    omega: np.ndarray
    modes: np.ndarray
    mass: sp.csr_matrix
    asymmetry: float
    n_solves: int
    compliance: np.ndarray | None = None


def eigen(
    model: TyreModel,
    n_modes: int | None,
    max_frequency_hz: float,
    progress: Progress,
    compliance_dofs: np.ndarray | None = None,
) -> ModalResult:
    """Lowest eigenpairs of the linearised tyre about the current state, contact removed.

    Parameters
    ----------
    model : TyreModel
        The model in its static state.
    n_modes : int or None
        Number of eigenpairs; None: all up to ``max_frequency_hz`` (the mode count grows by
        25 % + 10 until the cut-off is reached).
    max_frequency_hz : float
        Cut-off when ``n_modes`` is None, Hz.
    progress : Progress
        Stage reporting (solve count every 50 solves).
    compliance_dofs : (k,) int array, optional
        Global DOF numbers (``3 node + component``) at which the static compliance
        ``K^-1`` of the tangent the modes come from is returned (one more factorisation,
        of ``K``: :func:`tangent_compliance`); the residual flexibility of the truncated
        modes is that minus their modal part.

    Returns
    -------
    ModalResult

    Raises
    ------
    RuntimeError
        If an eigenvalue is not positive (unstable loaded state or an unfixed rim).
    """
    import scipy.sparse.linalg as spla

    n = model.n
    parts, K = model.assemble(matrix=True, items=[*model.solids, model.pressure])
    M_all = model.mass().tocsr()  # assembled once: the eigen problem and the basis' mass
    keep = model.free[model.free < 3 * n]  # the road's centre point is not part of the tyre
    K = K.tocsr()[keep][:, keep]
    M = M_all[keep][:, keep]
    asym = float(spla.norm(K - K.T) / spla.norm(K))
    K = ((K + K.T) * 0.5).tocsr()  # the same as tangent_stiffness(model)
    M = ((M + M.T) * 0.5).tocsr()
    progress.stage("assembly")
    sigma = -((2 * np.pi * 5.0) ** 2)
    A = (K - sigma * M).tocsr()
    A.sort_indices()
    op, free = factorize(A)

    count = [0]

    def matvec(b):
        count[0] += 1
        if count[0] % 50 == 0:
            progress.note(solves=count[0])
        return op(b)

    OPinv = spla.LinearOperator(A.shape, matvec=matvec, dtype=float)
    w_cut = (2 * np.pi * max_frequency_hz) ** 2
    k = int(n_modes) if n_modes is not None else 800
    while True:
        k = min(k, A.shape[0] - 2)
        vals, vecs = spla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", OPinv=OPinv)
        order = np.argsort(vals)
        vals, vecs = vals[order], vecs[:, order]
        if n_modes is not None or vals[-1] >= w_cut or k >= A.shape[0] - 2:
            break
        k = int(k * 1.25) + 10
    if n_modes is None:
        sel = vals <= w_cut
        vals, vecs = vals[sel], vecs[:, sel]
    if np.any(vals <= 0):
        raise RuntimeError(
            f"the linearised tyre has {int(np.sum(vals <= 0))} non-positive eigenvalue(s): "
            "the loaded state is unstable or the rim is not fixed"
        )
    # mass-normalise exactly (ARPACK returns M-orthonormal vectors to its tolerance)
    nrm = np.sqrt(np.einsum("ij,ij->j", vecs, M @ vecs))
    vecs = vecs / nrm
    modes = np.zeros((3 * n, vecs.shape[1]))
    modes[keep] = vecs
    free()
    progress.stage("eigen solve")
    comp = None
    if compliance_dofs is not None:
        comp = tangent_compliance(K, keep, compliance_dofs)
    Mfull = M_all[: 3 * n, : 3 * n]
    return ModalResult(np.sqrt(vals), modes.reshape(n, 3, -1), Mfull, asym, count[0], comp)


def tangent_stiffness(model: TyreModel) -> tuple[sp.csr_matrix, np.ndarray]:
    """The tangent the modal solve uses: solids + follower pressure at the current state,
    contact excluded, rim DOFs removed, symmetrised.

    Parameters
    ----------
    model : TyreModel
        The model in its static state.

    Returns
    -------
    K : (nf, nf) csr_matrix
        Tangent stiffness on the kept DOFs, N/m.
    keep : (nf,) int array
        Their global DOF numbers (``3 node + component``, tyre points only).
    """
    _, K = model.assemble(matrix=True, items=[*model.solids, model.pressure])
    keep = model.free[model.free < 3 * model.n]
    K = K.tocsr()[keep][:, keep]
    return ((K + K.T) * 0.5).tocsr(), keep


def tangent_compliance(K: sp.spmatrix, keep: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    """Static compliance ``K^-1[dofs, dofs]`` of a rim-fixed tangent, m/N (symmetric part).

    Parameters
    ----------
    K : (nf, nf) sparse matrix
        Symmetric tangent stiffness on the kept DOFs, N/m.
    keep : (nf,) int array
        Global DOF number of each row of ``K``.
    dofs : (k,) int array
        Global DOF numbers wanted (each must be kept, i.e. not on the rim).

    Returns
    -------
    (k, k) ndarray
        ``K^-1`` restricted to ``dofs``, symmetrised, m/N: one factorisation, k solves.
    """
    from ._linalg import solve_columns

    dofs = np.asarray(dofs, dtype=np.int64)
    pos = np.searchsorted(keep, dofs)
    if np.any(pos >= keep.size) or np.any(keep[np.minimum(pos, keep.size - 1)] != dofs):
        raise ValueError("compliance DOFs must be free DOFs of the tyre (not on the rim)")
    B = np.zeros((keep.size, dofs.size))
    B[pos, np.arange(dofs.size)] = 1.0
    X = solve_columns(K.tocsr(), B)[pos]
    return 0.5 * (X + X.T)
