"""Matplotlib figures of the paper study (Figs. 3, 4, 6, 7 and the contact forces), drawn
from the arrays the study computed; matplotlib imported lazily."""

from __future__ import annotations

import os

import numpy as np
from numpy.typing import ArrayLike

from ._plots import _plt

__all__ = ["plot_eigen_load", "plot_eigen_speed", "plot_green_grid", "plot_contact_forces"]


def _save(fig, path) -> str:
    plt = _plt()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return str(path)


def plot_eigen_load(
    path: str | os.PathLike, freqs: dict, *, n: int = 50, labels: dict | None = None
) -> str:
    """Paper Fig. 3: the n lowest eigenfrequencies (Hz) per load vs mode rank; PNG.

    ``freqs[key] -> ascending frequencies, Hz`` with keys ``unloaded``, ``loaded`` and
    optionally ``heavy``; ``labels[key]`` the legend text. Returns the path written.
    """
    plt = _plt()
    labels = labels or {}
    marks = {"unloaded": "o", "loaded": "s", "heavy": ">"}
    fig, ax = plt.subplots(figsize=(5.0, 3.4))
    for key, f in freqs.items():
        f = np.asarray(f)[:n]
        ax.plot(
            np.arange(1, len(f) + 1),
            f,
            marks.get(key, "."),
            ms=3.5,
            mfc="none",
            label=labels.get(key, key),
        )
    ax.set_xlabel("mode number (ascending frequency)")
    ax.set_ylabel("eigenfrequency [Hz]")
    ax.set_title("Fig. 3: influence of load (non-rotating)", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def plot_eigen_speed(
    path: str | os.PathLike, speed_f: dict, *, n: int = 60, spin: dict | None = None
) -> str:
    """Paper Fig. 4: Eulerian eigenfrequency (Hz) vs mode rank at each speed, one panel per
    tyre (``speed_f[tyre][speed_kmh] -> freqs``, Hz; ``spin[speed_kmh]`` rad/s); PNG."""
    plt = _plt()
    fig, axes = plt.subplots(1, len(speed_f), figsize=(4.2 * len(speed_f), 3.4), sharey=True)
    axes = np.atleast_1d(axes)
    marks = ["o", ">", "s", "^", "v"]
    for ax, (tyre, d) in zip(axes, speed_f.items(), strict=True):
        for i, (v, f) in enumerate(sorted(d.items())):
            f = np.asarray(f)[:n]
            lab = f"{v:g} km/h" + (f" (Omega {spin[v]:g} rad/s)" if spin and v in spin else "")
            ax.plot(np.arange(1, len(f) + 1), f, marks[i % 5], ms=3, mfc="none", label=lab)
        ax.set_title(f"Fig. 4: {tyre} tyre", fontsize=9)
        ax.set_xlabel("mode number (ascending, per speed)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_ylabel("Eulerian eigenfrequency [Hz]")
    fig.tight_layout()
    return _save(fig, path)


def plot_green_grid(path: str | os.PathLike, t: ArrayLike, greens: dict, *, title: str = "") -> str:
    """Paper Figs. 6/7: g11, g22, g33, g44, g31, g41 (m/(N s)) vs time (ms), one line per
    speed, the same vertical scale in every panel; ``greens[speed_kmh][name] -> g(t)``."""
    plt = _plt()
    names = ["g11", "g22", "g33", "g44", "g31", "g41"]
    styles = ["-", ":", "--", "-."]
    fig, axes = plt.subplots(3, 2, figsize=(7.0, 6.0), sharex=True, sharey=True)
    vmax = max(
        (float(np.max(np.abs(g[nm]))) for g in greens.values() for nm in names if nm in g),
        default=1.0,
    )
    for ax, nm in zip(axes.ravel(), names, strict=True):
        for i, (v, g) in enumerate(sorted(greens.items())):
            if nm in g:
                ax.plot(1e3 * np.asarray(t), g[nm], styles[i % 4], lw=0.9, label=f"{v:g} km/h")
        if not any(nm in g for g in greens.values()):
            ax.text(0.5, 0.5, "node not available", ha="center", transform=ax.transAxes)
        ax.set_title(nm, fontsize=9)
        ax.set_ylim(-1.05 * vmax, 1.05 * vmax)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [ms]")
    for ax in axes[:, 0]:
        ax.set_ylabel("g [m/(N s)]")
    fig.suptitle(f"Green's functions, {title}", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def plot_contact_forces(out: str | os.PathLike, runs: dict, spectra: dict) -> list[str]:
    """Total force vs time, 1/3-octave force spectra and centroid x, loaded vs unloaded per
    speed; writes three PNGs to the directory ``out`` and returns their paths.

    Parameters
    ----------
    out : path
        Output directory.
    runs : dict
        ``{(tyre, speed_kmh): result}``; each result has ``t`` (s), ``total_force`` (N) and
        ``centroid`` ((nt, 2), m), e.g. a SimulationResult (read only).
    spectra : dict
        ``{(tyre, speed_kmh): (centres_hz, _, levels_db)}``: 1/3-octave band centres (Hz)
        and force levels (dB re 1 N), e.g. ``SimulationResult.third_octave_spectrum``.
    """
    from pathlib import Path

    plt = _plt()
    out = Path(out)
    speeds = sorted({v for _, v in runs})
    colors = {"unloaded": "C0", "loaded": "C3"}
    files = []
    fig, axes = plt.subplots(len(speeds), 1, figsize=(6.0, 2.2 * len(speeds)), squeeze=False)
    for ax, v in zip(axes[:, 0], speeds, strict=True):
        for tyre in ("unloaded", "loaded"):
            r = runs.get((tyre, v))
            if r is not None:
                ax.plot(
                    1e3 * np.asarray(r.t), r.total_force, lw=0.7, color=colors[tyre], label=tyre
                )
        ax.set_title(f"total contact force, {v:g} km/h", fontsize=9)
        ax.set_ylabel("F [N]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[-1, 0].set_xlabel("t [ms]")
    fig.tight_layout()
    files.append(_save(fig, out / "contact_force_time.png"))

    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    ls = ["-", "--", ":", "-."]
    for i, v in enumerate(speeds):
        for tyre in ("unloaded", "loaded"):
            if (tyre, v) not in spectra:
                continue
            fc, _, lev = spectra[(tyre, v)]  # base-10 centres, dB re 1 N
            ax.semilogx(
                fc, lev, ls[i % 4], color=colors[tyre], marker=".", ms=3, label=f"{tyre} {v:g} km/h"
            )
    ax.set_xlabel("1/3-octave band centre [Hz]")
    ax.set_ylabel("force level [dB re 1 N]")
    ax.set_title("contact force spectra", fontsize=9)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7)
    fig.tight_layout()
    files.append(_save(fig, out / "contact_force_spectra.png"))

    fig, ax = plt.subplots(figsize=(5.0, 3.0))
    for tyre in ("unloaded", "loaded"):
        xs = [
            1e3 * float(np.mean(np.asarray(runs[(tyre, v)].centroid)[:, 0]))
            for v in speeds
            if (tyre, v) in runs
        ]
        vs = [v for v in speeds if (tyre, v) in runs]
        ax.plot(vs, xs, "o-", color=colors[tyre], label=tyre)
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("speed [km/h]")
    ax.set_ylabel("mean force centroid x [mm] (+ = leading)")
    ax.set_title("centroid shift", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    files.append(_save(fig, out / "contact_centroid.png"))
    return files
