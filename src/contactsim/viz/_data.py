"""Data the viewer receives instead of computing it: Campbell data and road-strip heights,
and the layout of the road strip under the patch (pure geometry on the result's nodes)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["CampbellData", "RoadStrip", "strip_layout"]


@dataclass(frozen=True)
class CampbellData:
    """Lowest Eulerian eigenfrequencies vs travel speed, for the ``/campbell/*`` panel.

    Attributes
    ----------
    speeds_kmh : (ns,) array
        Travel speeds, km/h.
    frequencies_hz : (ns, m) array
        Eigenfrequencies, Hz, ascending per row; NaN pads missing modes.
    notes : tuple of str
        Remarks shown in ``/info`` and ``LogStats.notes`` (e.g. speeds skipped as unstable).
    title : str
        Title of the diagram (e.g. the tyre's name).
    seconds : float
        Wall time the caller spent computing the data, s (reported as
        ``LogStats.campbell_seconds``).
    """

    speeds_kmh: np.ndarray
    frequencies_hz: np.ndarray
    notes: tuple[str, ...] = ()
    title: str = ""
    seconds: float = 0.0

    def __post_init__(self) -> None:
        sp = np.asarray(self.speeds_kmh, dtype=float).reshape(-1)
        fr = np.asarray(self.frequencies_hz, dtype=float)
        if fr.ndim == 1 and sp.size == 1:
            fr = fr[None, :]
        if fr.ndim != 2 or fr.shape[0] != sp.size:
            raise ValueError(
                f"CampbellData.frequencies_hz must be (n_speeds, n_modes) = ({sp.size}, m), "
                f"got shape {fr.shape}"
            )
        if not np.all(np.isfinite(sp)):
            raise ValueError("CampbellData.speeds_kmh must be finite (km/h)")
        object.__setattr__(self, "speeds_kmh", sp)
        object.__setattr__(self, "frequencies_hz", fr)
        object.__setattr__(self, "notes", tuple(str(n) for n in self.notes))

    @classmethod
    def coerce(cls, data: Any) -> CampbellData:
        """A CampbellData from itself, a mapping with ``speeds_kmh`` and ``frequencies_hz``
        (and optionally ``notes``, ``title``; e.g. ``contactsim.rolling.campbell``'s dict)
        or a ``(speeds_kmh, frequencies_hz[, notes])`` tuple."""
        if isinstance(data, cls):
            return data
        if isinstance(data, Mapping):
            missing = {"speeds_kmh", "frequencies_hz"} - set(data)
            if missing:
                raise ValueError(f"campbell data has no {sorted(missing)}")
            return cls(
                data["speeds_kmh"],
                data["frequencies_hz"],
                tuple(data.get("notes", ()) or ()),
                str(data.get("title", "") or ""),
            )
        if isinstance(data, tuple | list) and len(data) in (2, 3):
            return cls(data[0], data[1], tuple(data[2]) if len(data) == 3 else ())
        raise TypeError(
            "campbell= must be a contactsim.viz.CampbellData, a dict with speeds_kmh (km/h) "
            f"and frequencies_hz (Hz), or a (speeds, frequencies) tuple; got {type(data).__name__}"
        )


@dataclass(frozen=True)
class RoadStrip:
    """Road heights on a grid in road coordinates, for ``/road/strip``.

    The viewer shows, at each logged frame, the columns of this grid that lie under the
    patch: vehicle-frame ``x = xi - V t - xi0`` with ``V`` and ``xi0`` from the result's
    ``params`` (``speed_kmh``, ``xi0``). The caller samples the road (e.g.
    ``contactsim.roads.sample_strip``) over the whole distance travelled.

    Attributes
    ----------
    x : (nx,) array
        Road coordinate ``xi`` of the columns, m, strictly increasing (nx >= 2).
    y : (ny,) array
        Lateral positions of the rows, m, strictly increasing (ny >= 2).
    z : (nx, ny) array
        Road heights, m, positive up, relative to the road plane ``params["road_z"]``.
    name : str
        The road's name (shown in ``/info``).
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    name: str = ""

    def __post_init__(self) -> None:
        x = np.asarray(self.x, dtype=float).reshape(-1)
        y = np.asarray(self.y, dtype=float).reshape(-1)
        z = np.asarray(self.z, dtype=float)
        for k, v in (("x", x), ("y", y)):
            if v.size < 2 or not np.all(np.isfinite(v)) or not np.all(np.diff(v) > 0):
                raise ValueError(
                    f"RoadStrip.{k} must hold >= 2 finite, strictly increasing positions (m)"
                )
        if z.shape != (x.size, y.size):
            raise ValueError(
                f"RoadStrip.z must be (len(x), len(y)) = ({x.size}, {y.size}), got {z.shape}"
            )
        if not np.all(np.isfinite(z)):
            raise ValueError("RoadStrip.z holds NaN/Inf heights")
        object.__setattr__(self, "x", x)
        object.__setattr__(self, "y", y)
        object.__setattr__(self, "z", z)


def strip_layout(node_xy: np.ndarray, nx_max: int = 160, ny_max: int = 24) -> dict:
    """Where the road strip is drawn: the patch's bounding box plus a margin.

    Parameters
    ----------
    node_xy : (nc, 2) array
        Contact-node positions in the vehicle frame, m.
    nx_max, ny_max : int
        Caps on the number of strip columns and rows.

    Returns
    -------
    dict
        ``x`` (nx,) and ``y`` (ny,): evenly spaced vehicle-frame positions, m. The strip
        reaches half the patch length (at least 10 mm) ahead and behind, 15 % of its width
        to the sides; its column spacing follows the node spacing along x.
    """
    xy = np.asarray(node_xy, dtype=float)
    if xy.ndim != 2 or xy.shape[0] == 0:
        return {"x": np.array([-0.01, 0.01]), "y": np.array([-0.01, 0.01])}
    x, y = xy[:, 0], xy[:, 1]
    lx = max(float(np.ptp(x)), 0.02)
    ly = max(float(np.ptp(y)), 0.02)
    ux = np.unique(np.round(x, 6))
    dx = float(np.median(np.diff(ux))) if ux.size > 1 else lx / 20
    x0, x1 = float(x.min()) - 0.5 * lx, float(x.max()) + 0.5 * lx
    y0, y1 = float(y.min()) - 0.15 * ly, float(y.max()) + 0.15 * ly
    nx = int(min(nx_max, max(8, math.ceil((x1 - x0) / max(dx, 1e-6)) + 1)))
    uy = np.unique(np.round(y, 6))
    ny = int(min(ny_max, max(2, uy.size + 2)))
    return {"x": np.linspace(x0, x1, nx), "y": np.linspace(y0, y1, ny)}
