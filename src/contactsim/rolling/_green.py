"""Closed-form Green's functions (Eq. 25-28) evaluated on demand, and the inverse-FFT route
from the receptance (Eq. 12) used as a cross-check."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["GreenFunction", "green_via_ifft"]


class GreenFunction:
    """g(t) = 2 Re(L diag(exp(s t)) R) for a set of response and excitation DOFs.

    Parameters
    ----------
    poles : (m,) complex ndarray
        Kept poles, 1/s.
    L, R : complex ndarrays (n_r, m) and (m, n_e)
        Modal factors from :meth:`RollingTyre.modal_factors`.
    chunk_elements : int
        Bound on ``n_times_chunk * n_r * m`` complex temporaries (memory stays bounded for
        long time vectors and large DOF sets).
    """

    def __init__(
        self,
        poles: ArrayLike,
        L: ArrayLike,
        R: ArrayLike,
        *,
        response: Sequence[tuple[int, str]] | None = None,
        excitation: Sequence[tuple[int, str]] | None = None,
        chunk_elements: int = 4_000_000,
    ) -> None:
        self.poles = np.asarray(poles)
        self.L = np.asarray(L)
        self.R = np.asarray(R)
        self.response = response
        self.excitation = excitation
        self.chunk_elements = int(chunk_elements)

    @property
    def shape(self) -> tuple[int, int]:
        """(n_response, n_excitation)."""
        return self.L.shape[0], self.R.shape[1]

    def __call__(self, t: ArrayLike) -> np.ndarray:
        """Evaluate at times ``t`` (s, >= 0). Returns (nt, n_r, n_e), m/(N s)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.ndim != 1:
            raise ValueError(f"t must be a 1-D array of times (s), got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise ValueError("t contains NaN/Inf")
        if np.any(t < 0):
            raise ValueError("Green's functions are causal: times must be >= 0 s")
        nr, m = self.L.shape
        ne = self.R.shape[1]
        out = np.empty((t.size, nr, ne))
        step = max(1, self.chunk_elements // max(1, nr * m))
        for a in range(0, t.size, step):
            tt = t[a : a + step]
            e = np.exp(np.multiply.outer(tt, self.poles))  # (nt, m)
            out[a : a + step] = 2.0 * np.real(np.matmul(self.L[None, :, :] * e[:, None, :], self.R))
        return out

    def derivative(self, t: ArrayLike) -> np.ndarray:
        """dg/dt at times ``t`` (s): m/(N s^2)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        e = np.exp(np.multiply.outer(t, self.poles)) * self.poles[None, :]
        return 2.0 * np.real(np.matmul(self.L[None] * e[:, None, :], self.R))


def green_via_ifft(
    tyre: RollingTyre,  # noqa: F821
    response: Sequence[tuple[int, str]],
    excitation: Sequence[tuple[int, str]],
    dt: float,
    n: int,
    *,
    tail_correction: bool = True,
    decay: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Green's functions by inverse FFT of the receptance on the grid ``k / (n dt)`` Hz.

    The receptance decays like ``g'(0+) / (i w)^2``: truncating it at the Nyquist frequency
    leaves an O(dt) error at every time (g has a kink at t = 0). With ``tail_correction``
    the known start of g, ``g'(0+)`` and ``g''(0+)``, is carried by an analytic reference
    r(t) = (d1 t + c t^2 / 2) exp(-a t) whose transform is subtracted before the IFFT and
    added back in the time domain; the remainder decays like 1/w^4 and the error drops to
    O(dt^3). The window ``n dt`` must be long enough for g to decay (periodic wrap-around).

    Parameters
    ----------
    tyre : RollingTyre
    response, excitation : list of (node_id, direction)
    dt : float
        Sample interval, s.
    n : int
        Number of samples (window n dt, s).
    tail_correction : bool
        Subtract the analytic start of g (default True).
    decay : float, optional
        Decay rate a of the reference, 1/s (default 200 / (n dt) bounded to [50, 0.1/dt]).

    Returns
    -------
    t : (n,) ndarray, s
    g : (n, n_r, n_e) ndarray, m/(N s)
    """
    if n < 2 or dt <= 0:
        raise ValueError("need n >= 2 samples and dt > 0")
    f = np.fft.rfftfreq(n, dt)
    H = tyre.receptance(f, response, excitation)
    t = np.arange(n) * dt
    if not tail_correction:
        return t, np.fft.irfft(H, n=n, axis=0) / dt
    L, R = tyre.modal_factors(response, excitation)
    s = tyre.poles
    d1 = 2.0 * np.real((L * s[None, :]) @ R)
    d2 = 2.0 * np.real((L * (s**2)[None, :]) @ R)
    a = decay if decay is not None else float(np.clip(200.0 / (n * dt), 50.0, 0.1 / dt))
    c = d2 + 2.0 * a * d1
    iw = 2j * np.pi * f[:, None, None]
    Hr = d1[None] / (a + iw) ** 2 + c[None] / (a + iw) ** 3
    tt = t[:, None, None]
    r = (d1[None] * tt + 0.5 * c[None] * tt**2) * np.exp(-a * tt)
    return t, np.fft.irfft(H - Hr, n=n, axis=0) / dt + r
