"""Slow NumPy twins of the kernels in :mod:`._kernels` (same arguments, same in/out
semantics), written for clarity, used by the tests as oracles of the compiled code.

The LCP twin of block principal pivoting solves each principal subsystem afresh with
``numpy.linalg.solve`` (no cached inverse); the engine twins use whole-array NumPy
operations in complex arithmetic.
"""

from __future__ import annotations

import numpy as np

from ._kernels import (
    AUTO_MAX_CHANGES,
    AUTO_REFRESH_STEPS,
    AUTO_STABLE_STEPS,
    BPP,
    MAX_UPDATES,
    PGS,
)

__all__ = [
    "lcp_bpp_ref",
    "lcp_pgs_ref",
    "lcp_ref",
    "run_recursive_ref",
    "run_table_ref",
    "run_direct_ref",
    "lcp_brute_force",
]


def _residual(C, f, w):
    return float(np.max(np.abs(np.minimum(f * np.diag(C), w)))) if f.size else 0.0


def _full_ref(act, cidx, cn):
    idx = np.flatnonzero(act)
    cidx[: idx.size] = idx
    cn[0], cn[1], cn[4] = idx.size, 0, 0


def _sync_ref(act, cidx, cn, auto):
    """The cache bookkeeping of ``_cache_sync`` (which set is "cached", when a fresh
    inverse is due, when AUTO gives up), without any inverse."""
    if cn[0] < 0:
        _full_ref(act, cidx, cn)
        return True
    cached = np.zeros(act.size, dtype=bool)
    cached[cidx[: cn[0]]] = True
    nchg = int(np.sum(act != cached))
    if nchg == 0:
        return True
    limit = AUTO_MAX_CHANGES if auto else max(4, int(act.sum()) // 8)
    if nchg > limit or cn[1] + nchg > MAX_UPDATES:
        if auto and (nchg > limit or cn[4] < AUTO_REFRESH_STEPS):
            return False
        _full_ref(act, cidx, cn)
        return True
    idx = np.flatnonzero(act)
    cidx[: idx.size] = idx
    cn[0] = idx.size
    cn[1] += nchg
    return True


def lcp_bpp_ref(C, cdiag, q, f, w, act, cidx, cn, cinv, tol, max_iter, auto=False):
    """Twin of ``_lcp_bpp``: fresh solves, no inverse (``cinv`` is ignored; ``cidx``/``cn``
    carry the same bookkeeping as the kernel's cache)."""
    n = q.size
    scale = np.max(np.abs(q)) if n else 0.0
    eps = tol * (scale if scale > 0 else 1.0)
    d = np.diag(C)
    best, tries = n + 1, 3
    for it in range(1, max_iter + 1):
        if not _sync_ref(act, cidx, cn, auto):
            return 0, 0.0
        A = np.flatnonzero(act)
        f[:] = 0.0
        if A.size:
            f[A] = -np.linalg.solve(C[np.ix_(A, A)], q[A])
        w[:] = q + C @ f
        w[A] = 0.0
        viol = np.where(act, f * d < -eps, w < -eps)
        nviol = int(viol.sum())
        if nviol == 0:
            return it, _residual(C, f, w)
        if nviol < best or tries > 0:
            if nviol < best:
                best, tries = nviol, 3
            else:
                tries -= 1
            act[viol] = ~act[viol]
        else:
            last = int(np.flatnonzero(viol)[-1])
            act[last] = not act[last]
    return -max_iter, _residual(C, f, w)


def lcp_pgs_ref(C, cdiag, q, f, w, tol, max_iter):
    """Twin of ``_lcp_pgs``."""
    n = q.size
    scale = np.max(np.abs(q)) if n else 0.0
    eps = tol * (scale if scale > 0 else 1.0)
    it, dmax = 0, 0.0
    while it < max_iter:
        it += 1
        dmax = 0.0
        for i in range(n):
            r = q[i] + C[i] @ f
            fn = max(f[i] - r / C[i, i], 0.0)
            dmax = max(dmax, abs(fn - f[i]) * C[i, i])
            f[i] = fn
        if dmax <= eps:
            break
    w[:] = q + C @ f
    res = _residual(C, f, w)
    return (-it, res) if dmax > eps else (it, res)


def lcp_ref(method, C, cdiag, q, f, w, act, cidx, cn, cinv, tol, max_iter):
    """Twin of ``_lcp`` (including the AUTO switching between pivoting and PGS)."""
    if method == PGS:
        it, res = lcp_pgs_ref(C, cdiag, q, f, w, tol, max_iter)
        act[:] = f > 0
        return it, res
    if method == BPP:
        return lcp_bpp_ref(C, cdiag, q, f, w, act, cidx, cn, cinv, tol, max_iter, False)
    cn[4] += 1
    if cn[3] == 0:
        fsave = f.copy()
        it, res = lcp_bpp_ref(C, cdiag, q, f, w, act, cidx, cn, cinv, tol, max_iter, True)
        if it != 0:
            return it, res
        f[:] = fsave
        cn[3], cn[2] = 1, 0
        it, res = lcp_pgs_ref(C, cdiag, q, f, w, tol, max_iter)
        act[:] = f > 0
        return it, res
    it, res = lcp_pgs_ref(C, cdiag, q, f, w, tol, max_iter)
    new = f > 0
    cn[2] = cn[2] + 1 if np.array_equal(new, act) else 0
    act[:] = new
    if it > 0 and cn[2] >= AUTO_STABLE_STEPS and cn[4] >= AUTO_REFRESH_STEPS:
        _full_ref(act, cidx, cn)
        cn[3] = 0
    return it, res


def lcp_brute_force(C, q):
    """Solve the LCP by trying every active set (2^n of them; n <= ~12). Returns f."""
    n = q.size
    tol = 1e-12 * max(1.0, float(np.max(np.abs(q))))
    for mask in range(1 << n):
        A = np.array([i for i in range(n) if mask >> i & 1], dtype=np.int64)
        f = np.zeros(n)
        if A.size:
            f[A] = -np.linalg.solve(C[np.ix_(A, A)], q[A])
        w = q + C @ f
        inact = np.setdiff1d(np.arange(n), A)
        if np.all(f[A] * np.diag(C)[A] >= -tol) and np.all(w[inact] >= -tol):
            return np.maximum(f, 0.0)
    raise RuntimeError("no solution found by enumeration (is C a P-matrix?)")


def _tail(
    n,
    ubar,
    hrow,
    b,
    Cf0,
    C,
    cdiag,
    Cs,
    f0,
    f,
    act,
    cidx,
    cn,
    cinv,
    method,
    tol,
    max_iter,
    F,
    U,
    RES,
    IT,
):
    """LCP of one row; ``u = ubar + C_s df`` always (the kernel may use the gap identity)."""
    q = b + ubar - hrow - Cf0
    w = np.empty_like(q)
    it, res = lcp_ref(method, C, cdiag, q, f, w, act, cidx, cn, cinv, tol, max_iter)
    df = f - f0
    U[n] = ubar + Cs @ df
    F[n] = f
    RES[n] = res
    IT[n] = it
    return it > 0, df


def run_recursive_ref(
    n0,
    n1,
    heights,
    E,
    c0,
    c1,
    Lr,
    Li,
    Rr,
    Ri,
    zr,
    zi,
    rdr,
    rdi,
    b,
    Cf0,
    C,
    cdiag,
    Cs,
    ctd,
    ct_diag,
    f0,
    f,
    act,
    cidx,
    cn,
    cinv,
    method,
    tol,
    max_iter,
    F,
    U,
    RES,
    IT,
    progress,
):
    """Twin of ``_run_recursive``."""
    L = Lr + 1j * Li
    R = Rr + 1j * Ri
    z = zr + 1j * zi
    rdf = rdr + 1j * rdi
    for n in range(n0, n1):
        z = E * z + c0 * rdf
        ubar = 2.0 * np.real(L @ z)
        ok, df = _tail(
            n,
            ubar,
            heights[n - n0],
            b,
            Cf0,
            C,
            cdiag,
            Cs,
            f0,
            f,
            act,
            cidx,
            cn,
            cinv,
            method,
            tol,
            max_iter,
            F,
            U,
            RES,
            IT,
        )
        zr[:], zi[:] = z.real, z.imag
        if not ok:
            return n
        rdf = R @ df
        z = z + c1 * rdf
        zr[:], zi[:], rdr[:], rdi[:] = z.real, z.imag, rdf.real, rdf.imag
        progress[0] = n
    return 0


def run_table_ref(
    n0,
    n1,
    heights,
    H,
    hist,
    ubase,
    dfs,
    b,
    Cf0,
    C,
    cdiag,
    Cs,
    ctd,
    ct_diag,
    f0,
    f,
    act,
    cidx,
    cn,
    cinv,
    method,
    tol,
    max_iter,
    F,
    U,
    RES,
    IT,
    progress,
):
    """Twin of ``_run_table``."""
    K = hist.shape[0]
    for n in range(n0, n1):
        ks = np.arange(1, min(K, n) + 1)
        ubar = ubase + np.einsum("kij,kj->i", H[ks], hist[(n - ks) % K])
        ok, df = _tail(
            n,
            ubar,
            heights[n - n0],
            b,
            Cf0,
            C,
            cdiag,
            Cs,
            f0,
            f,
            act,
            cidx,
            cn,
            cinv,
            method,
            tol,
            max_iter,
            F,
            U,
            RES,
            IT,
        )
        if not ok:
            return n
        hist[n % K] = df - dfs
        progress[0] = n
    return 0


def run_direct_ref(
    n0,
    n1,
    heights,
    poles,
    bw,
    dt,
    Lr,
    Li,
    Rr,
    Ri,
    hist,
    ubase,
    dfs,
    b,
    Cf0,
    C,
    cdiag,
    Cs,
    ctd,
    ct_diag,
    f0,
    f,
    act,
    cidx,
    cn,
    cinv,
    method,
    tol,
    max_iter,
    F,
    U,
    RES,
    IT,
    progress,
):
    """Twin of ``_run_direct``: ``H_k`` of Eq. (26) built explicitly for each lag."""
    K = hist.shape[0]
    L = Lr + 1j * Li
    R = Rr + 1j * Ri
    for n in range(n0, n1):
        ubar = ubase.copy()
        for k in range(1, min(K, n) + 1):
            wk = np.exp(poles * ((k - 1) * dt)) * bw
            Hk = 2.0 * np.real((L * wk) @ R)
            ubar += Hk @ hist[(n - k) % K]
        ok, df = _tail(
            n,
            ubar,
            heights[n - n0],
            b,
            Cf0,
            C,
            cdiag,
            Cs,
            f0,
            f,
            act,
            cidx,
            cn,
            cinv,
            method,
            tol,
            max_iter,
            F,
            U,
            RES,
            IT,
        )
        if not ok:
            return n
        hist[n % K] = df - dfs
        progress[0] = n
    return 0
