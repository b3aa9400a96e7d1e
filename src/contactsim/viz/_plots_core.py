"""Matplotlib figures of the core results (Green's functions, Campbell diagram)."""

from __future__ import annotations

import numpy as np

__all__ = ["plot_green", "plot_campbell"]


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def plot_green(t, g, response, excitation, path, title=""):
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


def plot_campbell(data, path, title=""):
    """Eigenfrequency (Hz) vs speed (km/h) from :func:`contactsim.rolling.campbell`."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 5))
    v = data["speeds_kmh"]
    F = data["frequencies_hz"]
    for k in range(F.shape[1]):
        ax.plot(v, F[:, k], ".", ms=3, color="C0")
    ax.set_xlabel("speed (km/h)")
    ax.set_ylabel("eigenfrequency, vehicle frame (Hz)")
    ax.set_title(f"Campbell diagram {title}")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
