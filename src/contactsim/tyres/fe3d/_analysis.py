"""Post-processing of an FE tyre basis: mode families, contact patch, vertical stiffness.

A mode's circumferential wavenumber ``n`` and its type are read from the tread surface:
the radial (``r``), lateral (``y``) and circumferential (``t``) displacements on the outer
surface are Fourier-analysed along each circumferential line (the angle grid is
non-uniform, so the transform is a trapezoidal quadrature in ``theta_ref``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["mode_table", "radial_family", "patch_size"]


def _outer_lines(basis, n_lines: int = 5):
    """Circumferential lines of the outer tread surface nearest to the crown centre."""
    lines = basis.lines()
    y = np.array([np.mean(basis.nodes_ref[ln, 1]) for ln in lines])
    r = np.array(
        [np.mean(np.hypot(basis.nodes_ref[ln, 0], basis.nodes_ref[ln, 2])) for ln in lines]
    )
    # outermost line at each lateral position: keep lines whose radius is the maximum
    # among lines within 2 mm laterally
    keep = []
    for i in range(len(lines)):
        near = np.abs(y - y[i]) < 2e-3
        if r[i] >= r[near].max() - 1e-9:
            keep.append(i)
    keep = np.array(keep)
    keep = keep[np.argsort(np.abs(y[keep]))][:n_lines]
    return [lines[i] for i in keep], y[keep]


def mode_table(basis: ModalBasis, n_max: int = 12, n_lines: int = 5) -> list[dict[str, Any]]:  # noqa: F821
    """Classify each mode by circumferential wavenumber and dominant motion.

    Parameters
    ----------
    basis : ModalBasis
        A basis whose lines carry ``theta_ref``.
    n_max : int
        Highest wavenumber analysed.
    n_lines : int
        Number of outer-surface lines (nearest the crown centre) used.

    Returns
    -------
    list of dict
        Per mode: ``freq_hz``, ``n`` (dominant wavenumber), ``kind`` ("radial",
        "lateral", "circumferential"), ``symmetric`` (radial motion of the same sign on both
        sides of the centre plane), ``share`` (energy fraction of the dominant harmonic).
    """
    lines, ys = _outer_lines(basis, n_lines)
    out = []
    ns = np.arange(n_max + 1)
    # per line (mode independent): sorted node ids, unit vectors, trapezoid-weighted
    # Fourier kernel
    geo = []
    for ln in lines:
        th = basis.theta_ref[ln]
        order = np.argsort(np.mod(th, 2 * np.pi))
        ln = ln[order]
        th = np.mod(th[order], 2 * np.pi)
        x, z = basis.nodes_ref[ln, 0], basis.nodes_ref[ln, 2]
        rad = np.hypot(x, z)
        er = np.column_stack([x / rad, np.zeros_like(x), z / rad])
        et = np.column_stack([-z / rad, np.zeros_like(x), x / rad])
        thc = np.concatenate([th, [th[0] + 2 * np.pi]])
        dth = np.diff(thc)
        w = 0.5 * (dth + np.roll(dth, 1))  # trapezoid weights on the closed line
        geo.append((ln, er, et, w[:, None] * np.exp(-1j * np.outer(th, ns))))
    for j in range(basis.n_modes):
        spec = np.zeros((3, ns.size))
        for ln, er, et, kernel in geo:
            u = basis.modes[ln, :, j]
            comps = [
                np.einsum("ij,ij->i", u, er),
                u[:, 1],
                np.einsum("ij,ij->i", u, et),
            ]
            for c, val in enumerate(comps):
                spec[c] += np.abs(val @ kernel) ** 2
        # symmetry: correlate radial motion of mirror lines (y and -y)
        sym = _symmetry(basis, lines, ys, j)
        c, n = np.unravel_index(np.argmax(spec), spec.shape)
        out.append(
            {
                "freq_hz": float(basis.frequencies_hz[j]),
                "n": int(ns[n]),
                "kind": ("radial", "lateral", "circumferential")[c],
                "symmetric": bool(sym > 0),
                "share": float(spec[c, n] / spec.sum()),
            }
        )
    return out


def _symmetry(basis, lines, ys, j) -> float:
    """Correlation of the radial motion on the lines at +y and -y (centre line excluded)."""
    best = 0.0
    for a in range(len(lines)):
        for b in range(len(lines)):
            if ys[a] > 5e-3 and abs(ys[a] + ys[b]) < 2e-3:
                la, lb = lines[a], lines[b]
                ta = np.mod(basis.theta_ref[la], 2 * np.pi)
                tb = np.mod(basis.theta_ref[lb], 2 * np.pi)
                la, lb = la[np.argsort(ta)], lb[np.argsort(tb)]
                if la.size != lb.size:
                    continue

                def radial(ln):
                    x, z = basis.nodes_ref[ln, 0], basis.nodes_ref[ln, 2]
                    rad = np.hypot(x, z)
                    return (basis.modes[ln, 0, j] * x + basis.modes[ln, 2, j] * z) / rad

                ra, rb = radial(la), radial(lb)
                den = np.linalg.norm(ra) * np.linalg.norm(rb)
                if den > 0:
                    best = float(ra @ rb / den)
                return best
    return best


def radial_family(
    basis: ModalBasis,  # noqa: F821
    n_max: int = 8,
    table: list[dict[str, Any]] | None = None,
) -> dict[int, float]:
    """Lowest frequency (Hz) of the symmetric radial (n, 0) family for each n <= n_max."""
    table = table if table is not None else mode_table(basis, n_max=max(n_max, 12))
    fam: dict[int, float] = {}
    for row in table:
        if row["kind"] == "radial" and row["symmetric"] and row["n"] <= n_max:
            fam.setdefault(row["n"], row["freq_hz"])
    return dict(sorted(fam.items()))


def patch_size(basis: ModalBasis, threshold: float = 1e-6) -> tuple[float, float]:  # noqa: F821
    """Length (x) and width (y) of the contact patch of a loaded basis, m.

    The patch is the set of contact nodes whose static force exceeds ``threshold`` times
    the load; the size is the extent of their static positions.
    """
    if basis.static_force is None:
        return 0.0, 0.0
    fz = basis.static_force[:, 2]
    act = np.flatnonzero(fz > threshold * max(basis.load_N or 0.0, fz.sum()))
    if act.size == 0:
        return 0.0, 0.0
    p = basis.nodes[act]
    return float(np.ptp(p[:, 0])), float(np.ptp(p[:, 1]))
