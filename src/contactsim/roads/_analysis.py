"""One summary of a road for ``Road.info()`` and ``contactsim road info``."""

from __future__ import annotations

import math

import numpy as np

from ._mpd import road_mpd
from ._spectra import iso8608_fit, road_texture_spectrum
from ._types import RoadError, RoadLike

__all__ = ["road_summary"]


def _r(v: float, nd: int = 6):
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


def road_summary(road: RoadLike, *, spike_alpha: float | None = 3.0, mode: str = "spot") -> dict:
    """Geometry and analysis of ``road`` as a JSON-ready dict (lengths in m or mm as named).

    Sampled roads get the ISO 13473-1 MPD (``spike_alpha``, ``mode``); analytic roads only
    their parameters.
    """
    out: dict = {
        "name": road.name,
        "provenance": road.provenance,
        "kind": "analytic" if road.is_analytic else ("map" if road.is_2d else "profile"),
        "is_2d": road.is_2d,
        "periodic": road.periodic,
        "length_m": _r(road.length) if math.isfinite(road.length) else None,
        "spacing_mm": _r(road.spacing * 1e3),
        "xi_range_m": [None if not math.isfinite(v) else _r(v) for v in road.xi_range],
        "y_range_m": None if road.y_range is None else [_r(v) for v in road.y_range],
    }
    if road.is_analytic:
        out["params"] = getattr(road, "params", {})
        return out
    out["rms_mm"] = _r(float(np.std(road.z)) * 1e3)
    out.update(
        {"mpd_mm": None, "n_valid_segments": 0, "texture_bands_mm": [], "texture_level_db": []}
    )
    try:
        out.update(road_mpd(road, spike_alpha=spike_alpha, mode=mode).as_dict())
    except RoadError as exc:
        out["mpd_note"] = str(exc)
    try:
        out.update(road_texture_spectrum(road).as_dict())
    except RoadError as exc:
        out["texture_note"] = str(exc)
    fit = iso8608_fit(road.profile(), road.spacing)
    out["iso8608_class"] = None if fit is None else fit["iso8608_class"]
    out["iso8608_gd_n0_m3"] = None if fit is None else float(f"{fit['gd_n0_m3']:.6g}")
    out["iso8608_n_range"] = None if fit is None else [_r(v, 4) for v in fit["n_range"]]
    return out
