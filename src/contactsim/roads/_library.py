"""The curated surfaces of the repository's ``roads/`` folder: presets and their builder.

No published 1/3-octave texture spectra are reproduced here: the synthetic surfaces use
*illustrative* spectrum shapes (a peak near the maximum aggregate size, linear in dB per
octave either side), a skewness of the right sign for the surface type, and an amplitude
calibrated to a typical MPD of CONVENTIONS section 6. Their measured MPD and spectrum are
what the package reports for the generated data (``roads/README.md``).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ._road import Road

__all__ = [
    "TEXTURE_PRESETS",
    "CURATED",
    "illustrative_levels",
    "build_captif_chipseal",
    "build_library",
    "readme_tables",
    "update_readme",
    "BAND_K",
]

#: 1/3-octave band indices of the preset spectra: centre wavelengths 251 mm .. 2 mm.
BAND_K = tuple(range(6, 28))


def illustrative_levels(
    peak_wavelength: float,
    peak_db: float = 50.0,
    rise_db_per_octave: float = 5.0,
    fall_db_per_octave: float = 4.0,
    k: Any = BAND_K,
) -> tuple[np.ndarray, np.ndarray]:
    """An illustrative texture spectrum: ``(k, levels_db)``.

    Levels fall by ``rise_db_per_octave`` per octave below the peak wavelength (m) and by
    ``fall_db_per_octave`` per octave above it. Not a measured or published spectrum.
    """
    k = np.asarray(k, dtype=int)
    lam = 10.0 ** (-k / 10.0)
    octs = np.log2(lam / peak_wavelength)
    lv = np.where(
        octs < 0, peak_db + rise_db_per_octave * octs, peak_db - fall_db_per_octave * octs
    )
    return k, lv


def _preset(title, peak_mm, rise, fall, skew, mpd_mm, mpd_range):
    k, lv = illustrative_levels(peak_mm * 1e-3, 50.0, rise, fall)
    return {
        "title": title,
        "k": k,
        "levels_db": lv,
        "skewness": skew,
        "mpd": mpd_mm * 1e-3,
        "mpd_range_mm": mpd_range,
        "length": 12.0,
        "spacing": 0.5e-3,
        "source": (
            f"ILLUSTRATIVE (no published spectrum reproduced): peak at {peak_mm:g} mm, "
            f"-{rise:g} dB/octave towards short and -{fall:g} dB/octave towards long "
            f"wavelengths, level set by the MPD calibration"
        ),
    }


#: Synthetic surface presets: spectrum (k, levels_db), skewness, target MPD (m), size.
TEXTURE_PRESETS: dict[str, dict[str, Any]] = {
    "iso10844": _preset(
        "ISO 10844 test track (dense asphalt 0/8, MPD 0.5 +- 0.2 mm)",
        8, 5.0, 4.0, -0.3, 0.5, "0.3-0.7",
    ),
    "dac-0-11": _preset(
        "dense asphalt concrete 0/11 (typical MPD 0.5-0.9 mm)", 11, 5.0, 4.0, -0.3, 0.7, "0.5-0.9"
    ),
    "sma-0-8": _preset(
        "stone mastic asphalt 0/8 (typical MPD 0.7-1.1 mm)", 8, 4.0, 4.5, -0.6, 0.9, "0.7-1.1"
    ),
    "sma-0-11": _preset(
        "stone mastic asphalt 0/11 (typical MPD 0.9-1.4 mm)", 11, 4.0, 4.5, -0.6, 1.15, "0.9-1.4"
    ),
    "porous-asphalt": _preset(
        "porous asphalt 0/16 (typical MPD 1.2-2.0 mm)", 16, 4.0, 5.0, -1.0, 1.6, "1.2-2.0"
    ),
    "surface-dressing": _preset(
        "surface dressing / chip seal (typical MPD 1.5-3.5 mm)", 16, 6.0, 6.0, 0.5, 2.5, "1.5-3.5"
    ),
}  # fmt: skip

#: Curated surfaces: name -> how it is built (see :func:`build_library`).
CURATED: dict[str, dict[str, Any]] = {
    "captif-chipseal": {"kind": "measured", "source": "CAPTIF SLP (captif-slp test data, MIT)"},
    **{name: {"kind": "synthesised", "preset": name, "seed": i + 1}
       for i, name in enumerate(TEXTURE_PRESETS)},
    "sma-0-11-map": {"kind": "synthesised", "preset": "sma-0-11", "seed": 101,
                     "length": 3.0, "spacing": 1e-3, "width": 0.16, "dy": 1e-3},
}  # fmt: skip

_CAPTIF_STATIONS = (
    "20211011_aylesbury_dec_station_0.dat",
    "20211011_aylesbury_dec_station_1.dat",
    "20211011_aylesbury_dec_station_10.dat",
)


def build_captif_chipseal(folder: str | Path, blend: float = 5e-3) -> Road:
    """The measured CAPTIF chipseal as one periodic profile.

    Stations 0, 1 and 10 (plates cut, drop-outs filled, 0.5 mm bins, spikes removed at
    alpha 6, each detrended by its least-squares line), joined end to end with ``blend``
    (m) raised-cosine cross-fades, then followed by the same sequence mirrored, so the
    period (~10.8 m) wraps with continuous heights (slope kinks at the two turning points).
    """
    from ._readers import read_captif

    folder = Path(folder)
    parts = []
    for fn in _CAPTIF_STATIONS:
        f = folder / fn
        if not f.is_file() and (folder / f"{fn}.xz").is_file():
            f = folder / f"{fn}.xz"
        r = read_captif(f)
        x = np.arange(r.nx) * r.spacing
        p = np.polyfit(x, r.z, 1)
        parts.append(r.z - np.polyval(p, x))
    dx = 0.5e-3
    nb = int(round(blend / dx))
    w = 0.5 - 0.5 * np.cos(np.pi * (np.arange(nb) + 0.5) / nb)
    z = parts[0]
    for q in parts[1:]:
        z = np.concatenate([z[:-nb], z[-nb:] * (1 - w) + q[:nb] * w, q[nb:]])
    z = np.concatenate([z, z[-2:0:-1]])
    return Road(
        z,
        dx,
        name="captif-chipseal",
        provenance=(
            "measured: CAPTIF chipseal, stationary laser profilometer, 11 Oct 2021, stations "
            "0, 1, 10 (captif-slp test data, MIT licence, copyright 2021 CAPTIF Road Research "
            "Centre); end plates cut, drop-outs interpolated, bin-averaged to 0.5 mm, spikes "
            "removed (alpha 6), each station detrended; joined with 5 mm cross-fades and "
            f"mirrored into a periodic {z.size * dx:.4g} m profile"
        ),
        periodic=True,
        meta={"stations": list(_CAPTIF_STATIONS)},
    )


def build_library(
    out: str | Path, captif_folder: str | Path | None = None, names: Any = None
) -> list[dict]:
    """(Re)generate the curated surfaces into ``out`` and return their summaries.

    Each surface is written as ``<name>.npz`` (int16 micrometre heights) with a
    ``<name>.json`` summary (MPD, texture spectrum, ISO 8608 class) measured by the
    package on the written data. ``captif_folder`` holds the CAPTIF station files
    (``.dat`` or ``.dat.xz``; the repository keeps them in ``roads/captif-chipseal-raw``);
    without it the measured surface is skipped.
    """
    from ._analysis import road_summary
    from ._readers import read_road, save_road
    from ._synthesis import texture_road

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = []
    for name, spec in CURATED.items():
        if names is not None and name not in names:
            continue
        if spec["kind"] == "measured":
            if captif_folder is None:
                continue
            road = build_captif_chipseal(captif_folder)
        else:
            kw = {k: spec[k] for k in ("length", "spacing", "width", "dy") if k in spec}
            road = texture_road(spec["preset"], seed=spec["seed"], **kw)
            road.name = name
        path = save_road(road, out / f"{name}.npz", compact=True)
        back = read_road(path)  # summarise what was stored (int16 um rounding included)
        info = road_summary(back)
        from ._mpd import road_mpd

        a6 = road_mpd(back, spike_alpha=6.0)
        info["mpd_alpha6_mm"] = round(a6.mpd * 1e3, 6)
        info["n_valid_segments_alpha6"] = a6.n_valid_segments
        info["file"] = path.name
        info["file_bytes"] = path.stat().st_size
        info["kind"] = spec["kind"]
        if "preset" in spec:
            p = TEXTURE_PRESETS[spec["preset"]]
            info["target_mpd_mm"] = round(p["mpd"] * 1e3, 4)
            info["typical_mpd_mm"] = p["mpd_range_mm"]
            info["spectrum_source"] = p["source"]
        (out / f"{name}.json").write_text(json.dumps(info, indent=1, default=_json))
        rows.append(info)
    update_readme(out)
    return rows


_TABLE_BANDS_MM = (80.0, 40.0, 20.0, 10.0, 5.0, 2.5)


def readme_tables(folder: str | Path) -> dict[str, str]:
    """Markdown tables of the curated surfaces from their ``<name>.json`` summaries:
    ``{"surfaces": ..., "spectra": ...}``."""
    folder = Path(folder)
    surf = [
        "| name | kind | source | MPD (mm), alpha 3 | valid segments | MPD (mm), alpha 6 "
        "| length (m) | spacing (mm) | file |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    spec = [
        "| name | " + " | ".join(f"{b:g} mm" for b in _TABLE_BANDS_MM) + " | rms (mm) |",
        "|---|" + "---|" * (len(_TABLE_BANDS_MM) + 1),
    ]
    for name, c in CURATED.items():
        f = folder / f"{name}.json"
        if not f.is_file():
            continue
        info = json.loads(f.read_text())
        if c["kind"] == "measured":
            src = "CAPTIF SLP, stations 0, 1, 10 (captif-slp test data, MIT)"
        else:
            p = TEXTURE_PRESETS[c["preset"]]
            peak = p["source"].split("peak at ")[1].split(",")[0]
            src = (
                f"illustrative spectrum (peak {peak}), skewness {p['skewness']:+g}, "
                f"seed {c['seed']}"
            )
        if info["is_2d"]:
            y0, y1 = info["y_range_m"]
            kind = f"{c['kind']}, 2D map {1e3 * (y1 - y0):.0f} mm wide"
        else:
            kind = f"{c['kind']}, 1D profile"
        per = " (periodic)" if info["periodic"] else ""
        surf.append(
            f"| `{name}` | {kind} | {src} | {info['mpd_mm']:.3f} | "
            f"{info['n_valid_segments']}/{info['n_segments']} | {info['mpd_alpha6_mm']:.3f} | "
            f"{info['length_m']:.3f}{per} | {info['spacing_mm']:g} | `{info['file']}` "
            f"({info['file_bytes'] / 1024:.0f} kB) |"
        )
        bands = np.asarray(info["texture_bands_mm"])
        lv = info["texture_level_db"]
        vals = [lv[int(np.argmin(np.abs(bands / b - 1)))] for b in _TABLE_BANDS_MM]
        spec.append(
            f"| `{name}` | " + " | ".join(f"{v:.1f}" for v in vals) + f" | {info['rms_mm']:.3f} |"
        )
    return {"surfaces": "\n".join(surf), "spectra": "\n".join(spec)}


def update_readme(folder: str | Path) -> bool:
    """Rewrite the tables between ``<!-- begin KEY -->`` and ``<!-- end KEY -->`` in
    ``folder/README.md`` (KEY: surfaces, spectra). Returns False if there is no README."""
    import re

    path = Path(folder) / "README.md"
    if not path.is_file():
        return False
    text = path.read_text()
    for key, table in readme_tables(folder).items():
        text = re.sub(
            rf"(<!-- begin {key} -->\n).*?(\n<!-- end {key} -->)",
            lambda m, t=table: m.group(1) + t + m.group(2),
            text,
            flags=re.S,
        )
    path.write_text(text)
    return True


def _json(v: Any) -> Any:
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    raise TypeError(type(v))
