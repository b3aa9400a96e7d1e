"""The quick figure of one contact run (matplotlib imported lazily): time traces, the last
force map and the 1/3-octave spectrum of the total force."""

from __future__ import annotations

import os

import numpy as np

__all__ = ["plot_result", "trace_envelope"]

#: a trace is drawn as a min/max envelope when it has more than this many samples per
#: pixel column of its axes
ENVELOPE_SAMPLES_PER_PIXEL = 2


def trace_envelope(
    t: np.ndarray, y: np.ndarray, n_columns: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per-column minimum, maximum and mean of a long trace, for display.

    Parameters
    ----------
    t, y : (n,) arrays
        Sample times (any unit) and values; NaN values are left out of their column.
    n_columns : int
        Number of columns (about the pixel width of the axes), >= 1.

    Returns
    -------
    t_mid, lo, hi, mean : (k,) arrays
        Column centres (unit of ``t``), the minimum, maximum and mean of ``y`` in each of
        the ``k <= n_columns`` columns (NaN where a column holds only NaN).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    k = max(1, min(int(n_columns), t.size))
    starts = np.unique(np.linspace(0, t.size, k + 1).astype(np.int64)[:-1])
    valid = np.isfinite(y)
    count = np.add.reduceat(valid.astype(np.int64), starts)
    lo = np.minimum.reduceat(np.where(valid, y, np.inf), starts)
    hi = np.maximum.reduceat(np.where(valid, y, -np.inf), starts)
    total = np.add.reduceat(np.where(valid, y, 0.0), starts)
    empty = count == 0
    lo[empty] = hi[empty] = np.nan
    mean = np.where(empty, np.nan, total / np.maximum(count, 1))
    ends = np.append(starts[1:], t.size) - 1
    t_mid = 0.5 * (t[starts] + t[ends])
    return t_mid, lo, hi, mean


def _trace(ax, t: np.ndarray, y: np.ndarray, colour: str = "C0") -> None:
    """A time trace that stays readable however long it is: the line itself while it has
    a few samples per pixel, else the min/max envelope per pixel column with the column
    mean over it."""
    fig = ax.figure
    width_px = max(1, int(ax.get_position().width * fig.get_figwidth() * fig.dpi))
    y = np.asarray(y, dtype=float)
    if t.size <= ENVELOPE_SAMPLES_PER_PIXEL * width_px:
        ax.plot(t, y, color=colour, lw=0.8)
        return
    tm, lo, hi, mean = trace_envelope(t, y, width_px)
    ax.fill_between(tm, lo, hi, color=colour, alpha=0.35, lw=0, label="min/max per pixel")
    ax.plot(tm, mean, color=colour, lw=0.8, label="mean per pixel")
    ax.legend(loc="upper right", fontsize="x-small", framealpha=0.7)


def plot_result(
    result: SimulationResult,  # noqa: F821
    path: str | os.PathLike | None = None,
    *,
    spectrum: tuple[np.ndarray, np.ndarray] | None = None,
    converged: np.ndarray | None = None,
) -> matplotlib.figure.Figure:  # noqa: F821
    """Quick figure: total force, contact area, centroid x, the last force map and the
    1/3-octave spectrum of the total force.

    Long runs (more than a few steps per pixel column) draw each trace as its min/max
    envelope per pixel column with the column mean, so they read as a signal, not a band.

    Parameters
    ----------
    result : SimulationResult or alike
        Read duck-typed: ``t`` (s), ``total_force`` (N), ``contact_area`` (m^2),
        ``centroid`` ((nt, 2), m), ``node_xy`` ((nc, 2), m), ``node_force`` ((nt, nc), N),
        ``run_params`` (or, for a result of an earlier release, ``params``: ``tyre``,
        ``road``, ``speed_kmh``) and ``interrupted``.
    path : str or Path, optional
        Save the figure here (png, pdf, ...) and close it.
    spectrum : (centres, level), optional
        1/3-octave band centres (Hz) and levels (dB re 1 N) of the total force, e.g. from
        ``result.third_octave_spectrum()``; without it the panel says none was given.
    converged : (nb,) bool array, optional
        Per band of ``spectrum``: converged in grid, time step, modes and tread (e.g. from
        ``result.band_convergence()``); the others are drawn hatched and grey, and the
        legend says which is which. None: every band drawn alike.

    Returns
    -------
    matplotlib Figure
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    t = np.asarray(result.t, dtype=float)
    node_xy = np.asarray(result.node_xy, dtype=float)
    node_force = np.asarray(result.node_force, dtype=float)
    params = dict(getattr(result, "params", None) or {})
    rp = getattr(result, "run_params", None)
    if rp is not None:  # the typed record of the run (files of earlier releases: params)
        params.update(tyre=rp.tyre, road=rp.road, speed_kmh=rp.speed_kmh)
    fig = plt.figure(figsize=(11, 10), dpi=110, layout="constrained")
    grid = fig.add_gridspec(3, 2)
    ax_f, ax_a = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    ax_c, ax_m = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    ax_s = fig.add_subplot(grid[2, :])
    fig.get_layout_engine().execute(fig)  # final axes sizes, for the envelope's pixel count
    t_ms = t * 1e3
    _trace(ax_f, t_ms, result.total_force)
    ax_f.set(xlabel="t (ms)", ylabel="total force (N)", title="total contact force")
    _trace(ax_a, t_ms, np.asarray(result.contact_area) * 1e6)
    ax_a.set(xlabel="t (ms)", ylabel="contact area (mm$^2$)", title="contact area")
    _trace(ax_c, t_ms, np.asarray(result.centroid)[:, 0] * 1e3)
    ax_c.set(xlabel="t (ms)", ylabel="centroid x (mm)", title="force centroid (+x fwd)")
    if np.ptp(node_xy[:, 1]) < 1e-9:  # one circumferential line: force along x
        order = np.argsort(node_xy[:, 0])
        x_mm = node_xy[order, 0] * 1e3
        ax_m.plot(x_mm, node_force[-1, order], ".-", label=f"t = {t_ms[-1]:.1f} ms")
        ax_m.plot(x_mm, node_force[:, order].mean(axis=0), "k--", label="time mean")
        ax_m.legend()
        ax_m.set(xlabel="x (mm)", ylabel="node force (N)", title="contact forces")
    else:
        sc = ax_m.scatter(
            node_xy[:, 0] * 1e3,
            node_xy[:, 1] * 1e3,
            c=node_force[-1],
            cmap="viridis",
            s=12,
        )
        fig.colorbar(sc, ax=ax_m, label="node force (N)")
        ax_m.set(xlabel="x (mm)", ylabel="y (mm)", title=f"forces at t = {t_ms[-1]:.1f} ms")
    _spectrum_panel(ax_s, spectrum, converged)
    title = (
        f"{params.get('tyre', '')} on {params.get('road', '')}, "
        f"{params.get('speed_kmh', float('nan')):.0f} km/h, {t.size - 1} steps"
    )
    fig.suptitle(title + (" (interrupted)" if getattr(result, "interrupted", False) else ""))
    if path is not None:
        fig.savefig(path)
        plt.close(fig)
    return fig


def _spectrum_panel(
    ax, spectrum: tuple[np.ndarray, np.ndarray] | None, converged: np.ndarray | None = None
) -> None:
    ax.set(
        xlabel="1/3-octave band centre (Hz)",
        ylabel="level (dB re 1 N)",
        title="total force, 1/3-octave band levels (mean removed; bands the run resolves)",
    )
    centres, level = (np.empty(0), np.empty(0)) if spectrum is None else spectrum
    centres = np.asarray(centres, dtype=float)
    level = np.asarray(level, dtype=float)
    keep = np.isfinite(level)
    if not keep.any():
        note = "no spectrum given" if spectrum is None else "no band resolved by this run"
        ax.text(0.5, 0.5, note, transform=ax.transAxes, ha="center", va="center")
        ax.set_xscale("log")
        return
    c, lv = centres[keep], level[keep]
    # bars one band wide on the log axis: edges at centre * 10^(+-1/20)
    lo, hi = c * 10 ** (-1 / 20), c * 10 ** (1 / 20)
    floor = np.floor(lv.min() / 10) * 10 - 10
    if converged is None:
        ax.bar(lo, lv - floor, width=hi - lo, bottom=floor, align="edge", color="C1",
               edgecolor="k", lw=0.5)  # fmt: skip
    else:
        ok = np.asarray(converged, dtype=bool)[keep]
        for sel, style in (
            (ok, dict(color="C1", label="converged in grid, time step, modes and tread")),
            (~ok, dict(color="0.8", hatch="//", label="not converged (the summary's conv row)")),
        ):
            if sel.any():
                ax.bar(lo[sel], (lv - floor)[sel], width=(hi - lo)[sel], bottom=floor,
                       align="edge", edgecolor="k", lw=0.5, **style)  # fmt: skip
        ax.legend(loc="upper left", fontsize="x-small", framealpha=0.7)
    ax.set_xscale("log")
    ax.set_ylim(floor, lv.max() + 5)
    ax.grid(True, which="both", axis="both", alpha=0.3)
