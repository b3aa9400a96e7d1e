"""Matplotlib figures of the viewer and the paper study (matplotlib imported lazily)."""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["campbell_png", "campbell_figure", "plot_campbell", "plot_green"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def campbell_figure(
    speeds_kmh: ArrayLike,
    freqs_hz: ArrayLike,
    *,
    title: str = "",
    ax: matplotlib.axes.Axes | None = None,  # noqa: F821
    fmax_hz: float | None = None,
) -> matplotlib.figure.Figure:  # noqa: F821
    """Eigenfrequency (Hz) vs travel speed (km/h), one line per mode rank.

    Parameters
    ----------
    speeds_kmh : (ns,) array, km/h
    freqs_hz : (ns, m) array, Hz (ascending per speed; NaN allowed)
    title : str
    ax : matplotlib Axes, optional
    fmax_hz : float, optional
        Upper limit of the frequency axis, Hz.

    Returns
    -------
    matplotlib Figure
    """
    plt = _plt()
    sp = np.asarray(speeds_kmh, dtype=float)
    fr = np.asarray(freqs_hz, dtype=float).reshape(len(sp), -1)
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.0, 3.6), dpi=100)
    else:
        fig = ax.figure
    for k in range(fr.shape[1]):
        ax.plot(sp, fr[:, k], "-", lw=0.8, color="C0", marker=".", ms=3)
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("Eulerian eigenfrequency [Hz]")
    if fmax_hz is not None:
        ax.set_ylim(0, fmax_hz)
    ax.set_title(f"Campbell diagram {title}".strip(), fontsize=9)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def campbell_png(speeds_kmh: ArrayLike, freqs_hz: ArrayLike, *, title: str = "") -> bytes:
    """The Campbell figure of :func:`campbell_figure` as PNG bytes (for the viewer)."""
    plt = _plt()
    fig = campbell_figure(speeds_kmh, freqs_hz, title=title)
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def plot_green(
    t: ArrayLike,
    g: np.ndarray,
    response: Sequence[tuple[int, str]],
    excitation: Sequence[tuple[int, str]],
    path: str | os.PathLike,
    title: str = "",
) -> str | os.PathLike:
    """Plot g_jl(t) for every (response, excitation) pair; t in s, g in m/(N s)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, r in enumerate(response):
        for j, e in enumerate(excitation):
            ax.plot(np.asarray(t) * 1e3, g[:, i, j] * 1e6, label=f"{r[0]}{r[1]} <- {e[0]}{e[1]}")
    ax.set_xlabel("t (ms)")
    ax.set_ylabel("g (um / (N s))")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_campbell(
    data: Mapping[str, ArrayLike], path: str | os.PathLike, title: str = ""
) -> str | os.PathLike:
    """Save :func:`campbell_figure` of :func:`contactsim.rolling.campbell`'s output as PNG."""
    plt = _plt()
    fig = campbell_figure(data["speeds_kmh"], data["frequencies_hz"], title=title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
