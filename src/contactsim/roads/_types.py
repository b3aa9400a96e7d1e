"""The bottom of ``contactsim.roads``: its exceptions and the structural type of a road.

Every other module of the package may import this one; it imports none of them. The
analysis and writer modules (MPD, spectra, summary, files) work on any object with the
attributes of :class:`RoadLike` (a :class:`contactsim.roads.Road` has them all), so the
``Road`` class can use them for :meth:`~contactsim.roads.Road.info` and
:meth:`~contactsim.roads.Road.save` without an import cycle.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Protocol

import numpy as np

__all__ = ["RoadError", "RoadWarning", "RoadLike"]


class RoadError(ValueError):
    """Bad road data or a bad request of a road; the message says what and how to fix it."""


class RoadWarning(UserWarning):
    """Something was done to a road that the user should know about (resampled, repeated)."""


class RoadLike(Protocol):
    """What the analysis and writers read of a road (:class:`contactsim.roads.Road`).

    Attributes
    ----------
    z : numpy.ndarray
        Heights, m: (nx,) profile or (ny, nx) map (empty for an analytic road).
    spacing, x0 : float
        Longitudinal sample spacing and road coordinate of the first sample, m.
    y : numpy.ndarray or None
        Lateral positions of a map's rows, m.
    name, provenance : str
        Label and data source.
    periodic, is_analytic, is_2d : bool
        Periodic profile; closed-form road without samples; 2D map.
    raw : tuple of numpy.ndarray or None
        ``(x, z)`` as measured (m, NaN at drop-outs).
    meta : dict
        Extra metadata (an analytic road also has ``params``, its defining values, SI).
    datum_m : float
        Height of the road's ``z = 0`` in the frame of its source data, m (0 if kept).
    nx : int
        Number of longitudinal samples.
    x : numpy.ndarray
        Road coordinates of the samples, m.
    length : float
        Longitudinal extent (the period if periodic), m.
    xi_range : tuple of float
        Extent in which heights answer, m.
    y_range : tuple of float or None
        Lateral extent of a map, m.
    """

    z: np.ndarray
    spacing: float
    x0: float
    y: np.ndarray | None
    name: str
    provenance: str
    periodic: bool
    raw: tuple[np.ndarray, np.ndarray] | None
    meta: dict
    datum_m: float
    is_analytic: bool

    @property
    def is_2d(self) -> bool: ...

    @property
    def nx(self) -> int: ...

    @property
    def x(self) -> np.ndarray: ...

    @property
    def length(self) -> float: ...

    @property
    def xi_range(self) -> tuple[float, float]: ...

    @property
    def y_range(self) -> tuple[float, float] | None: ...

    def profile(self, y: float | None = None) -> np.ndarray: ...

    def save(self, path: str | Path) -> Path: ...

    def height(self, xi: Any, y: Any = None) -> np.ndarray: ...
