"""Eigenfrequencies versus speed (Campbell data)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..basis import ModalBasis
from ._model import RollingModel
from ._tyre import RollingTyre, UnstablePoleError

__all__ = ["campbell"]


def campbell(
    model: RollingModel | ModalBasis,
    speeds_kmh: ArrayLike,
    *,
    n_freq: int | None = None,
    rolling_radius: float | None = None,
    progress: bool = False,
    skip_unstable: bool = False,
    method: str = "eigvals",
    cache: bool = True,
    **tyre_kwargs,
) -> dict:
    """Eulerian eigenfrequencies over a speed range.

    Parameters
    ----------
    model : RollingModel or ModalBasis
    speeds_kmh : array_like
        Speeds, km/h.
    n_freq : int, optional
        Keep the lowest ``n_freq`` frequencies at each speed (default: all).
    rolling_radius : float, optional
        m; default the model's.
    progress : bool
        Show a tqdm bar on stderr.
    skip_unstable : bool
        Leave out speeds whose tyre raises ``UnstablePoleError`` (listed in
        ``skipped_kmh`` and ``notes``) instead of raising.
    method : {"eigvals", "tyre"}
        ``"eigvals"`` (default): the poles alone (``scipy.linalg.eigvals``, no
        eigenvectors; ``RollingTyre(eigenvectors=False)``), through the eigen cache;
        ``"tyre"``: the full eigensolution per speed (eigenvectors too, not cached).
        Both give the same poles to rounding.
    cache : bool
        Read and write the on-disk eigen cache (method ``"eigvals"``).
    **tyre_kwargs
        alpha (1/s), beta (s), zeta, damping_form, ... as for :class:`RollingTyre`.

    Returns
    -------
    dict
        ``speeds_kmh`` (ns,), ``spin`` (ns,) rad/s, ``frequencies_hz`` (ns, n_freq) ascending
        at each speed (NaN-padded), ``max_re_pole`` (ns,) 1/s, of the speeds kept;
        ``skipped_kmh`` (list of float) and ``notes`` (list of str, one per skipped speed),
        ``cache_hits`` (int, method ``"eigvals"``).
    """
    if method not in ("eigvals", "tyre"):
        raise ValueError(f"method must be 'eigvals' or 'tyre', got {method!r}")
    if isinstance(model, ModalBasis):
        model = RollingModel.from_basis(model)
    v = np.atleast_1d(np.asarray(speeds_kmh, dtype=float))
    rows, spins, maxre, kept, skipped, notes = [], [], [], [], [], []
    it = v
    if progress:
        from tqdm import tqdm

        it = tqdm(v, desc="campbell", unit="speed")
    hits = 0
    for kmh in it:
        try:
            t = RollingTyre.from_speed(
                model,
                kmh,
                rolling_radius,
                eigenvectors=method == "tyre",
                cache=cache,
                **tyre_kwargs,
            )
            poles, spin = t.poles, t.spin
            hits += t.eigen_source == "cache"
        except UnstablePoleError as exc:
            if not skip_unstable:
                raise
            skipped.append(float(kmh))
            notes.append(f"{kmh:g} km/h skipped: {exc}")
            continue
        kept.append(float(kmh))
        f = np.sort(np.abs(poles.imag[poles.imag > 0]) / (2 * np.pi))
        rows.append(f if n_freq is None else f[:n_freq])
        spins.append(spin)
        maxre.append(float(np.max(poles.real)))
    width = max((len(r) for r in rows), default=n_freq or 0)
    F = np.full((len(rows), width), np.nan)
    for k, r in enumerate(rows):
        F[k, : len(r)] = r
    return {
        "speeds_kmh": np.array(kept),
        "spin": np.array(spins),
        "frequencies_hz": F,
        "max_re_pole": np.array(maxre),
        "skipped_kmh": skipped,
        "notes": notes,
        "cache_hits": hits,
    }
