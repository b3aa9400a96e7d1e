"""Preconditioner of the fine grid's projected CG (issue 16, docs/fine-grid.md).

The fine grid's compliance is ``C = W S_fe W^T + C_layer`` (+ a small skew part): a
well-conditioned tread layer (its symbol varies by about 11x at 1 mm on builtin:fe3d)
plus the structure's low-rank part, which is about 80x more compliant than the layer for a
patch-wide smooth load and is what slows the unpreconditioned CG. The preconditioner is
the Woodbury inverse of ``L + V V^T`` with

- ``L^{-1}`` the layer's inverse as a *periodic* convolution on the grid's rectangle
  (one real FFT pair, no zero padding; wrap-around is harmless in a preconditioner), done
  in single precision;
- ``V = W G`` with ``S_fe = G G^T`` (eigen-decomposition; negative round-off eigenvalues
  clipped), so ``(L + V V^T)^{-1} = P - P W M W^T P`` with ``P = L^{-1}``,
  ``M = G (I + G^T W^T P W G)^{-1} G^T`` (nc x nc, formed once).

Applied to a residual restricted to the nodes in contact, as the bound-constrained CG of
Vollebregt (J. Comput. Phys. 2014) does with its FFT preconditioner. The solution does
not depend on the preconditioner (the stopping rule is the full problem's natural
residual); the iteration count does (1 mm, builtin:fe3d: 15.3 against 24.9 per step,
but 50 against 41 ms: it is off by default, docs/fine-grid.md section 3).
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft

__all__ = ["FinePreconditioner"]


class FinePreconditioner:
    """Approximate inverse of ``W S W^T + C_layer`` on the candidates of a fine grid, N/m.

    Parameters
    ----------
    W : (n, nc) sparse matrix
        Interpolation from the FE contact nodes to the grid's candidates.
    Wt : (nc, n) sparse matrix
        Its transpose (CSR).
    S : (nc, nc) array
        Symmetric structural compliance of the FE contact nodes, m/N.
    mask : (nx, ny) bool array
        The candidates on the grid's rectangle.
    layer : FFTLayer or None
        The tread layer (None: the structure only, ``P`` = a scalar, the mean of
        ``diag`` inverted).
    diag : (n,) array
        Diagonal of ``C``, m/N (the scalar ``P`` without a layer).
    chunk : int
        Columns of ``W G`` formed at a time while building ``M`` (memory
        ``8 n chunk`` bytes).
    """

    def __init__(self, W, Wt, S, mask, layer, diag, chunk: int = 32) -> None:
        self.W, self.Wt, self.mask = W, Wt, mask
        nx, ny = mask.shape
        self.nx, self.ny = nx, ny
        self._scalar = None
        if layer is None:
            self._scalar = 1.0 / float(np.mean(diag))
        else:
            Px = sfft.next_fast_len(nx, real=True)
            Py = sfft.next_fast_len(ny, real=True)
            self.shape = (Px, Py)
            # the kernel at the periodic offsets of the (Px, Py) cell that it covers
            ix = np.arange(Px)
            ix = np.where(ix > Px // 2, ix - Px, ix)
            iy = np.arange(Py)
            iy = np.where(iy > Py // 2, iy - Py, iy)
            okx, oky = np.abs(ix) <= nx - 1, np.abs(iy) <= ny - 1
            kp = np.zeros((Px, Py))
            kp[np.ix_(okx, oky)] = layer.kernel[np.ix_(ix[okx] + nx - 1, iy[oky] + ny - 1)]
            sym = sfft.rfft2(kp).real  # the kernel is even: a real symbol
            # a symbol <= 0 would make P indefinite; clip at 1e-6 of its top (1 mm: >0.09)
            floor = 1e-6 * float(sym.max())
            #: smallest over largest symbol of the periodic layer (its condition number's
            #: inverse; the clip is active when this is below 1e-6)
            self.symbol_ratio = float(sym.min() / sym.max())
            self._inv = (1.0 / np.maximum(sym, floor)).astype(np.float32)
            self._buf = np.zeros((Px, Py), np.float32)
            i, j = np.nonzero(mask)
            self._idx = i * Py + j  # flat indices of the candidates in the buffer
        # Woodbury on the structure's part: S = G G^T, V = W G,
        # (L + V V^T)^{-1} = P - P W M W^T P with M = G (I + G^T W^T P W G)^{-1} G^T
        ev, Q = np.linalg.eigh(0.5 * (S + S.T))
        G = Q * np.sqrt(np.maximum(ev, 0.0))
        nc = G.shape[1]
        Y = np.eye(nc)
        for j0 in range(0, nc, chunk):  # W G in column blocks: memory 8 n chunk bytes
            V = np.asarray(W @ G[:, j0 : j0 + chunk])
            PV = np.column_stack([self._p(V[:, j]) for j in range(V.shape[1])])
            Y[:, j0 : j0 + chunk] += G.T @ (Wt @ PV)
        Y = 0.5 * (Y + Y.T)  # SPD: I + V^T P V with P SPD
        self.M = np.ascontiguousarray(G @ np.linalg.solve(Y, G.T))

    def _p(self, r: np.ndarray) -> np.ndarray:
        """``P r``: the layer's periodic inverse on the candidates (float32 inside)."""
        if self._scalar is not None:
            return self._scalar * r
        b = self._buf
        b.reshape(-1)[self._idx] = r  # the rest of the buffer stays zero
        s = sfft.irfft2(sfft.rfft2(b) * self._inv, s=self.shape)
        return s.reshape(-1)[self._idx].astype(float)

    def __call__(self, r: np.ndarray) -> np.ndarray:
        """The preconditioned residual (N) of the gaps ``r`` (m) on the candidates."""
        s = self._p(r)
        return s - self._p(self.W @ (self.M @ (self.Wt @ s)))
