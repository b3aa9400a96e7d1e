"""A regular contact grid independent of the FE mesh, and its interpolation from the
FE tread nodes (issue 16; docs/fine-grid.md).

The grid is a regular x-y grid of spacing ``grid_mm`` in the vehicle frame over the
static patch (the FE nodes that carry static force) plus a margin, clipped to the convex
hull of the FE contact nodes. Every field of the FE contact nodes (modal rows, static
height, displacement) is carried to the grid by **scattered-linear interpolation**:
barycentric weights in the Delaunay triangle of the FE nodes' static (x, y) that holds
the grid point, i.e. a sparse ``W`` (n_fine x nc, three entries per row, rows sum to 1).
Forces go back by its transpose (``f_fe = W^T f_fine``: the same virtual work), so the
structure's compliance on the grid is ``W C_fe W^T`` (rank <= nc, never formed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.spatial import Delaunay

from .._memory import available_memory
from ._grid import ContactGrid

__all__ = [
    "FineGrid",
    "check_grid_mm",
    "contact_nodes_span_area",
    "fine_grid",
    "holdout_error",
    "interpolation_matrix",
]

#: memory of a fine-grid set-up per cell of the grid's rectangle, bytes: the point
#: location's arrays (~70 B), the tread layer's kernel at every offset (4 cells) with its
#: temporaries and transforms (~600 B), the two operators and the solver's vectors
#: (~300 B), their near-field operators and inner passes (~300 B, :mod:`._fine_near`); an
#: upper estimate (the whole process rose by 633 B a cell at 0.25 mm, 1,080 B with the
#: near-field operators and its tail matrix's 64 MiB of temporaries)
SETUP_BYTES_PER_CELL = 1536


def check_grid_mm(grid_mm: float) -> None:
    """Refuse a grid spacing that is not a finite number > 0 (mm)."""
    if not (np.isfinite(grid_mm) and grid_mm > 0):
        raise ValueError(f"grid_mm must be finite and > 0 (mm), got {grid_mm}")


def _triangles(tri: Delaunay):
    """Corners ``a, b, c`` (nt, 2) of the triangles, twice their signed areas ``det``, and
    the indices of the non-degenerate ones."""
    xy = tri.points
    S = tri.simplices
    a, b, c = xy[S[:, 0]], xy[S[:, 1]], xy[S[:, 2]]
    det = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (c[:, 0] - a[:, 0]) * (b[:, 1] - a[:, 1])
    good = np.flatnonzero(np.abs(det) > 1e-14 * np.max(np.abs(det)))
    return a, b, c, det, good


def _locate(tri: Delaunay, pts: np.ndarray, chunk: int = 2048) -> tuple[np.ndarray, np.ndarray]:
    """Simplex of each point and its barycentric coordinates, by testing every triangle
    (vectorised; ``Delaunay.find_simplex`` walks very slowly on the FE tread nodes, whose
    regular rows make many co-circular points). -1 for points outside the hull."""
    a, b, c, det, idx = _triangles(tri)
    a, b, c, det = a[idx], b[idx], c[idx], det[idx]
    simp = np.full(pts.shape[0], -1, np.int64)
    bary = np.zeros((pts.shape[0], 3))
    for s0 in range(0, pts.shape[0], chunk):
        p = pts[s0 : s0 + chunk, None, :]
        l1 = (
            (b[:, 1] - c[:, 1]) * (p[..., 0] - c[:, 0])
            + (c[:, 0] - b[:, 0]) * (p[..., 1] - c[:, 1])
        ) / det
        l2 = (
            (c[:, 1] - a[:, 1]) * (p[..., 0] - c[:, 0])
            + (a[:, 0] - c[:, 0]) * (p[..., 1] - c[:, 1])
        ) / det
        l3 = 1.0 - l1 - l2
        worst = np.minimum(np.minimum(l1, l2), l3)
        k = np.argmax(worst, axis=1)
        r = np.arange(k.size)
        ok = worst[r, k] >= -1e-10
        simp[s0 : s0 + chunk] = np.where(ok, idx[k], -1)
        bary[s0 : s0 + chunk] = np.column_stack([l1[r, k], l2[r, k], l3[r, k]])
    return simp, bary


def _locate_regular(tri: Delaunay, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_locate` for the points of the regular grid ``x`` x ``y`` (C order, x first),
    triangle by triangle over the grid points in its bounding box: O(points) instead of
    O(points x triangles) (0.1 mm on builtin:fe3d: 1.7 M points, 0.9 k triangles). The
    same formulas and the same choice on shared edges (the first triangle with the
    largest smallest coordinate)."""
    a, b, c, det, good = _triangles(tri)
    nx, ny = x.size, y.size
    simp = np.full(nx * ny, -1, np.int64)
    bary = np.zeros((nx * ny, 3))
    best = np.full(nx * ny, -np.inf)
    hx = (x[-1] - x[0]) / (nx - 1) if nx > 1 else 1.0
    hy = (y[-1] - y[0]) / (ny - 1) if ny > 1 else 1.0
    pad = 1e-9
    for k in good:
        P = np.array([a[k], b[k], c[k]])
        lo, hi = P.min(axis=0), P.max(axis=0)
        i0 = max(int(np.floor((lo[0] - x[0]) / hx - pad)), 0)
        i1 = min(int(np.ceil((hi[0] - x[0]) / hx + pad)), nx - 1)
        j0 = max(int(np.floor((lo[1] - y[0]) / hy - pad)), 0)
        j1 = min(int(np.ceil((hi[1] - y[0]) / hy + pad)), ny - 1)
        if i1 < i0 or j1 < j0:
            continue
        I, J = np.meshgrid(np.arange(i0, i1 + 1), np.arange(j0, j1 + 1), indexing="ij")
        px, py = x[I.ravel()], y[J.ravel()]
        ak, bk, ck, dk = a[k], b[k], c[k], det[k]
        l1 = ((bk[1] - ck[1]) * (px - ck[0]) + (ck[0] - bk[0]) * (py - ck[1])) / dk
        l2 = ((ck[1] - ak[1]) * (px - ck[0]) + (ak[0] - ck[0]) * (py - ck[1])) / dk
        l3 = 1.0 - l1 - l2
        worst = np.minimum(np.minimum(l1, l2), l3)
        flat = I.ravel() * ny + J.ravel()
        take = (worst >= -1e-10) & (worst > best[flat])
        f = flat[take]
        best[f] = worst[take]
        simp[f] = k
        bary[f] = np.column_stack([l1[take], l2[take], l3[take]])
    return simp, bary


def _weights(tri: Delaunay, s: np.ndarray, bary: np.ndarray, n_nodes: int) -> sp.csr_matrix:
    cols = tri.simplices[s]
    rows = np.repeat(np.arange(s.size), 3)
    return sp.csr_matrix((bary.ravel(), (rows, cols.ravel())), shape=(s.size, n_nodes))


def interpolation_matrix(xy_nodes: np.ndarray, xy_points: np.ndarray) -> sp.csr_matrix:
    """Scattered-linear interpolation weights from ``xy_nodes`` to ``xy_points`` (m).

    Returns the sparse (n_points, n_nodes) matrix ``W`` of barycentric coordinates in the
    Delaunay triangulation of the nodes; exact for fields linear in x and y.

    Raises
    ------
    ValueError
        When a point lies outside the nodes' convex hull.
    """
    tri = Delaunay(np.asarray(xy_nodes, float))
    pts = np.asarray(xy_points, float)
    s, bary = _locate(tri, pts)
    if np.any(s < 0):
        raise ValueError(
            f"{int(np.sum(s < 0))} grid points lie outside the FE contact nodes' hull: "
            "shrink the grid region"
        )
    return _weights(tri, s, bary, len(xy_nodes))


@dataclass(eq=False)
class FineGrid:
    """A regular contact grid with its interpolation from the FE contact nodes.

    Attributes
    ----------
    x, y : (nx,), (ny,) arrays
        Grid lines, vehicle frame, m.
    spacing : float
        Grid spacing, m (the same along x and y).
    mask : (nx, ny) bool array
        Grid points inside the FE nodes' hull (the candidates); the others carry no force.
    xy : (n, 2) array
        The candidates' (x, y), m, in C order of the (nx, ny) grid.
    W : (n, nc) sparse matrix
        Interpolation from the FE contact nodes (rows sum to 1).
    z_static : (n,) array
        Interpolated static height of the tread surface, m.
    area : float
        Cell area, m^2.
    """

    x: np.ndarray
    y: np.ndarray
    spacing: float
    mask: np.ndarray
    xy: np.ndarray
    W: sp.csr_matrix
    z_static: np.ndarray

    @property
    def n(self) -> int:
        """Number of candidate nodes."""
        return self.xy.shape[0]

    @property
    def area(self) -> float:
        """Cell area, m^2."""
        return self.spacing**2

    @property
    def shape(self) -> tuple[int, int]:
        """(nx, ny) of the full rectangle."""
        return self.mask.shape

    def to_grid(self, v: np.ndarray) -> np.ndarray:
        """Scatter the (n,) candidate values into an (nx, ny) array (zeros outside)."""
        g = np.zeros(self.mask.shape)
        g[self.mask] = v
        return g

    def column_source(self, k: int) -> np.ndarray:
        """(n,) indices of the candidate ``k >= 0`` grid columns towards +x of each
        candidate, -1 where that cell is no candidate or off the rectangle (cached)."""
        cache = self.__dict__.setdefault("_column_source", {})
        k = int(k)
        if k not in cache:
            if k < 0:
                raise ValueError(f"a whole shift towards +x needs k >= 0 cells, got {k}")
            idx = np.full(self.mask.shape, -1, np.int64)
            idx[self.mask] = np.arange(self.n)
            src = np.full(self.mask.shape, -1, np.int64)
            nx = self.mask.shape[0]
            if k < nx:
                src[: nx - k] = idx[k:]
            cache[k] = src[self.mask]
        return cache[k]

    def shift_columns(self, v: np.ndarray, k: int) -> np.ndarray:
        """The values ``v`` taken ``k >= 0`` whole cells towards +x (zero where that cell is
        no candidate or off the rectangle), on the last axis of ``v`` (``(..., n)``: a stack
        of candidate fields at once), as one gather."""
        src = self.column_source(k)
        out = np.take(v, np.maximum(src, 0), axis=-1)
        out[..., src < 0] = 0.0
        return out

    def shift_x(self, v: np.ndarray, cells: float) -> np.ndarray:
        """The candidate values ``v`` taken at ``x + cells * spacing``: linear in x between
        grid columns, zero where that point leaves the rectangle or lands next to a cell
        that is not a candidate (zero there).

        Parameters
        ----------
        v : (n,) array
            Values on the candidates.
        cells : float
            Shift in grid spacings (any sign); a whole number >= 0 (dt auto's) is a copy,
            done as one gather (:meth:`shift_columns`).
        """
        if cells >= 0 and cells == int(cells):
            return self.shift_columns(v, int(cells))
        g = self.to_grid(v)
        nx = g.shape[0]
        i0 = int(np.floor(cells))
        fr = float(cells - i0)
        out = np.zeros_like(g)
        for k, wgt in ((i0, 1.0 - fr), (i0 + 1, fr)):
            if wgt == 0.0 or abs(k) >= nx:
                continue
            if k >= 0:
                out[: nx - k] += wgt * g[k:]
            else:
                out[-k:] += wgt * g[: nx + k]
        return out[self.mask]


def _spans_area(xy: np.ndarray) -> bool:
    """True when the points ``xy`` (n, 2) do not all lie on one line."""
    xy = np.asarray(xy, float)
    if xy.ndim != 2 or xy.shape[0] < 3:
        return False
    s = np.linalg.svd(xy - xy.mean(axis=0), compute_uv=False)
    return bool(s[1] > 1e-9 * max(s[0], 1e-300))


def contact_nodes_span_area(tyre: Any) -> bool:
    """True when the contact nodes of ``tyre`` (a ModalBasis, RollingModel, RollingTyre or
    ContactSystem) spread in x and y, so that a regular grid can interpolate between them;
    False for a ring model (one line of nodes) or a tyre without contact nodes."""
    from ._grid import ContactGrid

    grid = getattr(tyre, "grid", None)
    if isinstance(grid, ContactGrid):
        return _spans_area(grid.xy)
    model = getattr(tyre, "model", tyre)
    if getattr(model, "contact_nodes", None) is None or len(model.contact_nodes) == 0:
        return False
    if hasattr(model, "contact_index"):  # a RollingModel
        return _spans_area(ContactGrid.from_model(model).xy)
    nodes = np.asarray(model.nodes, float)  # a ModalBasis: rows of its node table
    return _spans_area(nodes[np.asarray(model.contact_nodes, np.int64), :2])


def _check_2d(xy: np.ndarray) -> None:
    """Refuse contact nodes that do not span an area (the interpolation is 2D)."""
    xy = np.asarray(xy, float)
    if _spans_area(xy):
        return
    raise ValueError(
        f"the fine grid interpolates between contact nodes spread in x and y; these "
        f"{xy.shape[0]} nodes lie on one line (a ring or single-line tyre): use the FE "
        "contact nodes for this tyre (drop grid_mm; --grid nodes)"
    )


def fine_grid(grid: ContactGrid, grid_mm: float, margin_mm: float = 5.0) -> FineGrid:
    """The regular grid of spacing ``grid_mm`` (mm) over the static patch of ``grid``.

    Parameters
    ----------
    grid : ContactGrid
        The FE contact nodes (their ``f0 > 0`` define the static patch; an unloaded grid
        uses all nodes).
    grid_mm : float
        Spacing, mm.
    margin_mm : float
        Margin around the static patch's bounding box, mm (clipped to the nodes' hull).
    """
    check_grid_mm(grid_mm)
    h = float(grid_mm) * 1e-3
    _check_2d(grid.xy)
    patch = grid.xy[grid.f0 > 0] if grid.is_loaded else grid.xy
    lo = np.maximum(patch.min(axis=0) - margin_mm * 1e-3, grid.xy.min(axis=0))
    hi = np.minimum(patch.max(axis=0) + margin_mm * 1e-3, grid.xy.max(axis=0))
    nx = int(np.floor((hi[0] - lo[0]) / h + 1e-9)) + 1
    ny = int(np.floor((hi[1] - lo[1]) / h + 1e-9)) + 1
    need, free = SETUP_BYTES_PER_CELL * float(nx) * float(ny), available_memory()
    if free is not None and need > 0.8 * free:  # before anything of that size is allocated
        finest = grid_mm * np.sqrt(need / (0.8 * free))
        raise ValueError(
            f"a {grid_mm:g} mm grid over the patch has {nx} x {ny} cells and its set-up needs "
            f"about {need / 1024**3:.3g} GiB, but {free / 1024**3:.3g} GiB is free: use "
            f"grid_mm >= {finest:.3g}"
        )
    cx, cy = 0.5 * (lo + hi)
    x = cx + (np.arange(nx) - 0.5 * (nx - 1)) * h
    y = cy + (np.arange(ny) - 0.5 * (ny - 1)) * h
    X, Y = np.meshgrid(x, y, indexing="ij")
    pts = np.column_stack([X.ravel(), Y.ravel()])
    tri = Delaunay(np.asarray(grid.xy, float))
    simp, bary = _locate_regular(tri, x, y)
    keep = simp >= 0
    inside = keep.reshape(nx, ny)
    xy = pts[keep]
    W = _weights(tri, simp[keep], bary[keep], grid.nc)
    return FineGrid(x=x, y=y, spacing=h, mask=inside, xy=xy, W=W, z_static=W @ grid.z_static)


def holdout_error(grid: ContactGrid, field: np.ndarray, every: int = 5) -> dict:
    """Error of the scattered-linear interpolation at held-out FE nodes.

    Every ``every``-th FE node inside the hull of the others is dropped, ``field``
    ((nc,) or (nc, k)) is interpolated to it from the rest, and compared.

    Returns
    -------
    dict
        ``n_held_out``, ``max_abs``, ``rms`` (units of ``field``) and ``rel_max`` (max
        abs error / max |field|).
    """
    f = np.asarray(field)
    f2 = f.reshape(f.shape[0], -1)
    held = np.zeros(grid.nc, bool)
    held[::every] = True
    keep = ~held
    tri = Delaunay(grid.xy[keep])
    inside = np.flatnonzero(held)[_locate(tri, grid.xy[held])[0] >= 0]
    ok = np.zeros(grid.nc, bool)
    ok[inside] = True
    W = interpolation_matrix(grid.xy[keep], grid.xy[ok])
    err = W @ f2[keep] - f2[ok]
    scale = float(np.max(np.abs(f2)))
    return {
        "n_held_out": int(ok.sum()),
        "max_abs": float(np.max(np.abs(err))),
        "rms": float(np.sqrt(np.mean(np.abs(err) ** 2))),
        "rel_max": float(np.max(np.abs(err)) / scale) if scale > 0 else 0.0,
    }
