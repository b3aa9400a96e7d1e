"""Road heights on a grid: the strip a viewer draws under the contact patch."""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["sample_strip"]


def _height_fn(road: Any):
    """A vectorised ``h(xi, y) -> z`` (m) from a spec, a Road, a callable or an object with
    a height method."""
    if isinstance(road, str):
        from ._spec import road_from_spec

        road = road_from_spec(road)
    for name in ("height", "heights", "height_at", "__call__"):
        fn = getattr(road, name, None)
        if callable(fn):
            return road, fn
    raise TypeError(
        f"road ({type(road).__name__}) is neither a road spec, callable as h(xi, y) -> z in "
        "metres, nor has a .height(xi, y) method"
    )


def _clip(v: np.ndarray, rng) -> np.ndarray:
    """Clip to a (lo, hi) range whose ends may be None or infinite; None range: unchanged."""
    if rng is None:
        return v
    lo, hi = rng
    lo = -np.inf if lo is None else float(lo)
    hi = np.inf if hi is None else float(hi)
    return np.clip(v, lo, hi)


def sample_strip(road: Any, x: Any, y: Any) -> np.ndarray:
    """Road heights on the grid ``x`` by ``y``.

    Parameters
    ----------
    road : Road, str, or callable
        A :class:`~contactsim.roads.Road` (or anything with ``height(xi, y)``), a spec for
        :func:`~contactsim.roads.road_from_spec`, or a callable ``h(xi, y) -> z`` (m).
    x : (nx,) array_like
        Road coordinates ``xi``, m.
    y : (ny,) array_like
        Lateral positions, m.

    Returns
    -------
    (nx, ny) ndarray
        Heights, m, positive up. Points outside the road's ``xi_range`` / ``y_range``
        (when it has them) take the height at the nearest edge, so a strip may reach past
        a finite road's data.

    Raises
    ------
    ValueError
        If the road returns NaN/Inf heights.
    """
    road, fn = _height_fn(road)
    xv = np.asarray(x, dtype=float).reshape(-1)
    yv = np.asarray(y, dtype=float).reshape(-1)
    gx, gy = np.meshgrid(xv, yv, indexing="ij")
    gx = _clip(gx, getattr(road, "xi_range", None))
    gy = _clip(gy, getattr(road, "y_range", None))
    h = np.asarray(fn(gx.ravel(), gy.ravel()), dtype=float)
    h = np.broadcast_to(h, (gx.size,)).reshape(gx.shape)
    if not np.all(np.isfinite(h)):
        raise ValueError(
            f"road {getattr(road, 'name', type(road).__name__)!r} returned "
            f"{int(np.sum(~np.isfinite(h)))} NaN/Inf heights on the strip"
        )
    return np.array(h)
