"""Circumferential lines and tread (contact-candidate) nodes of an imported tyre mesh.

Works in contactsim's frame (m): a node's line is its (radius, lateral position) pair in the
reference configuration, the tread nodes are the outermost nodes across the width within a
band around the bottom (theta = 0).
"""

from __future__ import annotations

import numpy as np

from ..basis import node_angles

__all__ = ["find_lines", "find_contact_nodes", "tributary_areas"]


def _cluster_1d(v: np.ndarray, tol: float) -> np.ndarray:
    order = np.argsort(v, kind="stable")
    jumps = np.diff(v[order]) > tol
    lab = np.concatenate([[0], np.cumsum(jumps)])
    out = np.empty(v.size, dtype=np.int64)
    out[order] = lab
    return out


def find_lines(xyz_ref: np.ndarray, tol: float | None = None) -> np.ndarray:
    """Circumferential line of each node: nodes sharing radius and lateral position.

    Parameters
    ----------
    xyz_ref : (n, 3) ndarray
        Reference (undeformed) coordinates in contactsim's frame, m.
    tol : float, optional
        Tolerance on radius and lateral position, m. Default 1e-4 x the outer radius (text
        formats such as the ``.frd`` keep 6 digits).

    Returns
    -------
    (n,) ndarray of int
        Line labels 0..L-1, numbered by lateral position then radius.
    """
    r = np.hypot(xyz_ref[:, 0], xyz_ref[:, 2])
    y = xyz_ref[:, 1]
    tol = 1e-4 * max(float(r.max()), 1e-12) if tol is None else float(tol)
    ky = _cluster_1d(y, tol)
    kr = _cluster_1d(r, tol)
    pairs = ky * (kr.max() + 1) + kr
    _, lab = np.unique(pairs, return_inverse=True)
    return lab.astype(np.int64)


def find_contact_nodes(
    xyz_ref: np.ndarray,
    section: np.ndarray,
    half_angle_deg: float = 15.0,
    tread_depth: float | None = None,
) -> np.ndarray:
    """Outer-surface nodes near the bottom: the potential contact zone.

    A line is on the outer surface when no other line at (nearly) the same lateral position
    lies further out; of those, the tread is the part within ``tread_depth`` of the largest
    radius. Nodes of these lines with ``|theta| <= half_angle_deg`` are returned.

    Parameters
    ----------
    xyz_ref : (n, 3) ndarray
        Reference coordinates, m.
    section : (n,) ndarray of int
        Line labels (:func:`find_lines`).
    half_angle_deg : float
        Half-angle of the zone about theta = 0, deg.
    tread_depth : float, optional
        Radial band of the tread below the outer radius, m. Default 3 % of the outer radius.

    Returns
    -------
    (k,) ndarray of int
        Node ids, ascending.
    """
    r = np.hypot(xyz_ref[:, 0], xyz_ref[:, 2])
    labels = np.unique(section)
    r_l = np.array([r[section == s].mean() for s in labels])
    y_l = np.array([xyz_ref[section == s, 1].mean() for s in labels])
    r_out = float(r_l.max())
    depth = 0.03 * r_out if tread_depth is None else float(tread_depth)
    dy = np.diff(np.unique(np.round(y_l / (1e-4 * r_out)) * 1e-4 * r_out))
    band = 0.5 * float(dy.min()) if dy.size else 1e-4 * r_out
    outer = np.array(
        [
            r_l[k] >= r_l[np.abs(y_l - y_l[k]) <= band].max() - 1e-4 * r_out
            and r_l[k] >= r_out - depth
            for k in range(labels.size)
        ]
    )
    theta = np.degrees(node_angles(xyz_ref))
    sel = np.isin(section, labels[outer]) & (np.abs(theta) <= half_angle_deg + 1e-9)
    return np.flatnonzero(sel)


def tributary_areas(xyz_ref: np.ndarray, section: np.ndarray, nodes: np.ndarray) -> np.ndarray:
    """Tributary tread area of each contact node: arc length x lateral width, m^2.

    The arc of a node is half the angular gaps to its neighbours on its line times its
    radius; the width is half the lateral gaps to the neighbouring contact lines (the
    outermost lines are the tread's edges: their inner half-gap only).
    """
    nodes = np.asarray(nodes, dtype=np.int64)
    theta = node_angles(xyz_ref)
    r = np.hypot(xyz_ref[:, 0], xyz_ref[:, 2])
    area = np.empty(nodes.size)
    lines = np.unique(section[nodes])
    y_l = np.array([xyz_ref[section == s, 1].mean() for s in lines])
    order = np.argsort(y_l)
    ys = y_l[order]
    if ys.size > 1:
        gaps = np.diff(ys)
        half = (np.concatenate([[0.0], gaps]) + np.concatenate([gaps, [0.0]])) / 2
    else:
        half = np.array([1.0])
    width = dict(zip(lines[order].tolist(), half.tolist(), strict=True))
    for s in lines:
        all_ids = np.flatnonzero(section == s)
        th = np.mod(theta[all_ids], 2 * np.pi)
        o = np.argsort(th)
        ths = th[o]
        d = np.diff(np.concatenate([[ths[-1] - 2 * np.pi], ths, [ths[0] + 2 * np.pi]]))
        arc = 0.5 * (d[:-1] + d[1:])
        arc_of = dict(zip(all_ids[o].tolist(), arc.tolist(), strict=True))
        for j in np.flatnonzero(section[nodes] == s):
            area[j] = arc_of[int(nodes[j])] * r[nodes[j]] * width[int(s)]
    return area
