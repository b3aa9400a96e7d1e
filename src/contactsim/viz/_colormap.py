"""A dependency-free sequential colour map (viridis anchors) for the viewer.

Logging must not import matplotlib, so the colours of points, meshes and the road strip
come from this table, linearly interpolated in RGB.
"""

from __future__ import annotations

import numpy as np

__all__ = ["colormap", "GREY"]

# viridis sampled at 0, 1/8, ..., 1 (matplotlib's table, rounded to 8 bit)
_VIRIDIS = np.array(
    [
        [68, 1, 84],
        [71, 44, 122],
        [59, 81, 139],
        [44, 113, 142],
        [33, 144, 141],
        [39, 173, 129],
        [92, 200, 99],
        [170, 220, 50],
        [253, 231, 37],
    ],
    dtype=float,
)

#: Colour of entities without a value (nodes out of contact, tread off the patch).
GREY = np.array([170, 170, 170], dtype=np.uint8)


def colormap(values, vmin: float, vmax: float) -> np.ndarray:
    """Map values to 8-bit RGB colours with a viridis-like scale.

    Parameters
    ----------
    values : array_like
        Any shape; NaN maps to :data:`GREY`.
    vmin, vmax : float
        Values at the two ends of the scale (same unit as ``values``); values outside are
        clipped. ``vmax <= vmin`` maps everything to the low end.

    Returns
    -------
    ndarray of uint8, shape ``values.shape + (3,)``
    """
    v = np.asarray(values, dtype=float)
    span = vmax - vmin
    u = np.zeros_like(v) if not span > 0 else np.clip((v - vmin) / span, 0.0, 1.0)
    u = np.nan_to_num(u, nan=0.0)
    x = np.linspace(0.0, 1.0, len(_VIRIDIS))
    rgb = np.stack([np.interp(u, x, _VIRIDIS[:, c]) for c in range(3)], axis=-1)
    out = np.rint(rgb).astype(np.uint8)
    out[np.isnan(v)] = GREY
    return out
