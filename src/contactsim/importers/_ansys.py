"""Ansys MAPDL: modal results (``.rst``) and, optionally, the ``.full`` K/M file, read
without an Ansys install by ``ansys-mapdl-reader`` (extra ``[ansys]``; it pulls vtk).

The ``.rst`` of a modal analysis holds the frequencies and the mode shapes (mass-normalised
by default in MAPDL); the mass matrix comes from the ``.full`` file (``load_km`` returns the
upper triangle, constrained DOFs as zero rows), without which the normalisation cannot be
checked and the import is refused. DPF needs an Ansys server and is not used.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike

from ..basis import BasisError, ModalBasis
from ._assemble import build_basis
from ._frame import UnitSystem
from ._optional import require

__all__ = ["from_ansys"]


def _full_mass(full: Path, ids: np.ndarray) -> sp.csr_matrix:
    reader = require("ansys.mapdl.reader", "ansys", "reading Ansys .full files")
    dof_ref, _k, m = reader.read_binary(str(full)).load_km(as_sparse=True, sort=True)
    m = sp.csr_matrix(m)
    m = (m + sp.triu(m, 1).T).tocsr()  # load_km: the upper triangle only
    dof_ref = np.asarray(dof_ref, dtype=np.int64)  # (node, 0-based direction)
    if np.any(dof_ref[:, 1] > 2):
        raise BasisError(f"{full}: rotational DOFs in the .full file: condense them out")
    sorter = np.argsort(ids)
    pos = sorter[np.clip(np.searchsorted(ids, dof_ref[:, 0], sorter=sorter), 0, ids.size - 1)]
    if np.any(ids[pos] != dof_ref[:, 0]):
        raise BasisError(f"{full}: DOFs of nodes that are not in the .rst")
    g = 3 * pos + dof_ref[:, 1]
    c = sp.coo_matrix(m)
    return sp.csr_matrix((c.data, (g[c.row], g[c.col])), shape=(3 * ids.size,) * 2)


def from_ansys(
    rst: str | os.PathLike,
    full: str | os.PathLike | None = None,
    *,
    units: str | UnitSystem | None = None,
    axis: str | ArrayLike | None = None,
    centre: ArrayLike | None = None,
    down: str | ArrayLike | None = None,
    section: ArrayLike | None = None,
    contact_nodes: ArrayLike | None = None,
    contact_half_angle_deg: float = 15.0,
    name: str = "",
) -> ModalBasis:
    """Import an MAPDL modal ``.rst`` with the ``.full`` mass matrix.

    Parameters
    ----------
    rst : path
        Result file of a modal analysis.
    full : path
        The ``.full`` file of the same model (its mass matrix). Required: without it the
        modes' normalisation cannot be checked (a clear error says so).
    units : str, optional
        Consistent unit system (MAPDL has none; default ``m-kg-s`` with a warning).
    axis, centre, down, section, contact_nodes, contact_half_angle_deg, name
        As in :func:`contactsim.importers.build_basis`.

    Returns
    -------
    ModalBasis
    """
    reader = require("ansys.mapdl.reader", "ansys", "reading Ansys .rst files")
    rst = Path(rst)
    res = reader.read_binary(str(rst))
    freq = np.asarray(res.time_values, dtype=float)
    ids = np.asarray(res.mesh.nnum, dtype=np.int64)
    xyz = np.asarray(res.mesh.nodes, dtype=float)[:, :3]
    n, N = ids.size, freq.size
    modes = np.zeros((n, 3, N))
    for k in range(N):
        nnum, disp = res.nodal_solution(k)
        pos = np.searchsorted(ids, np.asarray(nnum))
        modes[pos, :, k] = np.asarray(disp)[:, :3]
    if full is None:
        raise BasisError(
            f"{rst}: no mass matrix: pass the model's .full file (full=) so the modes' mass "
            "normalisation can be checked"
        )
    M = _full_mass(Path(full), ids)
    fixed = np.all(modes == 0.0, axis=(1, 2))
    return build_basis(
        fmt="ansys",
        files=[str(rst), str(full)],
        ids=ids,
        xyz=xyz,
        omega=2 * np.pi * freq,
        modes=modes,
        mass=M,
        units=units or "m-kg-s",
        units_assumed=units is None,
        fixed=fixed if fixed.any() else None,
        axis=axis,
        centre=centre,
        down=down,
        section=section,
        contact_nodes=contact_nodes,
        contact_half_angle_deg=contact_half_angle_deg,
        name=name or f"ansys:{rst.stem}",
    )
