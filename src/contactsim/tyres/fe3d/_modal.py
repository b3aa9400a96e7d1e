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

__all__ = ["ModalResult", "eigen"]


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
    """

    omega: np.ndarray
    modes: np.ndarray
    mass: sp.csr_matrix
    asymmetry: float
    n_solves: int


def eigen(
    model: TyreModel,
    n_modes: int | None,
    max_frequency_hz: float,
    progress: Progress,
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
    K = ((K + K.T) * 0.5).tocsr()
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
    Mfull = M_all[: 3 * n, : 3 * n]
    return ModalResult(np.sqrt(vals), modes.reshape(n, 3, -1), Mfull, asym, count[0])
