"""Tread layer on a regular contact grid as an FFT convolution (matrix-free).

On a regular grid of spacing ``dx`` x ``dy`` the influence coefficients of the elastic
half-space (:func:`contactsim.contact._tread.halfspace_compliance`) and of the
Steinbrenner layer (:func:`~contactsim.contact._tread.layer_compliance`) depend only on
the offset between two cells, so ``u = C p`` is a 2-D discrete convolution. It is done by
FFT on the grid zero-padded to at least ``(2 nx - 1) x (2 ny - 1)`` (about 2x): the kernel
is sampled at every offset ``-(n-1) .. (n-1)`` of the grid, so the circular convolution of
the padded arrays equals the linear one on the ``nx x ny`` block exactly (no wrap-around).
Cost ``O(N log N)`` per product and ``O(N)`` memory instead of the ``N^2`` dense matrix.
"""

from __future__ import annotations

import numpy as np
import scipy.fft as sfft

from ._tread import _check_elastic, rectangle_displacement

__all__ = ["FFTLayer"]


class FFTLayer:
    """Influence operator of a tread layer (or half-space) on a regular grid, m/N.

    Parameters
    ----------
    nx, ny : int
        Grid points along x and y (the grid arrays are ``(nx, ny)``, x first).
    dx, dy : float
        Grid spacing, m; each point carries the force of its ``dx x dy`` cell as a
        uniform pressure.
    E : float
        Young's modulus of the tread rubber, Pa.
    nu : float
        Poisson's ratio (0 <= nu <= 0.5).
    thickness : float or None
        Layer thickness on a rigid base, m (Steinbrenner, as ``layer_compliance``);
        None: the elastic half-space (as ``halfspace_compliance``).
    workers : int
        Threads of ``scipy.fft`` (default 1).
    """

    def __init__(
        self,
        nx: int,
        ny: int,
        dx: float,
        dy: float,
        E: float,
        nu: float = 0.5,
        thickness: float | None = None,
        workers: int = 1,
    ) -> None:
        _check_elastic(E, nu)
        if thickness is not None and not (np.isfinite(thickness) and thickness > 0):
            raise ValueError(f"layer thickness must be finite and > 0 (m), got {thickness}")
        if nx < 1 or ny < 1:
            raise ValueError(f"grid must have nx, ny >= 1, got {nx}, {ny}")
        if not (dx > 0 and dy > 0):
            raise ValueError(f"grid spacing must be > 0 (m), got {dx}, {dy}")
        self.nx, self.ny = int(nx), int(ny)
        self.dx, self.dy = float(dx), float(dy)
        self.workers = int(workers)
        # any padded size >= 2 n - 1 keeps the offsets -(n-1)..(n-1) apart; take FFT-fast ones
        self.shape_padded = (
            sfft.next_fast_len(2 * self.nx - 1, real=True),
            sfft.next_fast_len(2 * self.ny - 1, real=True),
        )
        ox = np.arange(-(self.nx - 1), self.nx) * self.dx
        oy = np.arange(-(self.ny - 1), self.ny) * self.dy
        X, Y = np.meshgrid(ox, oy, indexing="ij")
        a, b = 0.5 * self.dx, 0.5 * self.dy
        k = rectangle_displacement(X, Y, a, b, E, nu, 0.0)
        if thickness is not None:
            k = k - rectangle_displacement(X, Y, a, b, E, nu, float(thickness))
        k /= self.dx * self.dy  # per newton on the cell
        #: (2nx-1, 2ny-1) kernel at the offsets, m/N (centre = self-influence)
        self.kernel = k
        # circulant embedding: offset (i, j) at index (i mod 2nx, j mod 2ny)
        kp = np.zeros(self.shape_padded)
        ix = np.arange(-(self.nx - 1), self.nx) % self.shape_padded[0]
        iy = np.arange(-(self.ny - 1), self.ny) % self.shape_padded[1]
        kp[np.ix_(ix, iy)] = k
        self._khat = sfft.rfft2(kp, workers=self.workers)
        # the kernel is even in x and in y, so its transform is real (to round-off)
        self._khat_re = np.ascontiguousarray(self._khat.real)
        # work arrays of apply_masked per precision: (real, complex, symbol); the padded
        # columns of the real one stay zero
        self._work = {
            single: (
                np.zeros((self.nx, self.shape_padded[1]), np.float32 if single else float),
                np.zeros(self._khat.shape, np.complex64 if single else complex),
                self._khat_re.astype(np.float32 if single else float),
            )
            for single in (False, True)
        }
        self._last_mask = None

    @property
    def diagonal(self) -> float:
        """Self-influence of a cell, m/N (the same at every grid point)."""
        return float(self.kernel[self.nx - 1, self.ny - 1])

    def _convolve(self, rb: np.ndarray, cb: np.ndarray, kh: np.ndarray) -> np.ndarray:
        """The layer's displacements (nx, Py) of the forces in ``rb`` (nx, Py; columns
        ``ny:`` zero), ``cb`` a complex work array of the padded spectrum's shape.

        rfft2 / irfft2 of the zero-padded field, pruned: the padded rows are zero on the
        way in and not wanted on the way out, so the row transforms run over the nx data
        rows only (the same sums as the full transforms; 0.74 against 1.35 ms at 1 mm,
        119 x 138 padded to 240 x 288)."""
        Py, nx, w = self.shape_padded[1], self.nx, self.workers
        cb[:nx] = sfft.rfft(rb, axis=1, workers=w)
        cb[nx:] = 0.0
        A = sfft.fft(cb, axis=0, workers=w, overwrite_x=True)
        A *= kh
        b = sfft.ifft(A, axis=0, workers=w, overwrite_x=True)[:nx]
        return sfft.irfft(b, n=Py, axis=1, workers=w)

    def apply(self, p: np.ndarray) -> np.ndarray:
        """Displacements ``C p`` (m) on the grid of the forces ``p`` (N), both (nx, ny)."""
        rb = np.zeros((self.nx, self.shape_padded[1]))
        rb[:, : self.ny] = p
        cb = np.empty(self._khat.shape, complex)
        return self._convolve(rb, cb, self._khat)[:, : self.ny]

    def apply_masked(self, v: np.ndarray, mask: np.ndarray, single: bool = False) -> np.ndarray:
        """``(C p)[mask]`` (m) for the forces ``v`` (N) on the cells ``mask`` of the
        (nx, ny) grid (zero elsewhere): :meth:`apply` on the layer's own work arrays, with
        flat indices for the scatter and the gather; the same sums.

        ``single=True`` transforms in single precision (relative error about 1e-7 of the
        largest displacement; returned as float64), for products whose error the caller
        corrects (the CG's search directions, :mod:`._fine_lcp`).

        Not re-entrant: the layer's work arrays are shared between calls.
        """
        if mask is not self._last_mask:  # another cell set: clear the old one's values
            for rb, _, _ in self._work.values():
                rb[:] = 0.0
            self._last_mask = mask
            i, j = np.nonzero(mask)  # flat indices: 2.5x faster than the boolean mask
            self._idx = i * self.shape_padded[1] + j
        rb, cb, kh = self._work[bool(single)]
        rb.reshape(-1)[self._idx] = v  # the rest (other cells, padded columns) stays 0
        out = self._convolve(rb, cb, kh).reshape(-1)[self._idx]
        return out.astype(float) if single else out

    def dense(self) -> np.ndarray:
        """The dense (nx ny, nx ny) influence matrix in C order of the (nx, ny) grid, m/N
        (for tests and small grids)."""
        i = np.arange(self.nx)
        j = np.arange(self.ny)
        I, J = np.meshgrid(i, j, indexing="ij")
        I, J = I.ravel(), J.ravel()
        di = I[:, None] - I[None, :] + self.nx - 1
        dj = J[:, None] - J[None, :] + self.ny - 1
        return self.kernel[di, dj]
