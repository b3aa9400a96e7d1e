"""The quick four-panel figure of one contact run (matplotlib imported lazily)."""

from __future__ import annotations

import os

import numpy as np

__all__ = ["plot_result"]


def plot_result(
    result: SimulationResult,  # noqa: F821
    path: str | os.PathLike | None = None,
) -> matplotlib.figure.Figure:  # noqa: F821
    """Quick figure: total force, contact area, centroid x and the last force map.

    Parameters
    ----------
    result : SimulationResult or alike
        Read duck-typed: ``t`` (s), ``total_force`` (N), ``contact_area`` (m^2),
        ``centroid`` ((nt, 2), m), ``node_xy`` ((nc, 2), m), ``node_force`` ((nt, nc), N),
        ``params`` (``tyre``, ``road``, ``speed_kmh``) and ``interrupted``.
    path : str or Path, optional
        Save the figure here (png, pdf, ...) and close it.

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
    fig, ax = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    t_ms = t * 1e3
    ax[0, 0].plot(t_ms, result.total_force)
    ax[0, 0].set(xlabel="t (ms)", ylabel="total force (N)", title="total contact force")
    ax[0, 1].plot(t_ms, np.asarray(result.contact_area) * 1e6)
    ax[0, 1].set(xlabel="t (ms)", ylabel="contact area (mm$^2$)", title="contact area")
    ax[1, 0].plot(t_ms, np.asarray(result.centroid)[:, 0] * 1e3)
    ax[1, 0].set(xlabel="t (ms)", ylabel="centroid x (mm)", title="force centroid (+x fwd)")
    ax11 = ax[1, 1]
    if np.ptp(node_xy[:, 1]) < 1e-9:  # one circumferential line: force along x
        order = np.argsort(node_xy[:, 0])
        x_mm = node_xy[order, 0] * 1e3
        ax11.plot(x_mm, node_force[-1, order], ".-", label=f"t = {t_ms[-1]:.1f} ms")
        ax11.plot(x_mm, node_force[:, order].mean(axis=0), "k--", label="time mean")
        ax11.legend()
        ax11.set(xlabel="x (mm)", ylabel="node force (N)", title="contact forces")
    else:
        sc = ax11.scatter(
            node_xy[:, 0] * 1e3,
            node_xy[:, 1] * 1e3,
            c=node_force[-1],
            cmap="viridis",
            s=12,
        )
        fig.colorbar(sc, ax=ax11, label="node force (N)")
        ax11.set(xlabel="x (mm)", ylabel="y (mm)", title=f"forces at t = {t_ms[-1]:.1f} ms")
    title = (
        f"{params.get('tyre', '')} on {params.get('road', '')}, "
        f"{params.get('speed_kmh', float('nan')):.0f} km/h"
    )
    fig.suptitle(title + (" (interrupted)" if getattr(result, "interrupted", False) else ""))
    if path is not None:
        fig.savefig(path, dpi=110)
        plt.close(fig)
    return fig
