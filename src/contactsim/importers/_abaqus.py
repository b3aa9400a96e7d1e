"""Abaqus: ``*MATRIX GENERATE`` ``.mtx`` stiffness and mass (ASCII "node, dof, node, dof,
value" lines), nodes from the ``.inp``, solved here; the ``.dat`` eigenvalue table (with
the generalised masses) checked against the solution.

Abaqus normalises modes to unit maximum displacement by default, not to mass: mode shapes
from Abaqus are rescaled by the table's generalised mass (:func:`normalise_modes`).
``.odb`` files need Abaqus' own Python: ``examples/abaqus/export_odb.py`` (run by
``abaqus python``; not tested here, no Abaqus on the test machines) writes the modes with
their generalised masses as UFF for :func:`contactsim.importers.from_uff`.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ..basis import BasisError, ModalBasis
from ._frame import UnitSystem
from ._matrices import from_matrices, read_inp_nodes

__all__ = ["from_abaqus", "read_abaqus_mtx", "read_abaqus_eigen_table"]


def read_abaqus_mtx(path: str | os.PathLike) -> tuple[sp.csr_matrix, np.ndarray]:
    """An Abaqus ``.mtx`` (``*MATRIX GENERATE``, COORDINATE format) as a symmetric matrix
    over its DOF list.

    Returns
    -------
    A : sparse (m, m)
    dofs : (m, 2) ndarray of int
        (node, dof) of each row, sorted.
    """
    path = Path(path)
    try:
        a = np.loadtxt(path, delimiter=",", comments="*", ndmin=2)
    except ValueError as exc:
        raise BasisError(f"{path}: not an Abaqus COORDINATE .mtx ({exc})") from None
    if a.shape[1] != 5:
        raise BasisError(f"{path}: expected 'node, dof, node, dof, value' lines")
    rows = a[:, :2].astype(np.int64)
    cols = a[:, 2:4].astype(np.int64)
    labels = np.unique(np.vstack([rows, cols]), axis=0)
    key = labels[:, 0] * 10 + labels[:, 1]
    r = np.searchsorted(key, rows[:, 0] * 10 + rows[:, 1])
    c = np.searchsorted(key, cols[:, 0] * 10 + cols[:, 1])
    m = labels.shape[0]
    A = sp.coo_matrix((a[:, 4], (r, c)), shape=(m, m)).tocsr()
    up, lo = sp.triu(A, 1), sp.tril(A, -1)
    if (up.nnz == 0) != (lo.nnz == 0):
        off = up + lo
        A = (off + off.T + sp.diags(A.diagonal())).tocsr()
    return A, labels


_HEAD = re.compile(r"E\s*I\s*G\s*E\s*N\s*V\s*A\s*L\s*U\s*E\s+O\s*U\s*T\s*P\s*U\s*T")
_ROW = re.compile(r"^\s*\d+\s+[-+\d.]")


def read_abaqus_eigen_table(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """The eigenvalue table of an Abaqus ``.dat``: mode, eigenvalue, rad/time, cycles/time,
    generalised mass (the last table in the file)."""
    lines = Path(path).read_text(errors="replace").splitlines()
    tables = []
    i = 0
    while i < len(lines):
        if _HEAD.search(lines[i]):
            rows = []
            i += 1
            while i < len(lines) and not _ROW.match(lines[i]):
                i += 1
            while i < len(lines) and _ROW.match(lines[i]):
                p = lines[i].split()
                if len(p) >= 5:
                    rows.append([float(v) for v in p[:5]])
                i += 1
            if rows:
                tables.append(np.array(rows))
            continue
        i += 1
    if not tables:
        raise BasisError(f"{path}: no Abaqus eigenvalue table (E I G E N V A L U E  O U T P U T)")
    t = tables[-1]
    return {
        "mode": t[:, 0].astype(int),
        "eigenvalue": t[:, 1],
        "omega": t[:, 2],
        "frequency": t[:, 3],
        "generalised_mass": t[:, 4],
    }


def from_abaqus(
    stiffness: str | os.PathLike,
    mass: str | os.PathLike,
    inp: str | os.PathLike,
    dat: str | os.PathLike | None = None,
    *,
    n_modes: int | None = None,
    freq_rtol: float = 1e-4,
    units: str | UnitSystem | None = None,
    axis: str | ArrayLike | None = None,
    centre: ArrayLike | None = None,
    down: str | ArrayLike | None = None,
    section: ArrayLike | None = None,
    contact_nodes: ArrayLike | None = None,
    contact_half_angle_deg: float = 15.0,
    name: str = "",
) -> ModalBasis:
    """Import Abaqus ``*MATRIX GENERATE`` K and M, solve here, check against the ``.dat``.

    Parameters
    ----------
    stiffness, mass : path
        ``job_STIF1.mtx`` and ``job_MASS1.mtx`` (COORDINATE format; constrained DOFs absent
        or with zero rows are the rim).
    inp : path
        The input deck (its ``*NODE`` blocks give the coordinates).
    dat : path, optional
        ``.dat`` of a ``*FREQUENCY`` step: its frequencies must match the solution to
        ``freq_rtol`` (Abaqus prints 5-6 digits); ``n_modes`` defaults to its length.
    n_modes : int, optional
        Number of eigenpairs (default: the dat table's length, else 100).
    units : str, optional
        Consistent unit system (default ``m-kg-s`` with a warning; ``mm-t-s`` is common).
    axis, centre, down, section, contact_nodes, contact_half_angle_deg, name
        As in :func:`contactsim.importers.build_basis`.

    Returns
    -------
    ModalBasis
    """
    K, dk = read_abaqus_mtx(stiffness)
    M, dm = read_abaqus_mtx(mass)
    if not np.array_equal(dk, dm):
        lab = np.unique(np.vstack([dk, dm]), axis=0)
        key = lab[:, 0] * 10 + lab[:, 1]

        def widen(A, d):
            p = np.searchsorted(key, d[:, 0] * 10 + d[:, 1])
            c = sp.coo_matrix(A)
            return sp.csr_matrix((c.data, (p[c.row], p[c.col])), shape=(lab.shape[0],) * 2)

        K, M, dk = widen(K, dk), widen(M, dm), lab
    # constrained DOFs written as zero rows (or a 1 on the diagonal by *BOUNDARY): drop the
    # DOFs with no mass
    live = np.abs(M).sum(axis=1).A.ravel() > 0
    K, M, dk = K[live][:, live], M[live][:, live], dk[live]
    tab = read_abaqus_eigen_table(dat) if dat is not None else None
    if n_modes is None:
        n_modes = int(tab["omega"].size) if tab is not None else 100
    ids, xyz = read_inp_nodes(inp)
    basis = from_matrices(
        xyz,
        K,
        M,
        dk,
        n_modes,
        node_ids=ids,
        units=units,
        axis=axis,
        centre=centre,
        down=down,
        section=section,
        contact_nodes=contact_nodes,
        contact_half_angle_deg=contact_half_angle_deg,
        name=name or f"abaqus:{Path(inp).stem}",
        fmt="abaqus",
        files=(str(stiffness), str(mass), str(inp)) + ((str(dat),) if dat else ()),
    )
    if tab is not None:
        from ._frame import unit_system

        u = unit_system(units or "m-kg-s")
        k = min(tab["omega"].size, basis.n_modes)
        om = basis.omega[:k] * u.time_s
        rel = np.abs(om - tab["omega"][:k]) / tab["omega"][:k]
        if np.max(rel) > freq_rtol:
            j = int(np.argmax(rel))
            raise BasisError(
                f"{dat}: mode {j + 1} at {tab['omega'][j]:.6g} rad/time, the matrices give "
                f"{om[j]:.6g}: not the same model (or the .mtx holds another step)"
            )
    return basis
