"""What a one-page road figure shows, computed here and drawn by :mod:`contactsim.viz`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._mpd import road_mpd
from ._road import Road
from ._spectra import road_texture_spectrum
from ._types import RoadError

__all__ = ["RoadFigureData", "road_figure_data"]


@dataclass(frozen=True)
class RoadFigureData:
    """The arrays of a road figure (drawn by :func:`contactsim.viz.plot_road`).

    Attributes
    ----------
    name : str
        The road's name.
    x_mm : (n,) array
        Longitudinal coordinate from the road's start, mm (at most the first metre).
    z_mm : (n,) or (ny, n) array
        Heights, mm (a 2D map is ``(ny, n)``).
    y_mm : (ny,) array or None
        Lateral coordinates of a 2D map, mm.
    mode : str
        ISO 13473-1 evaluation (``spot`` or ``continuous``).
    segment_start_mm, msd_mm : (ns,) arrays or None
        Start and mean segment depth of every 100 mm segment, mm.
    segment_valid : (ns,) bool array or None
        Whether each segment passed the validity checks.
    mpd_mm : float or None
        Mean profile depth, mm.
    mpd_error : str or None
        Why the MPD could not be computed (then the segment arrays are None).
    wavelength_mm, level_db : (nb,) arrays or None
        1/3-octave texture spectrum: band centre wavelengths (mm), levels (dB re 1 um).
    spectrum_error : str or None
        Why the spectrum could not be computed.
    """

    name: str
    x_mm: np.ndarray
    z_mm: np.ndarray
    y_mm: np.ndarray | None
    mode: str
    segment_start_mm: np.ndarray | None
    msd_mm: np.ndarray | None
    segment_valid: np.ndarray | None
    mpd_mm: float | None
    mpd_error: str | None
    wavelength_mm: np.ndarray | None
    level_db: np.ndarray | None
    spectrum_error: str | None


def road_figure_data(
    road: Road, *, spike_alpha: float | None = 3.0, mode: str = "spot"
) -> RoadFigureData:
    """Profile (first metre), segment depths (ISO 13473-1) and texture spectrum of ``road``.

    Parameters
    ----------
    road : Road
        A sampled road; an analytic road is sampled over 1 m at 0.5 mm.
    spike_alpha, mode
        MPD options, see :func:`contactsim.roads.mpd`.
    """
    if road.is_analytic:
        x = np.arange(0, 1.0 + 1e-12, 0.5e-3)
        road = Road(road.height(x), 0.5e-3, name=road.name, provenance=road.provenance)
    x = road.x - road.x0
    n = min(road.nx, int(round(1.0 / road.spacing)) + 1)
    z = road.z[:, :n] if road.is_2d else road.z[:n]
    seg = {"segment_start_mm": None, "msd_mm": None, "segment_valid": None, "mpd_mm": None}
    mpd_error = None
    try:
        r = road_mpd(road, spike_alpha=spike_alpha, mode=mode)
        seg = {
            "segment_start_mm": np.asarray(r.segment_start) * 1e3,
            "msd_mm": np.asarray(r.msd) * 1e3,
            "segment_valid": np.asarray(r.valid, bool),
            "mpd_mm": float(r.mpd) * 1e3,
        }
    except RoadError as exc:
        mpd_error = str(exc)
    wl = lv = None
    spectrum_error = None
    try:
        ts = road_texture_spectrum(road)
        wl, lv = np.asarray(ts.wavelength_mm), np.asarray(ts.level_db)
    except RoadError as exc:
        spectrum_error = str(exc)
    return RoadFigureData(
        name=road.name,
        x_mm=x[:n] * 1e3,
        z_mm=np.asarray(z) * 1e3,
        y_mm=np.asarray(road.y) * 1e3 if road.is_2d else None,
        mode=mode,
        mpd_error=mpd_error,
        wavelength_mm=wl,
        level_db=lv,
        spectrum_error=spectrum_error,
        **seg,
    )
