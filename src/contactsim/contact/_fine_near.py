"""A cheap approximation of the fine grid's compliance, for the inner solves of the
projected CG (issue 25; docs/fine-grid.md section 6).

``C = W C_fe W^T + C_layer`` (:mod:`._fine_lcp`) costs a zero-padded FFT pair per product
(the layer, 0.8 ms at 1 mm on builtin:fe3d). The layer's kernel is not short: with
nu = 0.5 its far field ``~ -h^2 / r^3`` cancels most of its near field under a smooth load
(its sum beyond 4 mm is -2.3 times its centre value at 1 mm, against +0.11 for the whole
kernel), so a truncated stencil alone answers a smooth load with the wrong compliance.
Here the kernel is split by a smooth window ``w(r)`` (1 up to ``r1`` cells, a cubic step
to 0 at ``r2``):

``A = K_near + W (C_fe + T) W^T``

- ``K_near``: the kernel times ``w`` as a real-space stencil of ``(2 ceil(r2) + 1)^2``
  taps, applied from the cells that carry force (in contact: a fifth of the grid);
- ``T``: the rest of the kernel, ``K_tail = K_layer - K_near``, projected onto the span
  of ``W`` (the FE nodes' linear interpolation, 3.9 mm apart on fe3d):
  ``P K_tail P`` with ``P = W (W^T W)^+ W^T``, i.e. ``T = (W^T W)^+ W^T K_tail W
  (W^T W)^+`` (nc x nc, one FFT product per FE node at set-up). The tail is smooth over
  ``r2``, so the linear interpolation carries most of it, and it joins the structure's
  ``C_fe`` in one low-rank product.

``A`` is not ``C``: on builtin:fe3d at 1 mm (a real step's 3126 cells in contact) the
eigenvalues of ``A^{-1} C`` lie in [0.97, 1.05] (r1, r2 = 3, 6). :func:`._fine_lcp.pcg_lcp`
therefore uses it only inside a defect correction, whose every pass ends with the exact
gaps ``q + C f`` (FFT, double precision) and whose stopping rule is the full problem's:
the solution meets the same tolerance as without it. The products run in single precision
(their error, ~1e-7, is far below ``A``'s own).

The product is one fused ``@njit`` kernel (:func:`_near_apply`) with a NumPy twin
(:func:`_near_apply_np`; the tests compare them).
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft
from numba import njit

from .._config import NJIT_FLAGS, loop_blas_threads
from ._fine_kernels import _dots, _natural, _rows_product, _search

__all__ = ["NearOperator", "window", "tail_matrix", "w_rows"]

#: the window's radii in grid cells (r1: full kernel, r2: none of it); measured on
#: builtin:fe3d at 1 mm (docs/fine-grid.md section 6)
R1, R2 = 3.0, 6.0


def window(r: np.ndarray, r1: float, r2: float) -> np.ndarray:
    """The near field's share of the kernel at the distances ``r`` (cells): 1 up to ``r1``,
    ``1 - (3 x^2 - 2 x^3)`` with ``x = (r - r1) / (r2 - r1)`` between, 0 beyond ``r2``."""
    if r2 <= r1:
        return (r <= r1).astype(float)
    x = np.clip((np.asarray(r, float) - r1) / (r2 - r1), 0.0, 1.0)
    return 1.0 - x * x * (3.0 - 2.0 * x)


def _offsets(nx: int, ny: int) -> np.ndarray:
    """Distances (cells) of the kernel's offsets ``-(n-1) .. n-1``, (2nx-1, 2ny-1)."""
    ix = np.arange(-(nx - 1), nx)[:, None]
    iy = np.arange(-(ny - 1), ny)[None, :]
    return np.hypot(ix, iy)


def tail_matrix(
    layer, W, mask: np.ndarray, r1: float, r2: float, work_bytes: float = 64 * 2**20
) -> np.ndarray:
    """``T = (W^T W)^+ W^T K_tail W (W^T W)^+`` (nc x nc, m/N, symmetrised) of the layer's
    kernel beyond the window (module docstring): one padded FFT product per column of
    ``W``, as many at a time as fit in ``work_bytes`` of temporaries (at most 16; 1 mm:
    16, 0.25 mm: 3)."""
    nx, ny = layer.nx, layer.ny
    kt = layer.kernel * (1.0 - window(_offsets(nx, ny), r1, r2))
    P = layer.shape_padded
    kp = np.zeros(P)
    kp[np.ix_(np.arange(-(nx - 1), nx) % P[0], np.arange(-(ny - 1), ny) % P[1])] = kt
    kh = np.ascontiguousarray(sfft.rfft2(kp).real)  # even kernel: a real symbol
    Wc = W.tocsc()
    Wr = W.tocsr()
    nc = W.shape[1]
    KW = np.zeros((nc, nc))  # W^T K_tail W
    i, j = np.nonzero(mask)
    Px, Py = P
    per_column = 16.0 * Px * (Py // 2 + 1) + 16.0 * nx * Py  # spectrum, field and image
    chunk = int(max(1, min(16, work_bytes // per_column)))
    for c0 in range(0, nc, chunk):
        cols = range(c0, min(c0 + chunk, nc))
        g = np.zeros((len(cols), nx, Py))
        for m, c in enumerate(cols):
            a, b = Wc.indptr[c], Wc.indptr[c + 1]
            rows = Wc.indices[a:b]
            g[m, i[rows], j[rows]] = Wc.data[a:b]
        # the layer's pruned transforms (FFTLayer._convolve), a chunk of columns at a time
        cb = np.zeros((len(cols), Px, Py // 2 + 1), complex)
        cb[:, :nx] = sfft.rfft(g, axis=2)
        cb = sfft.fft(cb, axis=1, overwrite_x=True)
        cb *= kh
        u = sfft.irfft(sfft.ifft(cb, axis=1, overwrite_x=True)[:, :nx], n=Py, axis=2)
        KW[:, c0 : c0 + len(cols)] = Wr.T @ u[:, :, :ny][:, mask].T
    M = (Wr.T @ Wr).toarray()
    with loop_blas_threads():  # a 481 x 481 eigh: threads only spin
        ev, Q = np.linalg.eigh(0.5 * (M + M.T))
    keep = ev > 1e-12 * max(float(ev.max()), 1e-300)  # FE nodes off the grid: no column
    Mi = (Q[:, keep] / ev[keep]) @ Q[:, keep].T
    T = Mi @ KW @ Mi
    return 0.5 * (T + T.T)


@njit(**NJIT_FLAGS)
def _near_tail(t, sub, ci, cj, R, Wi, Wd, MT, G, u, v, out):
    """The end both near-field kernels share: the tail product ``v = MT^T u`` (rows with
    force only) and each cell's stencil sum plus its interpolated tail, into ``out``."""
    _rows_product(MT, u, v)
    for p in range(t.size):
        e = sub[p]
        s = G[ci[e] + R, cj[e] + R]
        for k in range(Wi.shape[1]):
            s += Wd[e, k] * v[Wi[e, k]]
        out[p] = s


@njit(**NJIT_FLAGS)
def _near_apply(t, sub, ci, cj, S, span, Wi, Wd, MT, tg, G, u, v, out):
    """``out = K_near t + W M W^T t`` on the candidates ``sub`` (indices into the grid cells
    ``ci``, ``cj`` and the rows ``Wi``, ``Wd`` of ``W`` as (n, k) columns and weights;
    ``t``, ``out`` on ``sub``), in the precision of
    the work arrays: ``tg`` (nx, ny), ``G`` (nx + 2R, ny + 2R) (the stencil's output,
    padded so that no tap leaves it), ``u``, ``v`` (nc,). ``span[a]``: the half-width of
    the stencil's row ``a``; ``MT``: ``M`` transposed (C order).

    The stencil runs along each grid row from its first to its last cell with force (one
    contiguous, vectorised pass per tap: the cells in contact are spread over the rows)."""
    nx, ny = tg.shape
    R = span.size // 2
    tg[:] = 0.0
    G[:] = 0.0
    u[:] = 0.0
    for p in range(t.size):
        x = t[p]
        if x != 0.0:
            e = sub[p]
            tg[ci[e], cj[e]] = x
            for k in range(Wi.shape[1]):
                u[Wi[e, k]] += Wd[e, k] * x
    for i in range(nx):
        row = tg[i]
        j0 = 0
        while j0 < ny and row[j0] == 0.0:
            j0 += 1
        if j0 == ny:
            continue
        j1 = ny
        while row[j1 - 1] == 0.0:
            j1 -= 1
        L = j1 - j0
        src = row[j0:j1]
        for a in range(-R, R + 1):
            B = span[a + R]
            grow = G[i + a + R]
            srow = S[a + R]
            for b in range(-B, B + 1):
                s = srow[b + R]
                dst = grow[j0 + b + R : j0 + b + R + L]
                for m in range(L):
                    dst[m] += s * src[m]
    _near_tail(t, sub, ci, cj, R, Wi, Wd, MT, G, u, v, out)


def _near_apply_np(t, sub, ci, cj, S, span, Wi, Wd, MT, tg, G, u, v, out):
    """The NumPy twin of :func:`_near_apply` (same arguments, same results to round-off;
    computes in float64 whatever the work arrays' precision)."""
    nx, ny = tg.shape
    R = span.size // 2
    ci, cj, Wi, Wd = ci[sub], cj[sub], Wi[sub], Wd[sub]
    tp = np.zeros((nx + 2 * R, ny + 2 * R))
    tp[ci + R, cj + R] = t
    acc = np.zeros((nx, ny))
    for a in range(-R, R + 1):
        for b in range(-span[a + R], span[a + R] + 1):
            acc += float(S[a + R, b + R]) * tp[R - a : R - a + nx, R - b : R - b + ny]
    wd = Wd.astype(float)
    uu = np.bincount(Wi.ravel(), weights=(wd * t[:, None]).ravel(), minlength=u.size)
    vv = MT.T.astype(float) @ uu
    out[:] = acc[ci, cj] + np.sum(wd * vv[Wi], axis=1)


@njit(**NJIT_FLAGS)
def _near_apply_sparse(t, sub, ci, cj, S, span, Wi, Wd, MT, tg, G, u, v, out):
    """:func:`_near_apply` for forces on a few cells: the stencil from each cell with
    force on its own (short rows, no pass along the grid's rows). The same arguments and
    results; for the corrections of a projection (the clipped and entered cells)."""
    nx, ny = tg.shape
    R = span.size // 2
    G[:] = 0.0
    u[:] = 0.0
    for p in range(t.size):
        x = t[p]
        if x == 0.0:
            continue
        e = sub[p]
        xs = G.dtype.type(x)
        i, j = ci[e], cj[e]
        for k in range(Wi.shape[1]):
            u[Wi[e, k]] += Wd[e, k] * xs
        for a in range(-R, R + 1):
            B = span[a + R]
            if B < 0:
                continue
            grow = G[i + a + R, j + R - B : j + R + B + 1]
            srow = S[a + R, R - B : R + B + 1]
            for m in range(2 * B + 1):
                grow[m] += srow[m] * xs
    _near_tail(t, sub, ci, cj, R, Wi, Wd, MT, G, u, v, out)


@njit(**NJIT_FLAGS)
def _step_e(f, g, t, tau, e):
    """:func:`._fine_kernels._step` that also returns the projection's correction ``e``
    (``f`` after the step minus ``f - tau t``: the clipped cells' ``tau t - f``, the
    entered cells' ``-tau g``, exactly 0 elsewhere). Returns (clipped, entered)."""
    clipped = 0
    entered = 0
    for i in range(f.size):
        e[i] = 0.0
        if f[i] > 0.0:
            v = f[i] - tau * t[i]
            if v < 0.0:
                clipped += 1
                e[i] = -v
                v = 0.0
            f[i] = v
        elif g[i] < 0.0:
            f[i] = -tau * g[i]
            e[i] = f[i]
            entered += 1
    return clipped, entered


def _step_e_np(f, g, t, tau, e):
    """The NumPy twin of :func:`_step_e`."""
    Ic = f > 0.0
    ft = f - tau * t
    clip = Ic & (ft < 0.0)
    enter = ~Ic & (g < 0.0)
    e[:] = np.where(clip, -ft, np.where(enter, -tau * g, 0.0))
    f[:] = np.where(Ic, np.maximum(ft, 0.0), np.where(enter, -tau * g, f))
    return int(np.count_nonzero(clip)), int(np.count_nonzero(enter))


@njit(**NJIT_FLAGS)
def _inner_pk(d, g, f, eps, max_iter, refresh, sub, ci, cj, S, span, Wi, Wd, MT, tg, G, u, v):
    """The projected CG of :func:`._fine_lcp._pk` on ``A`` (``stale_ok``, no
    preconditioner), compiled as a whole: ``w = g0 + A (f - f0)`` from the forces ``f0``
    (``f`` at the start, updated in place) with their gaps ``g0`` (exact). The gaps are
    refreshed as ``g0 + A (f - f0)``, so the single precision's error scales with the
    pass's change, not with the whole displacement (which it would not resolve below
    ~1e-7 of it); after a projection of fewer than an eighth of the cells, by the image of
    the projection's corrections alone (:func:`_near_apply_sparse`). Returns (iterations,
    converged)."""
    n = f.size
    t = np.zeros(n)
    r = np.empty(n)
    f0 = f.copy()
    dfv = np.empty(n)
    ev = np.zeros(n)
    r2 = np.empty(n)
    g0 = g
    g = g.copy()
    delta = False
    G_old = 1.0
    since = 0
    it = 0
    for it in range(max_iter + 1):
        if _natural(d, f, g) <= eps:
            return it, True
        if it == max_iter:
            break
        refill = False
        if not np.any(f > 0.0):
            # nothing in contact yet: one Jacobi step puts the penetrating nodes in
            for i in range(n):
                f[i] = max(-g[i] / d[i], 0.0)
            delta = False
            refill = True
        else:
            Gs = _search(f, g, g, t, G_old, delta)
            if Gs <= 0.0:
                break
            _near_apply(t, sub, ci, cj, S, span, Wi, Wd, MT, tg, G, u, v, r)
            rt, gt = _dots(r, t, g)
            if rt <= 0.0:
                break
            tau = gt / rt
            clipped, entered = _step_e(f, g, t, tau, ev)
            G_old = Gs
            since += 1
            if clipped or entered:
                delta = not entered
                if (clipped + entered) * 8 < n and since < refresh:
                    # a few cells projected: their corrections' image updates the gaps
                    _near_apply_sparse(ev, sub, ci, cj, S, span, Wi, Wd, MT, tg, G, u, v, r2)
                    for i in range(n):
                        g[i] += r2[i] - tau * r[i]
                else:
                    refill = True
            else:
                delta = True
                if since >= refresh:
                    refill = True
                else:
                    for i in range(n):
                        g[i] -= tau * r[i]
        if refill:
            for i in range(n):
                dfv[i] = f[i] - f0[i]
            _near_apply(dfv, sub, ci, cj, S, span, Wi, Wd, MT, tg, G, u, v, r)
            for i in range(n):
                g[i] = g0[i] + r[i]
            since = 0
    return it, False


def w_rows(W, dtype=float) -> tuple[np.ndarray, np.ndarray]:
    """The rows of the sparse ``W`` as (n, k) columns and weights, ``k`` the most entries
    of a row (3 for the barycentric interpolation; shorter rows padded with weight 0)."""
    W = W.tocsr()
    n = W.shape[0]
    cnt = np.diff(W.indptr)
    k = int(cnt.max(initial=1))
    Wi = np.zeros((n, k), np.int64)
    Wd = np.zeros((n, k), dtype)
    pos = np.arange(W.indices.size) - np.repeat(W.indptr[:-1], cnt)
    rows = np.repeat(np.arange(n), cnt)
    Wi[rows, pos] = W.indices
    Wd[rows, pos] = W.data
    return Wi, Wd


class NearOperator:
    """``A = K_near + W (C_fe + T) W^T`` on the candidates of a fine grid, m/N (module
    docstring), or on a subset of them (:meth:`select`).

    Parameters
    ----------
    layer : FFTLayer
        The tread layer on the grid's rectangle.
    W : (n, nc) sparse matrix
        Interpolation from the FE contact nodes to the candidates.
    mask : (nx, ny) bool array
        The candidates.
    C_fe : (nc, nc) array
        The FE contact nodes' compliance, m/N.
    T : (nc, nc) array
        The tail's matrix (:func:`tail_matrix` with the same ``r1``, ``r2``).
    r1, r2 : float
        The window's radii, cells.
    single : bool
        Compute in single precision (default).
    """

    def __init__(self, layer, W, mask, C_fe, T, r1=R1, r2=R2, single=True) -> None:
        dt = np.float32 if single else np.float64
        nx, ny = layer.nx, layer.ny
        R = int(np.ceil(r2))
        a = np.arange(-R, R + 1)
        w = window(np.hypot(a[:, None], a[None, :]), r1, r2)
        # the kernel is only defined to offsets n - 1: zero beyond
        kb = np.zeros((2 * nx - 1 + 2 * R, 2 * ny - 1 + 2 * R))
        kb[R : R + 2 * nx - 1, R : R + 2 * ny - 1] = layer.kernel
        S = kb[nx - 1 : nx + 2 * R, ny - 1 : ny + 2 * R] * w
        nz = S != 0.0  # each row's half-width: the window is round, its corners are zero
        self.span = np.array(
            [int(np.abs(a[nz[m]]).max()) if nz[m].any() else -1 for m in range(a.size)], np.int64
        )
        self.S = np.ascontiguousarray(S, dt)
        self.r1, self.r2, self.single = float(r1), float(r2), bool(single)
        i, j = np.nonzero(mask)
        self._all = (i.astype(np.int64), j.astype(np.int64), *w_rows(W, dt))
        self._every = np.arange(i.size, dtype=np.int64)
        self.MT = np.ascontiguousarray((np.asarray(C_fe, float) + T).T, dt)
        nc = W.shape[1]
        self._tg = np.zeros((nx, ny), dt)
        self._G = np.zeros((nx + 2 * R, ny + 2 * R), dt)
        self._u = np.zeros(nc, dt)
        self._v = np.zeros(nc, dt)
        self.select(None)

    def select(self, sub: np.ndarray | None) -> None:
        """Work on the candidates ``sub`` (indices, increasing) from now on; None: all."""
        self._sub = self._every if sub is None else np.asarray(sub, np.int64)
        self.n = self._sub.size

    def solve(self, d, g, f, eps, max_iter, refresh=25) -> tuple[int, bool]:
        """The LCP ``w = (g - A f) + A f' >= 0`` on the selected candidates from the forces
        ``f`` (updated in place) with the gaps ``g`` there, to the natural residual ``eps``
        (:func:`_inner_pk`; stale gaps accepted). Returns (iterations, converged)."""
        ci, cj, Wi, Wd = self._all
        it, ok = _inner_pk(
            d, g, f, float(eps), int(max_iter), int(refresh), self._sub, ci, cj, self.S,
            self.span, Wi, Wd, self.MT, self._tg, self._G, self._u, self._v,
        )  # fmt: skip
        return int(it), bool(ok)

    def __call__(self, t: np.ndarray, _fn=_near_apply) -> np.ndarray:
        """``A t`` (m) of the forces ``t`` (N) on the selected candidates (float64 in and
        out; forces elsewhere zero)."""
        out = np.empty(self.n)
        ci, cj, Wi, Wd = self._all
        _fn(t, self._sub, ci, cj, self.S, self.span, Wi, Wd, self.MT, self._tg, self._G, self._u,
            self._v, out)  # fmt: skip
        return out
