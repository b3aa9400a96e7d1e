"""One summary of a road for ``Road.info()`` and ``contactsim road info``."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ._mpd import road_mpd
from ._spectra import iso8608_fit, road_texture_spectrum
from ._types import RoadError, RoadLike

__all__ = ["road_summary", "SUMMARY_STAGES"]


def _r(v: float, nd: int = 6):
    return None if v is None or not math.isfinite(v) else round(float(v), nd)


#: The stages :func:`road_summary` reports to its ``progress`` callback, in order.
SUMMARY_STAGES = ("MPD", "texture spectrum", "ISO 8608")


def road_summary(
    road: RoadLike,
    *,
    spike_alpha: float | None = 3.0,
    mode: str = "spot",
    progress: Callable[[str, int, int], None] | None = None,
) -> dict:
    """Geometry and analysis of ``road`` as a JSON-ready dict (lengths in m or mm as named).

    Sampled roads get the ISO 13473-1 MPD (``spike_alpha``, ``mode``); analytic roads only
    their parameters. Every stage is linear (or n log n) in the number of samples: about
    1.5 s, 1 s and 1 s for MPD, texture spectrum and ISO 8608 on a 1.5 km profile at
    0.5 mm (3 million samples). ``progress(stage, done, total)``, if given, is called
    before each stage of :data:`SUMMARY_STAGES` and once at the end (``stage=""``,
    ``done == total``). ``datum_mm`` (the mean height a reader removed, mm) is present when
    the road's :attr:`~contactsim.roads.Road.datum_m` is not 0.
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
    datum = float(getattr(road, "datum_m", 0.0))
    if datum:
        out["datum_mm"] = _r(datum * 1e3)
    if road.is_analytic:
        out["params"] = getattr(road, "params", {})
        return out
    total = len(SUMMARY_STAGES)

    def tick(i: int) -> None:
        if progress is not None:
            progress(SUMMARY_STAGES[i] if i < total else "", i, total)

    out["rms_mm"] = _r(float(np.std(road.z)) * 1e3)
    out.update(
        {"mpd_mm": None, "n_valid_segments": 0, "texture_bands_mm": [], "texture_level_db": []}
    )
    tick(0)
    try:
        out.update(road_mpd(road, spike_alpha=spike_alpha, mode=mode).as_dict())
    except RoadError as exc:
        out["mpd_note"] = str(exc)
    tick(1)
    try:
        out.update(road_texture_spectrum(road).as_dict())
    except RoadError as exc:
        out["texture_note"] = str(exc)
    tick(2)
    fit = iso8608_fit(road.profile(), road.spacing)
    out["iso8608_class"] = None if fit is None else fit["iso8608_class"]
    out["iso8608_gd_n0_m3"] = None if fit is None else float(f"{fit['gd_n0_m3']:.6g}")
    out["iso8608_n_range"] = None if fit is None else [_r(v, 4) for v in fit["n_range"]]
    tick(total)
    return out
