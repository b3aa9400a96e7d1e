"""Nastran: stiffness and mass as punch DMIG (``.pch``) or OP4 matrices, GRID cards from the
bulk data, solved here (extra ``[nastran]``: ``pyyeti``; pyNastran is not usable beside
numpy 2).

DMIG rows carry their (grid, component) labels; OP4 matrices do not, so their DOF list must
be given. Grids must use the basic coordinate system (CP = CD = 0). Rotational components
with no stiffness and no mass (solid-element models) are dropped; others are refused.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ..basis import BasisError, ModalBasis
from ._frame import UnitSystem
from ._matrices import from_matrices
from ._optional import require

__all__ = ["from_nastran", "read_nastran_matrices"]


def _grids(bulk_file: Path) -> tuple[np.ndarray, np.ndarray]:
    bulk = require("pyyeti.nastran.bulk", "nastran", "reading Nastran files")
    g = np.atleast_2d(bulk.rdgrids(str(bulk_file)))
    if g.size == 0:
        raise BasisError(f"{bulk_file}: no GRID cards")
    # columns: id, cp, x, y, z, cd, ps, seid
    if np.any(g[:, 1] != 0) or (g.shape[1] > 5 and np.any(g[:, 5] != 0)):
        raise BasisError(
            f"{bulk_file}: GRID cards with CP/CD != 0: export the grids in the basic system"
        )
    return g[:, 0].astype(np.int64), g[:, 2:5].astype(float)


def read_nastran_matrices(
    path: str | os.PathLike,
    stiffness: str = "KAAX",
    mass: str = "MAAX",
    dofs: ArrayLike | None = None,
) -> tuple[sp.csr_matrix, sp.csr_matrix, np.ndarray]:
    """K, M and their DOF list (grid id, component) from a punch DMIG or an OP4 file.

    Parameters
    ----------
    path : path
        ``.pch``/``.bdf``/``.dat`` (DMIG) or ``.op4``.
    stiffness, mass : str
        Matrix names in the file.
    dofs : (m, 2) array_like of int, optional
        DOF labels of the OP4 matrices' rows (required for OP4).
    """
    path = Path(path)
    if path.suffix.lower() == ".op4":
        op4 = require("pyyeti.nastran.op4", "nastran", "reading OP4 files")
        mats = {str(k).upper(): v for k, v in op4.read(str(path)).items()}
        missing = [k for k in (stiffness, mass) if k.upper() not in mats]
        if missing:
            raise BasisError(f"{path}: no matrix {missing[0]!r}; it holds {sorted(mats)}")
        stiffness, mass = stiffness.upper(), mass.upper()
        if dofs is None:
            raise BasisError(f"{path}: OP4 matrices carry no DOF labels; pass dofs=")
        return (
            sp.csr_matrix(np.asarray(mats[stiffness])),
            sp.csr_matrix(np.asarray(mats[mass])),
            np.asarray(dofs, dtype=np.int64),
        )
    bulk = require("pyyeti.nastran.bulk", "nastran", "reading Nastran files")
    d = bulk.rddmig(str(path), square=True)
    d = {str(k).upper(): v for k, v in d.items()}  # pyyeti lower-cases the names
    missing = [k for k in (stiffness, mass) if k.upper() not in d]
    if missing:
        raise BasisError(f"{path}: no DMIG {missing[0]!r}; it holds {sorted(d)}")
    K, M = d[stiffness.upper()], d[mass.upper()]
    idx = K.index.union(M.index)
    K = K.reindex(index=idx, columns=idx, fill_value=0.0)
    M = M.reindex(index=idx, columns=idx, fill_value=0.0)
    labels = np.array([[int(a), int(b)] for a, b in idx], dtype=np.int64)
    Kd, Md = K.to_numpy(dtype=float), M.to_numpy(dtype=float)
    # symmetric DMIG (form 6) may be stored as one triangle
    for A in (Kd, Md):
        up, lo = np.triu(A, 1), np.tril(A, -1)
        if (np.count_nonzero(up) == 0) != (np.count_nonzero(lo) == 0):
            A[:] = up + lo + (up + lo).T + np.diag(np.diag(A))
    return sp.csr_matrix(Kd), sp.csr_matrix(Md), labels


def from_nastran(
    matrices: str | os.PathLike,
    bulk: str | os.PathLike,
    *,
    stiffness: str = "KAAX",
    mass: str = "MAAX",
    dofs: ArrayLike | None = None,
    n_modes: int = 100,
    units: str | UnitSystem | None = None,
    axis: str | ArrayLike | None = None,
    centre: ArrayLike | None = None,
    down: str | ArrayLike | None = None,
    section: ArrayLike | None = None,
    contact_nodes: ArrayLike | None = None,
    contact_half_angle_deg: float = 15.0,
    name: str = "",
) -> ModalBasis:
    """Import Nastran K and M (DMIG punch or OP4) with the GRID cards and solve here.

    Parameters
    ----------
    matrices : path
        Punch/bulk file with DMIG ``stiffness`` and ``mass`` (labels (grid, component)), or
        an ``.op4`` file (then ``dofs`` is required).
    bulk : path
        Bulk data with the GRID cards (basic system). Grids with no DOF in the matrices are
        the fixed rim.
    stiffness, mass : str
        Matrix names (default ``KAAX``, ``MAAX``).
    dofs : (m, 2) array_like of int, optional
        (grid, component 1..6) of each OP4 row.
    n_modes : int
        Number of eigenpairs.
    units : str, optional
        Consistent unit system (Nastran has none; default ``m-kg-s`` with a warning;
        ``mm-t-s`` is common).
    axis, centre, down, section, contact_nodes, contact_half_angle_deg, name
        As in :func:`contactsim.importers.build_basis`.

    Returns
    -------
    ModalBasis
    """
    K, M, labels = read_nastran_matrices(matrices, stiffness, mass, dofs)
    rot = labels[:, 1] > 3
    if np.any(rot):
        dead = rot & (np.abs(K).sum(axis=1).A.ravel() == 0) & (np.abs(M).sum(axis=1).A.ravel() == 0)
        if np.any(rot & ~dead):
            raise BasisError(
                f"{matrices}: rotational components (4-6) with stiffness or mass (beams, "
                "shells): condense them out before import"
            )
        keep = ~rot
        K, M, labels = K[keep][:, keep], M[keep][:, keep], labels[keep]
    ids, xyz = _grids(Path(bulk))
    return from_matrices(
        xyz,
        K,
        M,
        labels,
        n_modes,
        node_ids=ids,
        units=units,
        axis=axis,
        centre=centre,
        down=down,
        section=section,
        contact_nodes=contact_nodes,
        contact_half_angle_deg=contact_half_angle_deg,
        name=name or f"nastran:{Path(matrices).stem}",
        fmt="nastran",
        files=(str(matrices), str(bulk)),
    )
