"""Figures of a sweep's result (matplotlib, imported when called): the force level versus
speed per road with 95 % confidence bands over seeds, and the 1/3-octave spectra per speed.
They draw the dataset's values; the statistics are :func:`._report.seed_statistics`."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from ._report import seed_statistics

__all__ = ["plot_levels", "plot_spectra"]


def _panels(ds) -> list[tuple[int, int, str]]:
    out = []
    for it, tyre in enumerate(ds["tyre"].values):
        for il, load in enumerate(ds["load"].values):
            label = str(tyre) + ("" if np.isnan(load) else f", {load:g} N")
            out.append((it, il, label))
    return out


def _figure(n_panels: int, width: float = 4.2, height: float = 3.2):
    # a bare Figure: no pyplot state, no backend switch (savefig renders with Agg)
    from matplotlib.figure import Figure

    cols = min(n_panels, 3)
    rows = -(-n_panels // cols)
    fig = Figure(figsize=(width * cols, height * rows), layout="constrained")
    axes = fig.subplots(rows, cols, squeeze=False)
    for ax in axes.flat[n_panels:]:
        ax.set_visible(False)
    return fig, list(axes.flat)


def plot_levels(ds: Any, path: str | os.PathLike | None = None) -> Any:
    """Level of the fluctuating total force (dB re 1 N) versus speed, one line per road,
    mean over seeds with its 95 % confidence band; one panel per (tyre, load).

    Returns the matplotlib Figure, saved to ``path`` when given (PNG at 100 dpi).
    """
    if "force_level_dB" not in ds:
        raise ValueError("the sweep kept no summary metrics (keep = ['summary', ...])")
    mean, half, _ = seed_statistics(ds["force_level_dB"].values)
    speeds = ds["speed"].values
    panels = _panels(ds)
    fig, axes = _figure(len(panels))
    for ax, (it, il, label) in zip(axes, panels, strict=False):
        for ir, road in enumerate(ds["road"].values):
            m, h = mean[it, il, :, ir], half[it, il, :, ir]
            (line,) = ax.plot(speeds, m, "o-", label=str(road))
            if np.any(np.isfinite(h)):
                ax.fill_between(speeds, m - h, m + h, color=line.get_color(), alpha=0.2, lw=0)
        ax.set_title(label, fontsize=9)
        ax.set_xlabel("speed, km/h")
        ax.set_ylabel("force level, dB re 1 N")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    n_seeds = ds.sizes["seed"]
    fig.suptitle(
        f"fluctuating total force vs speed\n(mean and 95 % CI over {n_seeds} seed(s))", fontsize=9
    )
    if path is not None:
        fig.savefig(Path(path), dpi=100)
    return fig


def plot_spectra(ds: Any, path: str | os.PathLike | None = None) -> Any:
    """1/3-octave band levels of the total force (dB re 1 N), mean over seeds, one panel
    per speed (first tyre and load), one line per road.

    Returns the matplotlib Figure, saved to ``path`` when given (PNG at 100 dpi).
    """
    if "band_force_level_dB" not in ds:
        raise ValueError("the sweep kept no spectra (keep = ['spectra', ...])")
    # mean of the band powers over seeds, back to a level
    rms = ds["band_force_rms_N"].values
    n = np.sum(np.isfinite(rms), axis=4)
    with np.errstate(invalid="ignore", divide="ignore"):
        power = np.nansum(rms**2, axis=4) / n
        level = 10.0 * np.log10(power)
    bands = ds["band"].values
    speeds = ds["speed"].values
    fig, axes = _figure(len(speeds))
    tyre = str(ds["tyre"].values[0])
    for ax, (iv, speed) in zip(axes, enumerate(speeds), strict=False):
        for ir, road in enumerate(ds["road"].values):
            ax.semilogx(bands, level[0, 0, iv, ir], "o-", ms=3, label=str(road))
        ax.set_title(f"{speed:g} km/h", fontsize=9)
        ax.set_xlabel("1/3-octave band, Hz")
        ax.set_ylabel("band level, dB re 1 N")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7)
    fig.suptitle(f"total force spectra of {tyre} (power mean over seeds)", fontsize=10)
    if path is not None:
        fig.savefig(Path(path), dpi=100)
    return fig
