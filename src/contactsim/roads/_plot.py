"""A one-page figure of a road: profile, segment depths, texture spectrum (matplotlib, lazy)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._mpd import road_mpd
from ._road import Road
from ._spectra import road_texture_spectrum
from ._types import RoadError

__all__ = ["plot_road"]


def plot_road(
    road: Road, path: str | Path, *, spike_alpha: float | None = 3.0, mode: str = "spot"
) -> Path:
    """Write a PNG/PDF/SVG of ``road``: the first metre of the profile (mm), the MSD of
    every 100 mm segment (ISO 13473-1), and the texture level spectrum (dB re 1 um).

    Parameters
    ----------
    road : Road
        A sampled road (analytic roads are sampled over 1 m at 0.5 mm).
    path : path
        Output image; the format follows the suffix.
    spike_alpha, mode
        MPD options, see :func:`contactsim.roads.mpd`.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if road.is_analytic:
        x = np.arange(0, 1.0 + 1e-12, 0.5e-3)
        road = Road(road.height(x), 0.5e-3, name=road.name, provenance=road.provenance)
    fig, axes = plt.subplots(3, 1, figsize=(8, 9), constrained_layout=True)
    x = road.x - road.x0
    n = min(road.nx, int(round(1.0 / road.spacing)) + 1)
    ax = axes[0]
    if road.is_2d:
        ax.imshow(
            road.z[:, :n] * 1e3,
            aspect="auto",
            origin="lower",
            extent=(x[0] * 1e3, x[n - 1] * 1e3, road.y[0] * 1e3, road.y[-1] * 1e3),
            cmap="viridis",
        )
        ax.set_ylabel("y (mm)")
    else:
        ax.plot(x[:n] * 1e3, road.z[:n] * 1e3, lw=0.6)
        ax.set_ylabel("height (mm)")
    ax.set_xlabel("xi - xi0 (mm)")
    ax.set_title(f"{road.name}: first {x[n - 1]:.3g} m")
    ax = axes[1]
    try:
        r = road_mpd(road, spike_alpha=spike_alpha, mode=mode)
        ax.bar(r.segment_start * 1e3, r.msd * 1e3, width=80, color=np.where(r.valid, "C0", "C3"))
        ax.axhline(r.mpd * 1e3, color="k", lw=1, label=f"MPD {r.mpd * 1e3:.3f} mm")
        ax.legend(loc="upper right")
    except RoadError as exc:
        ax.text(0.5, 0.5, str(exc), ha="center", va="center", wrap=True, transform=ax.transAxes)
    ax.set_xlabel("segment start (mm)")
    ax.set_ylabel("MSD (mm)")
    ax.set_title(f"ISO 13473-1 {mode} (red: invalid segments)")
    ax = axes[2]
    try:
        ts = road_texture_spectrum(road)
        ax.semilogx(ts.wavelength_mm, ts.level_db, "o-")
        ax.invert_xaxis()
    except RoadError as exc:
        ax.text(0.5, 0.5, str(exc), ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("1/3-octave band centre wavelength (mm)")
    ax.set_ylabel("texture level (dB re 1 um)")
    ax.grid(True, which="both", alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
