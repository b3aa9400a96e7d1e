"""The projected CG's vector work on the fine grid, fused (issue 16).

Each Polonsky-Keer iteration of :func:`._fine_lcp._pk` does about twenty elementwise
passes over the grid's candidates around its operator products; at 1 mm (16,422
candidates) they cost about 0.2 ms per iteration as separate NumPy calls. Here they are
private ``@njit`` kernels, each with a NumPy twin of the same arguments and results
(``KERNELS`` and ``TWINS``; the tests run the solver with both).

- ``natural(d, f, g)``: the natural residual ``max_i |min(d_i f_i, g_i)|``, m.
- ``masked(f, g, out)``: ``out = g`` on the nodes in contact (``f > 0``), else 0.
- ``search(f, z, g, t, G_old, delta)``: ``G = sum_{f>0} g z``; unless ``G <= 0``, the new
  search direction in place, ``t = z + (G / G_old) t`` on the nodes in contact
  (``t = z`` there when not ``delta``), 0 elsewhere. Returns ``G``.
- ``dots(r, t, g)``: ``(r . t, g . t)``.
- ``step(f, g, t, tau)``: ``f <- max(f - tau t, 0)`` in place, and the nodes out of
  contact with a negative gap enter with ``f = -tau g``. Returns (clipped, entered).
- ``wmw(t, Wi, Wd, MT, u, out)``: the structure's product ``out = W M W^T t`` with the
  rows of ``W`` as (n, k) columns ``Wi`` and weights ``Wd``, ``MT = M^T`` (C order) and
  ``u`` an (nc,) work array; the columns of ``M`` whose FE node carries no force are
  skipped (issue 25: 0.08 against 0.2-0.4 ms for the sparse-dense-sparse product at 1 mm).

Nothing here validates: the callers pass float64 arrays of one length.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from numba import njit

from .._config import NJIT_FLAGS

__all__ = ["KERNELS", "TWINS"]


@njit(**NJIT_FLAGS)
def _natural(d, f, g):
    m = 0.0
    for i in range(f.size):
        a = d[i] * f[i]
        b = g[i]
        v = abs(a if a < b else b)
        if v > m:
            m = v
    return m


@njit(**NJIT_FLAGS)
def _masked(f, g, out):
    for i in range(f.size):
        out[i] = g[i] if f[i] > 0.0 else 0.0


@njit(**NJIT_FLAGS)
def _search(f, z, g, t, G_old, delta):
    G = 0.0
    for i in range(f.size):
        if f[i] > 0.0:
            G += g[i] * z[i]
    if G <= 0.0:
        return G
    beta = G / G_old
    for i in range(f.size):
        if f[i] > 0.0:
            t[i] = z[i] + beta * t[i] if delta else z[i]
        else:
            t[i] = 0.0
    return G


@njit(**NJIT_FLAGS)
def _dots(r, t, g):
    rt = 0.0
    gt = 0.0
    for i in range(t.size):
        rt += r[i] * t[i]
        gt += g[i] * t[i]
    return rt, gt


@njit(**NJIT_FLAGS)
def _step(f, g, t, tau):
    clipped = 0
    entered = 0
    for i in range(f.size):
        if f[i] > 0.0:
            v = f[i] - tau * t[i]
            if v < 0.0:
                clipped += 1
                v = 0.0
            f[i] = v
        elif g[i] < 0.0:  # out of contact (f = 0, t = 0) and penetrating: it enters
            f[i] = -tau * g[i]
            entered += 1
    return clipped, entered


# inlined (Numba IR): its callers compile to what they were with the loop written in them,
# bit for bit under the fastmath flags
@njit(inline="always", **NJIT_FLAGS)
def _rows_product(MT, u, v):
    """``v = MT^T u`` from the rows of ``MT`` (C order) whose ``u`` is not zero: the FE
    nodes' product of the structure's kernels (:func:`_wmw`) and of the near-field ones
    (:mod:`._fine_near`), in the arrays' own precision."""
    nc = u.size
    v[:] = 0.0
    for c in range(nc):
        uc = u[c]
        if uc != 0.0:
            mrow = MT[c]
            for r in range(nc):
                v[r] += mrow[r] * uc


@njit(**NJIT_FLAGS)
def _wmw(t, Wi, Wd, MT, u, out):
    nc = u.size
    u[:] = 0.0
    for p in range(t.size):
        x = t[p]
        if x != 0.0:
            for k in range(Wi.shape[1]):
                u[Wi[p, k]] += Wd[p, k] * x
    v = np.zeros(nc)
    _rows_product(MT, u, v)
    for p in range(t.size):
        s = 0.0
        for k in range(Wi.shape[1]):
            s += Wd[p, k] * v[Wi[p, k]]
        out[p] = s


def _natural_np(d, f, g):
    return float(np.max(np.abs(np.minimum(d * f, g)))) if f.size else 0.0


def _masked_np(f, g, out):
    out[:] = np.where(f > 0.0, g, 0.0)


def _search_np(f, z, g, t, G_old, delta):
    Ic = f > 0.0
    G = float(np.add.reduce(np.where(Ic, g * z, 0.0)))
    if G <= 0.0:
        return G
    t[:] = np.where(Ic, z + (G / G_old) * t, 0.0) if delta else np.where(Ic, z, 0.0)
    return G


def _dots_np(r, t, g):
    # not np.dot: a threaded BLAS ddot spins against other processes on a shared machine
    return float(np.add.reduce(r * t)), float(np.add.reduce(g * t))


def _step_np(f, g, t, tau):
    Ic = f > 0.0
    ft = f - tau * t
    clipped = int(np.count_nonzero(Ic & (ft < 0.0)))
    enter = ~Ic & (g < 0.0)
    f[:] = np.where(Ic, np.maximum(ft, 0.0), np.where(enter, -tau * g, f))
    return clipped, int(np.count_nonzero(enter))


def _wmw_np(t, Wi, Wd, MT, u, out):
    u[:] = np.bincount(Wi.ravel(), weights=(Wd * t[:, None]).ravel(), minlength=u.size)
    v = MT.T @ u
    out[:] = np.sum(Wd * v[Wi], axis=1)


#: the compiled kernels
KERNELS = SimpleNamespace(
    natural=_natural, masked=_masked, search=_search, dots=_dots, step=_step, wmw=_wmw
)
#: their NumPy twins (same arguments, same results to round-off)
TWINS = SimpleNamespace(
    natural=_natural_np,
    masked=_masked_np,
    search=_search_np,
    dots=_dots_np,
    step=_step_np,
    wmw=_wmw_np,
)
