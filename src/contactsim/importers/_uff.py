"""Universal File Format (UFF/UNV): nodes from datasets 15/2411, modes from dataset 55
(measured or exported normal modes), read with ``pyuff`` (extra ``[uff]``).

A UFF file carries no mass matrix: give the nodal masses (lumped, kg per node in file units).
Dataset 55 records each mode's modal mass; modes scaled otherwise (unit displacement, as most
test software writes them) are rescaled by it, then checked against the given masses.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..basis import BasisError, ModalBasis
from ._assemble import build_basis
from ._frame import UnitSystem
from ._optional import require

__all__ = ["from_uff", "read_uff"]


def read_uff(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Nodes and normal modes of a UFF file.

    Returns
    -------
    dict
        ``ids`` (n,), ``xyz`` (n, 3), ``freq`` (N,) cycles/time, ``modal_mass`` (N,) (0 when
        absent), ``modes`` (n, 3, N) (real part).
    """
    pyuff = require("pyuff", "uff", "reading UFF files")
    path = Path(path)
    try:
        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions on bad files
        raise BasisError(f"{path}: not a readable UFF file ({exc})") from None
    if isinstance(sets, dict):
        sets = [sets]
    nodes = [s for s in sets if s.get("type") in (15, 2411)]
    modal = [
        s
        for s in sets
        if s.get("type") == 55 and int(s.get("analysis_type", 0)) == 2  # normal modes
    ]
    if not nodes:
        raise BasisError(f"{path}: no node dataset (15 or 2411)")
    if not modal:
        raise BasisError(f"{path}: no normal-mode dataset (55 with analysis type 2)")
    ids = np.concatenate([np.asarray(s["node_nums"], dtype=np.int64) for s in nodes])
    xyz = np.concatenate([np.column_stack([s["x"], s["y"], s["z"]]) for s in nodes])
    sorter = np.argsort(ids)
    n, N = ids.size, len(modal)
    modes = np.zeros((n, 3, N))
    freq = np.empty(N)
    mm = np.zeros(N)
    for k, s in enumerate(modal):
        nn = np.asarray(s["node_nums"], dtype=np.int64)
        pos = sorter[np.clip(np.searchsorted(ids, nn, sorter=sorter), 0, n - 1)]
        if np.any(ids[pos] != nn):
            raise BasisError(f"{path}: mode {k + 1} names nodes that are not in the node set")
        for j, key in enumerate(("r1", "r2", "r3")):
            modes[pos, j, k] = np.real(np.asarray(s[key]))
        freq[k] = float(s["freq"])
        mm[k] = float(s.get("modal_m", 0.0) or 0.0)
    return {"ids": ids, "xyz": xyz, "freq": freq, "modal_mass": mm, "modes": modes}


def from_uff(
    path: str | os.PathLike,
    mass: ArrayLike,
    *,
    units: str | UnitSystem | None = None,
    axis: str | ArrayLike | None = None,
    centre: ArrayLike | None = None,
    down: str | ArrayLike | None = None,
    section: ArrayLike | None = None,
    contact_nodes: ArrayLike | None = None,
    contact_half_angle_deg: float = 15.0,
    orthogonality_tol: float = 1e-3,
    name: str = "",
) -> ModalBasis:
    """Import normal modes from a UFF/UNV file.

    Parameters
    ----------
    path : path
        ``.uff``/``.unv`` with a node dataset (15 or 2411) and dataset 55 normal modes.
    mass : (n,) array_like
        Lumped nodal mass in file units, in the order of the node dataset. Measured modes
        need it: UFF has no mass matrix.
    units : str, optional
        Consistent unit system of the file (default ``m-kg-s`` with a warning).
    axis, centre, down : optional
        Axle direction and centre (file frame/units); required unless some nodes are still in
        every mode (a fixed rim).
    orthogonality_tol : float
        Largest acceptable off-diagonal coherence of ``Phi^T M Phi`` (measured modes with a
        lumped mass are only approximately orthogonal: raise it knowingly).
    section, contact_nodes, contact_half_angle_deg, name
        As in :func:`contactsim.importers.build_basis`.

    Returns
    -------
    ModalBasis
    """
    d = read_uff(path)
    gm = d["modal_mass"]
    use_gm = gm if np.all(gm > 0) and np.max(np.abs(gm - 1.0)) > 1e-6 else None
    fixed = np.all(d["modes"] == 0.0, axis=(1, 2))
    return build_basis(
        fmt="uff",
        files=[str(path)],
        ids=d["ids"],
        xyz=d["xyz"],
        omega=2 * np.pi * d["freq"],
        modes=d["modes"],
        mass=np.asarray(mass, dtype=float),
        units=units or "m-kg-s",
        units_assumed=units is None,
        generalised_mass=use_gm,
        orthogonality_tol=orthogonality_tol,
        fixed=fixed if fixed.any() else None,
        axis=axis,
        centre=centre,
        down=down,
        section=section,
        contact_nodes=contact_nodes,
        contact_half_angle_deg=contact_half_angle_deg,
        name=name or f"uff:{Path(path).stem}",
    )
