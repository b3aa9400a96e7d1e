"""A one-page figure of a road: profile, segment depths, texture spectrum (matplotlib, lazy).

The numbers come from :func:`contactsim.roads.road_figure_data`; this module only draws.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["plot_road"]


def plot_road(data: RoadFigureData, path: str | Path) -> Path:  # noqa: F821
    """Write a PNG/PDF/SVG of a road figure: the first metre of the profile (mm), the MSD
    of every 100 mm segment (ISO 13473-1), and the texture level spectrum (dB re 1 um).

    Parameters
    ----------
    data : contactsim.roads.RoadFigureData
        What to draw (``road_figure_data(road)``); read by attribute.
    path : path
        Output image; the format follows the suffix.

    Returns
    -------
    Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, figsize=(8, 9), constrained_layout=True)
    x = np.asarray(data.x_mm)
    ax = axes[0]
    if data.y_mm is not None:
        ax.imshow(
            data.z_mm,
            aspect="auto",
            origin="lower",
            extent=(x[0], x[-1], data.y_mm[0], data.y_mm[-1]),
            cmap="viridis",
        )
        ax.set_ylabel("y (mm)")
    else:
        ax.plot(x, data.z_mm, lw=0.6)
        ax.set_ylabel("height (mm)")
    ax.set_xlabel("xi - xi0 (mm)")
    ax.set_title(f"{data.name}: first {x[-1] * 1e-3:.3g} m")
    ax = axes[1]
    if data.mpd_error is None:
        colours = np.where(data.segment_valid, "C0", "C3")
        ax.bar(data.segment_start_mm, data.msd_mm, width=80, color=colours)
        ax.axhline(data.mpd_mm, color="k", lw=1, label=f"MPD {data.mpd_mm:.3f} mm")
        ax.legend(loc="upper right")
    else:
        ax.text(0.5, 0.5, data.mpd_error, ha="center", va="center", wrap=True,
                transform=ax.transAxes)  # fmt: skip
    ax.set_xlabel("segment start (mm)")
    ax.set_ylabel("MSD (mm)")
    ax.set_title(f"ISO 13473-1 {data.mode} (red: invalid segments)")
    ax = axes[2]
    if data.spectrum_error is None:
        ax.semilogx(data.wavelength_mm, data.level_db, "o-")
        ax.invert_xaxis()
    else:
        ax.text(0.5, 0.5, data.spectrum_error, ha="center", va="center", transform=ax.transAxes)
    ax.set_xlabel("1/3-octave band centre wavelength (mm)")
    ax.set_ylabel("texture level (dB re 1 um)")
    ax.grid(True, which="both", alpha=0.3)
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
