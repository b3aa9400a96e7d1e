"""The paper's nodes 1-4 on a tyre's outer tread (Fig. 5)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ._config import PAPER_NODES

__all__ = ["select_paper_nodes"]


def select_paper_nodes(
    tyre: ModalBasis | RollingModel,  # noqa: F821
    *,
    y_tol: float = 5e-3,
) -> dict[int, dict[str, Any]]:
    """Basis node ids nearest to the paper's nodes 1-4 on the outer tread.

    Parameters
    ----------
    tyre : ModalBasis or RollingModel
        For a RollingModel only its kept nodes (``node_ids``) are candidates.
    y_tol : float
        m; a paper node whose lateral offset has no tread line within this distance is
        reported as unavailable (an in-plane ring has only y = 0).

    Returns
    -------
    dict
        ``{label: {"id": int or None, "theta_deg": float, "y_m": float, "note": str}}`` with
        the angle and offset actually chosen.
    """
    given = getattr(tyre, "paper_nodes", None) or {
        int(k): int(v)
        for k, v in (getattr(tyre, "extra", None) or {}).get("paper_nodes", {}).items()
    }
    if given and all(k in given for k in PAPER_NODES):
        # the builder's own choice (the FE tyre records its nodes 1-4)
        ids = np.asarray(getattr(tyre, "node_ids", np.arange(len(tyre.theta_ref))), int)
        ref = np.asarray(getattr(tyre, "positions_ref", getattr(tyre, "nodes_ref", None)), float)
        out = {}
        for k in PAPER_NODES:
            nid = int(given[k])
            row = int(np.flatnonzero(ids == nid)[0]) if hasattr(tyre, "node_ids") else nid
            out[k] = {
                "id": nid,
                "theta_deg": math.degrees(float(tyre.theta_ref[row])),
                "y_m": float(ref[row, 1]),
                "note": "the tyre builder's paper node",
            }
        return out
    if hasattr(tyre, "modes") and hasattr(tyre, "section"):
        ids = np.arange(tyre.n_nodes)
        ref = np.asarray(tyre.nodes_ref, float)
        th = np.asarray(tyre.theta_ref, float)
        lines = tyre.section
    else:
        ids = np.asarray(tyre.node_ids, int)
        ref = np.asarray(tyre.positions_ref, float)
        th = np.asarray(tyre.theta_ref, float)
        lines = None
    r = np.hypot(ref[:, 0], ref[:, 2])
    out: dict[int, dict[str, Any]] = {}
    for label, (theta, y) in PAPER_NODES.items():
        dy = np.abs(ref[:, 1] - y)
        if dy.min() > y_tol:
            out[label] = {
                "id": None,
                "theta_deg": math.degrees(theta),
                "y_m": y,
                "note": f"no tread node within {y_tol * 1e3:.0f} mm of y = {y} m",
            }
            continue
        near = dy <= dy.min() + 1e-3
        if lines is not None:
            # the outermost circumferential line among those at this y
            cand_lines = np.unique(lines[near])
            r_line = np.array([r[lines == s].mean() for s in cand_lines])
            cand = lines == cand_lines[np.argmax(r_line)]
        else:
            cand = near & (r >= r[near].max() - 2e-3)
        dth = np.abs(np.angle(np.exp(1j * (th - theta))))
        dth[~cand] = np.inf
        k = int(np.argmin(dth))
        out[label] = {
            "id": int(ids[k]),
            "theta_deg": math.degrees(float(th[k])),
            "y_m": float(ref[k, 1]),
            "note": "",
        }
    return out
