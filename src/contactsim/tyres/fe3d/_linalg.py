"""Sparse direct solves of the FE pipeline: MKL Pardiso (pypardiso) when installed, else
SciPy's SuperLU with a :class:`SlowSolverWarning`.

pypardiso is x86-64 only and part of the ``[fe]`` extra; the fallback gives the same
solutions to round-off, more slowly and with more memory on the default mesh.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np
import scipy.sparse as sp

__all__ = ["SlowSolverWarning", "factorize", "solve_columns", "spsolve"]


class SlowSolverWarning(UserWarning):
    """pypardiso is not installed: the FE build uses SciPy's (slower) sparse LU."""


def _pypardiso():
    """The pypardiso module, or None (with a :class:`SlowSolverWarning`) if missing."""
    try:
        import pypardiso
    except ImportError:
        warnings.warn(
            "pypardiso is not installed: the FE tyre build uses SciPy's SuperLU (slower, "
            "more memory); pip install 'contactsim[fe]' on x86-64 for MKL Pardiso",
            SlowSolverWarning,
            stacklevel=3,
        )
        return None
    return pypardiso


def spsolve(A: sp.spmatrix, b: np.ndarray) -> np.ndarray:
    """Solve ``A x = b`` for a sparse square ``A`` (one right-hand side).

    Parameters
    ----------
    A : (n, n) sparse matrix
        System matrix (here a tangent stiffness, N/m).
    b : (n,) ndarray
        Right-hand side (here a residual force, N).

    Returns
    -------
    (n,) ndarray
        The solution (here a displacement increment, m).
    """
    pypardiso = _pypardiso()
    if pypardiso is not None:
        return pypardiso.spsolve(A.tocsr(), b)
    import scipy.sparse.linalg as spla

    return spla.spsolve(A.tocsc(), b)


def factorize(
    A: sp.csr_matrix,
) -> tuple[Callable[[np.ndarray], np.ndarray], Callable[[], None]]:
    """Factorise ``A`` once for repeated solves (the shift-invert operator of ``eigsh``).

    Parameters
    ----------
    A : (n, n) csr_matrix
        Symmetric system matrix with sorted indices (here ``K - sigma M``).

    Returns
    -------
    solve : callable
        ``solve(b)`` returns ``A^-1 b`` for one right-hand side ``b`` (any shape with n
        entries), an (n,) ndarray.
    free : callable
        Releases the factorisation's memory (a no-op for SuperLU, collected with ``solve``).
    """
    pypardiso = _pypardiso()
    if pypardiso is not None:
        solver = pypardiso.PyPardisoSolver()
        solver.factorize(A)

        def solve(b):
            return solver.solve(A, np.asarray(b, dtype=float).reshape(-1))

        def free():
            solver.free_memory(everything=True)

        return solve, free
    import scipy.sparse.linalg as spla

    lu = spla.splu(A.tocsc())

    def solve(b):
        return lu.solve(np.asarray(b, dtype=float).reshape(-1))

    def free():
        return None

    return solve, free


def solve_columns(A: sp.spmatrix, B: np.ndarray) -> np.ndarray:
    """Solve ``A X = B`` for a sparse square ``A`` and many right-hand sides at once.

    Parameters
    ----------
    A : (n, n) sparse matrix
        System matrix (here a tangent stiffness, N/m).
    B : (n, k) ndarray
        Right-hand sides (here unit forces, N).

    Returns
    -------
    (n, k) ndarray
        The solutions (here displacements, m): one factorisation for all columns.
    """
    B = np.asarray(B, dtype=float)
    pypardiso = _pypardiso()
    if pypardiso is not None:
        return np.asarray(pypardiso.spsolve(A.tocsr(), np.asfortranarray(B))).reshape(B.shape)
    import scipy.sparse.linalg as spla

    return spla.splu(A.tocsc()).solve(B)
