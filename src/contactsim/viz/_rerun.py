"""Logging a contact simulation to Rerun (an .rrd file or a live viewer).

Entities written by :func:`log_result` (vehicle frame: x forward, y lateral, z up, m;
timeline ``time``, a duration in seconds of simulated time):

=============================  ================================================================
``/forces/total``              Scalars, total vertical contact force, N, every step
``/forces/centroid/x``         Scalars, force centroid x (forward), m, every step
``/forces/centroid/y``         Scalars, force centroid y (lateral), m, every step
``/contact/area``              Scalars, contact area, m^2, every step
``/displacement/<label>``      Scalars, vertical displacement of chosen contact nodes relative
                               to the static state, m (positive up), every step
``/patch/points``              Points3D, contact nodes at ``(x, y, z_static + u)``, coloured by
                               contact pressure (Pa, with a tyre's tributary areas) or force
                               (N), grey out of contact; one batch per logged frame
``/patch/arrows``              Arrows3D, road force on each loaded node, pointing up (+z),
                               length ``force * arrow_scale`` (m/N, in ``/info``); per frame
``/road/strip``                Mesh3D, road surface under the patch; static on a flat road,
                               per logged frame when a road is given
``/tyre/surface``              Mesh3D (tyre given): tread surface near the contact zone,
                               contact nodes displaced by ``u * disp_scale``, coloured by
                               pressure; per logged frame
``/campbell/frequencies``      Scalars (tyre given): lowest Eulerian eigenfrequencies, Hz, on
                               the sequence timeline ``speed_kmh``
``/campbell/diagram``          EncodedImage (tyre given): the eigenfrequency-vs-speed plot
``/info``                      TextDocument: run parameters, units, colour scale, decimation
=============================  ================================================================

Series are sent with ``send_columns`` (one call per entity), 3D frames are decimated in time
to ``frame_rate`` (Hz of simulated time) or an explicit stride ``decimate``.
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ._colormap import GREY, colormap

__all__ = ["log_result", "LogStats", "frame_indices", "pick_nodes", "campbell_data"]

_KMH = 1.0 / 3.6


@dataclass
class LogStats:
    """What :func:`log_result` wrote and how long it took.

    Attributes
    ----------
    path : Path or None
        The .rrd written (None when only streaming).
    n_steps, n_frames, stride : int
        Time steps in the result, 3D frames logged, steps between frames.
    seconds : float
        Wall time of the whole logging call, s (including the Campbell data).
    campbell_seconds : float
        Part of ``seconds`` spent computing eigenfrequencies vs speed, s.
    file_bytes : int or None
        Size of the .rrd, bytes.
    entities : list of str
        Entity paths written.
    displacement_nodes : dict
        Label -> contact-node index (column of ``node_disp``) of the displacement series.
    colour_quantity : str
        ``"pressure_Pa"`` or ``"force_N"``; ``colour_range`` its (min, max) on the scale.
    arrow_scale : float
        Arrow length per newton, m/N.
    notes : list of str
        Things the user should know (e.g. speeds skipped in the Campbell data).
    """

    path: Path | None
    n_steps: int
    n_frames: int
    stride: int
    seconds: float = 0.0
    campbell_seconds: float = 0.0
    file_bytes: int | None = None
    entities: list[str] = field(default_factory=list)
    displacement_nodes: dict[str, int] = field(default_factory=dict)
    colour_quantity: str = "force_N"
    colour_range: tuple[float, float] = (0.0, 1.0)
    arrow_scale: float = 0.0
    notes: list[str] = field(default_factory=list)


# ----------------------------------------------------------------------------- inputs
def _get(result: Any, name: str):
    if isinstance(result, dict):
        if name not in result:
            raise ValueError(f"result has no field {name!r}; a SimulationResult is expected")
        return result[name]
    if not hasattr(result, name):
        raise ValueError(
            f"result ({type(result).__name__}) has no attribute {name!r}; pass a "
            "contactsim.SimulationResult"
        )
    return getattr(result, name)


def _arrays(result: Any) -> dict[str, Any]:
    """Fetch and check the fields of a SimulationResult (shapes, finiteness)."""
    a = {}
    for k in ("t", "node_force", "node_disp", "total_force", "centroid", "contact_area"):
        a[k] = np.asarray(_get(result, k), dtype=float)
    a["node_xy"] = np.asarray(_get(result, "node_xy"), dtype=float)
    a["node_z"] = np.asarray(_get(result, "node_z"), dtype=float)
    area = (
        result.get("node_area") if isinstance(result, dict) else getattr(result, "node_area", None)
    )
    a["node_area"] = None if area is None else np.asarray(area, dtype=float)
    params = _get(result, "params") if hasattr(result, "params") or isinstance(result, dict) else {}
    a["params"] = dict(params or {})
    t = a["t"]
    if t.ndim != 1 or t.size == 0:
        raise ValueError(f"result.t must be a non-empty 1-D array of times (s), got {t.shape}")
    nt = t.size
    nc = a["node_xy"].shape[0] if a["node_xy"].ndim == 2 else -1
    want = {
        "node_force": (nt, nc),
        "node_disp": (nt, nc),
        "total_force": (nt,),
        "centroid": (nt, 2),
        "contact_area": (nt,),
        "node_xy": (nc, 2),
        "node_z": (nc,),
    }
    for k, shape in want.items():
        if a[k].shape != shape:
            raise ValueError(
                f"result.{k} has shape {a[k].shape}, expected {shape} for nt={nt} steps and "
                f"nc={nc} contact nodes (node_xy is (nc, 2))"
            )
    for k in ("t", "node_force", "node_disp", "total_force", "contact_area", "node_xy", "node_z"):
        if not np.all(np.isfinite(a[k])):
            n = int(np.sum(~np.isfinite(a[k])))
            raise ValueError(
                f"result.{k} holds {n} NaN/Inf value(s); trim the result to the steps "
                "that were computed before logging"
            )
    if nt > 1 and not np.all(np.diff(t) > 0):
        raise ValueError("result.t must be strictly increasing (s)")
    return a


def frame_indices(
    t: np.ndarray,
    frame_rate: float | None = 1000.0,
    decimate: int | None = None,
    max_frames: int | None = 2000,
) -> tuple[np.ndarray, int]:
    """Steps at which the 3D entities are logged.

    Parameters
    ----------
    t : (nt,) array
        Times, s.
    frame_rate : float or None
        Target frames per second of simulated time, Hz; None logs every step.
    decimate : int, optional
        Explicit stride in steps (overrides ``frame_rate``).
    max_frames : int or None
        Upper bound on the number of frames (the stride grows to respect it).

    Returns
    -------
    (indices, stride)
    """
    nt = len(t)
    if decimate is not None:
        if int(decimate) < 1:
            raise ValueError(f"decimate must be a stride >= 1 (steps), got {decimate}")
        stride = int(decimate)
    elif frame_rate is None or nt < 2:
        stride = 1
    else:
        if not frame_rate > 0:
            raise ValueError(f"frame_rate must be > 0 Hz, got {frame_rate}")
        dt = float(np.median(np.diff(t)))
        stride = max(1, int(round(1.0 / (frame_rate * dt))))
    if max_frames is not None:
        if int(max_frames) < 1:
            raise ValueError(f"max_frames must be >= 1, got {max_frames}")
        stride = max(stride, math.ceil(nt / int(max_frames)))
    return np.arange(0, nt, stride), stride


def pick_nodes(node_xy: np.ndarray) -> dict[str, int]:
    """Default contact nodes for displacement series: centre, leading, trailing, lateral.

    Centre: nearest to (0, 0). Leading / trailing: largest / smallest x on the line of
    nodes nearest to y = 0 (leading edge at x > 0). Lateral: largest |y| among the nodes
    nearest to x = 0. Duplicates are dropped.
    """
    xy = np.asarray(node_xy, dtype=float)
    out: dict[str, int] = {}
    if len(xy) == 0:
        return out
    centre = int(np.argmin(np.hypot(xy[:, 0], xy[:, 1])))
    out["centre"] = centre
    tol = 1e-4 + 1e-3 * float(np.ptp(xy[:, 1]) if len(xy) > 1 else 0.0)
    on_line = np.flatnonzero(np.abs(xy[:, 1] - xy[centre, 1]) <= tol)
    lead = int(on_line[np.argmax(xy[on_line, 0])])
    trail = int(on_line[np.argmin(xy[on_line, 0])])
    tolx = 1e-4 + 1e-3 * float(np.ptp(xy[:, 0]) if len(xy) > 1 else 0.0)
    across = np.flatnonzero(np.abs(xy[:, 0] - xy[centre, 0]) <= tolx)
    lateral = int(across[np.argmax(np.abs(xy[across, 1]))])
    for label, i in (("leading", lead), ("trailing", trail), ("lateral", lateral)):
        if i not in out.values():
            out[label] = i
    return out


def _node_labels(nodes, nc: int, node_xy: np.ndarray) -> dict[str, int]:
    if nodes is None:
        return pick_nodes(node_xy)
    if isinstance(nodes, dict):
        items = list(nodes.items())
    else:
        items = [(f"node_{int(i)}", int(i)) for i in np.atleast_1d(nodes)]
    out = {}
    for label, i in items:
        i = int(i)
        if not 0 <= i < nc:
            raise ValueError(
                f"displacement node {label!r} = {i} is not a contact-node index "
                f"(0 <= i < {nc}, a column of result.node_disp)"
            )
        safe = "".join(c if c.isalnum() or c in "_-" else "_" for c in str(label))
        out[safe] = i
    return out


def _speed_m_s(params: dict) -> float | None:
    for key, fac in (("speed_m_s", 1.0), ("speed", 1.0), ("speed_kmh", _KMH)):
        if key in params and params[key] is not None:
            return float(params[key]) * fac
    return None


def _auto_road(params: dict, speed):
    """The run's road from ``params["road_spec"]`` (written by ``contactsim simulate``), or
    None (flat strip) with a note saying why."""
    spec = params.get("road_spec")
    if not spec:
        other = params.get("road")
        if other is not None and str(other) != "flat":
            return None, (
                f"result.params has road {str(other)[:60]!r} but no road_spec to re-create it: "
                "flat strip shown; pass road= (a Road, spec or h(xi, y)) to draw it"
            )
        return None, None
    if speed is None:
        return None, None
    if str(spec) == "flat":
        return None, None
    try:
        from ..roads import road_from_spec

        return road_from_spec(str(spec)), None
    except (ImportError, ValueError, OSError) as exc:
        return None, f"road {spec!r} not re-created for the strip ({exc}); flat strip shown"


def _road_height_fn(road):
    """A vectorised ``h(xi, y) -> z`` (m) from a callable or an object with a height method."""
    if road is None:
        return None
    for name in ("height", "heights", "height_at", "__call__"):
        fn = getattr(road, name, None)
        if callable(fn):
            return fn
    raise ValueError(
        f"road ({type(road).__name__}) is neither callable as h(xi, y) -> z in metres nor has "
        "a .height(xi, y) method"
    )


# ----------------------------------------------------------------------------- geometry
def _grid_triangles(nx: int, ny: int) -> np.ndarray:
    i, j = np.meshgrid(np.arange(nx - 1), np.arange(ny - 1), indexing="ij")
    a = (i * ny + j).ravel()
    b = a + ny
    tri = np.concatenate([np.stack([a, b, a + 1], 1), np.stack([a + 1, b, b + 1], 1)])
    return tri.astype(np.uint32)


def _strip_grid(node_xy: np.ndarray, nx_max: int = 160, ny_max: int = 24):
    """(x, y) vertex grid of the road strip: the patch bounding box plus a margin."""
    x, y = node_xy[:, 0], node_xy[:, 1]
    lx = max(float(np.ptp(x)), 0.02)
    ly = max(float(np.ptp(y)), 0.02)
    ux = np.unique(np.round(x, 6))
    dx = float(np.median(np.diff(ux))) if ux.size > 1 else lx / 20
    x0, x1 = float(x.min()) - 0.5 * lx, float(x.max()) + 0.5 * lx
    y0, y1 = float(y.min()) - 0.15 * ly, float(y.max()) + 0.15 * ly
    nx = int(min(nx_max, max(8, math.ceil((x1 - x0) / max(dx, 1e-6)) + 1)))
    uy = np.unique(np.round(y, 6))
    ny = int(min(ny_max, max(2, uy.size + 2)))
    gx, gy = np.meshgrid(np.linspace(x0, x1, nx), np.linspace(y0, y1, ny), indexing="ij")
    return gx.ravel(), gy.ravel(), nx, ny


def _tyre_parts(tyre):
    """(positions_static, positions_ref, theta_ref, candidate ids, contact ids, contact areas,
    road_z) of a ModalBasis or RollingModel."""
    if hasattr(tyre, "modes") and hasattr(tyre, "section"):  # ModalBasis
        nodes = np.asarray(tyre.nodes, float)
        ref = np.asarray(tyre.nodes_ref, float)
        th = np.asarray(tyre.theta_ref, float)
        cn = None if tyre.contact_nodes is None else np.asarray(tyre.contact_nodes, int)
        if cn is not None and cn.size:
            tread_lines = np.unique(np.asarray(tyre.section)[cn])
            cand = np.flatnonzero(np.isin(np.asarray(tyre.section), tread_lines))
        else:
            r = np.hypot(ref[:, 0], ref[:, 2])
            cand = np.flatnonzero(r >= r.max() - 2e-3)
        area = None if tyre.contact_area is None else np.asarray(tyre.contact_area, float)
        return nodes, ref, th, cand, cn, area, tyre.road_z
    if hasattr(tyre, "phi") and hasattr(tyre, "positions"):  # RollingModel
        pos = np.asarray(tyre.positions, float)
        ref = np.asarray(getattr(tyre, "positions_ref", pos), float)
        th = np.asarray(tyre.theta_ref, float)
        cand = np.arange(len(pos))
        ci = getattr(tyre, "contact_index", None)
        cn = None if ci is None else np.asarray(ci, int)
        area = getattr(tyre, "contact_area", None)
        area = None if area is None else np.asarray(area, float)
        return pos, ref, th, cand, cn, area, getattr(tyre, "road_z", None)
    raise ValueError(
        f"tyre must be a ModalBasis or a RollingModel (or a RollingTyre), got {type(tyre).__name__}"
    )


def _match(points_xy: np.ndarray, targets_xy: np.ndarray, what: str, tol: float) -> np.ndarray:
    from scipy.spatial import cKDTree

    d, idx = cKDTree(targets_xy).query(points_xy)
    if np.any(d > tol):
        k = int(np.argmax(d))
        raise ValueError(
            f"the result's contact node {k} at (x, y) = {tuple(np.round(points_xy[k], 4))} m "
            f"has no {what} within {tol * 1e3:.2f} mm (nearest {d[k] * 1e3:.2f} mm): the "
            "tyre does not belong to this result"
        )
    return idx


def _tributary_arc(th_line: np.ndarray, th_nodes: np.ndarray) -> np.ndarray:
    """Half the angular gap between each node's neighbours on its tread line, rad.

    ``th_line`` are the angles of the line's nodes, ``th_nodes`` those of the nodes asked
    about (members of the line); the line wraps around.
    """
    u = np.unique(np.round(np.angle(np.exp(1j * np.asarray(th_line, float))), 9))
    if u.size < 3:
        return np.zeros(len(th_nodes))
    x = np.round(np.angle(np.exp(1j * np.asarray(th_nodes, float))), 9)
    k = np.clip(np.searchsorted(u, x), 0, u.size - 1)
    ext = np.concatenate([u[-1:] - 2 * np.pi, u, u[:1] + 2 * np.pi])
    return 0.5 * (ext[k + 2] - ext[k])


def _tyre_mesh(tyre, node_xy: np.ndarray, window: float):
    """Tread mesh near the contact zone and the link from result contact nodes to it.

    Returns (vertices (nv, 3), triangles (ntri, 3), vertex rows of each result contact node
    (nc, r), tributary area of each result contact node (nc,) or None, road_z). A tyre with
    a single tread line (an in-plane ring) is extruded across its tread width (contact
    area / spacing), r = 2; otherwise r = 1.
    """
    from scipy.spatial import Delaunay

    pos, ref, th, cand, cn, area, road_z = _tyre_parts(tyre)
    wrapped = np.abs(np.angle(np.exp(1j * th)))
    bottom = cand[pos[cand, 2] < 0.5 * (pos[:, 2].min() + pos[:, 2].max())]
    ux = np.unique(np.round(node_xy[:, 0], 6))
    spacing = float(np.median(np.diff(ux))) if ux.size > 1 else 0.01
    tol = max(1e-3, 0.45 * spacing)
    # the window always covers the result's contact nodes (plus 1.5 node spacings)
    hit = bottom[_match(node_xy, pos[bottom][:, :2], "tread node", tol)]
    uth = np.unique(np.round(th[bottom], 9))
    dth = float(np.median(np.diff(uth))) if uth.size > 1 else 0.0
    window = max(window, float(wrapped[hit].max()) + 1.5 * dth)
    keep = cand[wrapped[cand] <= window]
    if len(keep) < 2:
        raise ValueError("fewer than 2 tread nodes near the contact zone: cannot mesh")
    vert_of_node = _match(node_xy, pos[keep][:, :2], "tread node", tol)[:, None]
    node_area = None
    node_arc = None
    if cn is not None and area is not None and len(area) == len(cn):
        j = _match(node_xy, pos[cn][:, :2], "contact node", tol)
        node_area = area[j]
        node_arc = _tributary_arc(th[cand], th[cn[j]])
    radius = float(np.median(np.hypot(ref[keep, 0], ref[keep, 2])))
    u = radius * np.angle(np.exp(1j * th[keep]))
    verts = pos[keep]
    if np.ptp(ref[keep, 1]) < 1e-6:  # one line: extrude across the tread width
        order = np.argsort(u)
        # each contact node's own arc: a refined contact zone is finer than the bottom half
        width = (
            float(np.median(node_area / (radius * node_arc)))
            if node_area is not None and np.all(node_arc > 0)
            else 0.1 * radius
        )
        n = len(keep)
        rank = np.empty(n, dtype=int)
        rank[order] = np.arange(n)
        verts = np.concatenate([verts[order], verts[order]])
        verts[:n, 1] -= width / 2
        verts[n:, 1] += width / 2
        a = np.arange(n - 1)
        tri = np.concatenate(
            [np.stack([a, a + 1, a + n], 1), np.stack([a + 1, a + n + 1, a + n], 1)]
        )
        r = rank[vert_of_node[:, 0]]
        return verts, tri.astype(np.uint32), np.stack([r, r + n], 1), node_area, road_z
    uv = np.column_stack([u, ref[keep, 1]])
    tri = Delaunay(uv).simplices
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    le = np.linalg.norm(uv[e[:, 0]] - uv[e[:, 1]], axis=1).reshape(3, -1).max(axis=0)
    good = le <= 3.0 * np.median(le)
    return verts, tri[good].astype(np.uint32), vert_of_node, node_area, road_z


# ----------------------------------------------------------------------------- campbell
def campbell_data(
    tyre,
    speeds_kmh=(0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0),
    *,
    n_modes: int = 30,
    rolling_radius: float | None = None,
    **tyre_kw,
):
    """Lowest Eulerian eigenfrequencies vs speed (a Campbell diagram's data).

    Parameters
    ----------
    tyre : RollingModel, ModalBasis or RollingTyre
        The tyre (a ModalBasis is reduced with ``RollingModel.from_basis``).
    speeds_kmh : sequence of float
        Travel speeds, km/h.
    n_modes : int
        How many of the lowest eigenfrequencies to keep per speed.
    rolling_radius : float, optional
        m; default the model's rolling radius.
    **tyre_kw
        Passed to ``RollingTyre`` (alpha 1/s, beta s, damping_form, ...); for a
        RollingTyre its own alpha, beta, zeta and damping_form are the defaults.

    Returns
    -------
    speeds_kmh : (ns,) array of the speeds that worked
    freqs_hz : (ns, n_modes) array, Hz, ascending per row (NaN pads missing modes)
    notes : list of str, one per speed skipped for unstable poles
    """
    from ..rolling import RollingModel, campbell

    model = getattr(tyre, "model", tyre)
    if model is not tyre:  # a RollingTyre: keep its damping, not the defaults
        for k in ("alpha", "beta", "zeta", "damping_form"):
            if hasattr(tyre, k):
                tyre_kw.setdefault(k, getattr(tyre, k))
    if not hasattr(model, "G1"):
        model = RollingModel.from_basis(model, nodes="contact")  # rows do not matter here
    d = campbell(
        model,
        np.asarray(speeds_kmh, dtype=float),
        n_freq=n_modes,
        rolling_radius=rolling_radius,
        skip_unstable=True,
        **tyre_kw,
    )
    ok = np.asarray(d["speeds_kmh"], dtype=float)
    rows = np.full((len(ok), n_modes), np.nan)
    w = min(n_modes, d["frequencies_hz"].shape[1]) if len(ok) else 0
    rows[:, :w] = d["frequencies_hz"][:, :w]
    return ok, rows, list(d["notes"])


# ----------------------------------------------------------------------------- logging
def _recording(path, spawn: bool, recording, app_id: str, blueprint):
    import rerun as rr

    from ._viewer import display_available, no_display_message

    if recording is None and path is None and not spawn:
        raise ValueError(
            "nowhere to log: give a path (.rrd file), spawn=True (live viewer) or an open "
            "rerun.RecordingStream as recording="
        )
    if recording is not None:
        rec = recording
    else:
        rec = rr.RecordingStream(app_id)
    if spawn and not display_available():
        raise RuntimeError(no_display_message(path))
    sinks = []
    if path is not None:
        sinks.append(rr.FileSink(str(path)))
    if spawn:
        rec.spawn(connect=False)
        sinks.append(rr.GrpcSink())
    if sinks:
        rec.set_sinks(*sinks)
    if blueprint is not None:
        rec.send_blueprint(blueprint)
    return rec


def _info_markdown(a, stats: LogStats, speed, tyre_name: str) -> str:
    p = a["params"]
    lines = [
        "# contactsim run",
        "",
        f"- steps: {stats.n_steps}, t = {a['t'][0]:.6g} ... {a['t'][-1]:.6g} s",
        f"- 3D frames: {stats.n_frames} (every {stats.stride} steps)",
        f"- contact nodes: {a['node_xy'].shape[0]}",
    ]
    if speed is not None:
        lines.append(f"- speed: {speed:.4g} m/s = {speed * 3.6:.4g} km/h")
    if tyre_name:
        lines.append(f"- tyre: {tyre_name}")
    unit = "Pa" if stats.colour_quantity == "pressure_Pa" else "N"
    q = "contact pressure" if unit == "Pa" else "node force"
    lo, hi = stats.colour_range
    lines += [
        f"- colours: {q}, {lo:.4g} (purple) ... {hi:.4g} {unit} (yellow); grey = no contact",
        f"- arrows: {stats.arrow_scale:.4g} m per N, pointing up (road on tyre)",
        "- units: forces N, positions and displacements m, area m^2, time s",
        "",
        "## parameters",
        "",
    ]
    lines += [f"- `{k}`: {v}" for k, v in sorted(p.items(), key=lambda kv: str(kv[0]))]
    if stats.notes:
        lines += ["", "## notes", ""] + [f"- {n}" for n in stats.notes]
    return "\n".join(lines)


def log_result(
    result,
    path: str | os.PathLike | None = None,
    *,
    spawn: bool = False,
    recording=None,
    frame_rate: float | None = 1000.0,
    decimate: int | None = None,
    max_frames: int | None = 2000,
    tyre=None,
    road="auto",
    nodes=None,
    disp_scale: float = 1.0,
    window_deg: float = 12.0,
    campbell_speeds_kmh=(0.0, 20.0, 40.0, 60.0, 80.0, 100.0, 120.0),
    campbell_modes: int = 30,
    app_id: str = "contactsim",
    blueprint: bool = True,
    progress: bool = False,
) -> LogStats:
    """Log a contact simulation to Rerun: an .rrd file, a spawned viewer, or both.

    The entities are listed in this module's docstring (``contactsim.viz._rerun``).

    Parameters
    ----------
    result : SimulationResult
        Needs ``t`` (nt,) s, ``node_force`` (nt, nc) N, ``node_disp`` (nt, nc) m,
        ``total_force`` (nt,) N, ``centroid`` (nt, 2) m, ``contact_area`` (nt,) m^2,
        ``node_xy`` (nc, 2) m, ``node_z`` (nc,) m and ``params`` (dict; ``speed_m_s`` or
        ``speed_kmh``, ``xi0_m`` and ``road_z`` are read when present).
    path : str or Path, optional
        Write an .rrd file here (no viewer needed).
    spawn : bool
        Stream to a newly spawned native viewer (needs a display; RuntimeError otherwise).
    recording : rerun.RecordingStream, optional
        Log into this stream instead of a new one (its sinks are kept unless ``path`` or
        ``spawn`` are given).
    frame_rate : float or None
        3D frames per second of *simulated* time, Hz (default 1000: every 10th step at
        dt = 1e-4 s); None logs every step.
    decimate : int, optional
        Explicit stride between 3D frames, steps (overrides ``frame_rate``).
    max_frames : int or None
        Cap on the number of 3D frames (default 2000).
    tyre : RollingModel, ModalBasis or RollingTyre, optional
        Adds ``/tyre/surface`` (pressure from its tributary contact areas) and the Campbell
        data. Its contact nodes must coincide in (x, y) with ``result.node_xy``.
    road : contactsim.roads.Road, spec str, callable, "auto" or None
        Road heights ``h(xi, y)`` in m (``Road.height``, a spec for ``road_from_spec``, or
        any callable), at road coordinate ``xi = x + V t + xi0`` clipped to the road's
        ``xi_range``. ``"auto"`` (default) re-creates ``result.params["road_spec"]`` when
        present; None (or no spec) shows the flat plane ``road_z``.
    nodes : sequence of int or dict, optional
        Contact-node indices (columns of ``node_disp``) for displacement series, or a
        {label: index} dict; default centre, leading, trailing and lateral nodes.
    disp_scale : float
        Exaggeration of the displacement of ``/tyre/surface`` (1 = true scale).
    window_deg : float
        Half-angle of the tread shown around the contact centre, degrees.
    campbell_speeds_kmh : sequence of float or None
        Speeds of the eigenfrequency-vs-speed panel, km/h; None or empty skips it.
    campbell_modes : int
        Number of lowest eigenfrequencies in the panel.
    app_id : str
        Rerun application id.
    blueprint : bool
        Send the default blueprint (:func:`contactsim.viz.default_blueprint`).
    progress : bool
        Show a tqdm bar (stderr) over the logging stages.

    Returns
    -------
    LogStats
    """
    import rerun as rr

    t0 = time.perf_counter()
    a = _arrays(result)
    t = a["t"]
    nt, nc = a["node_force"].shape
    if not disp_scale > 0 or not np.isfinite(disp_scale):
        raise ValueError(f"disp_scale must be a finite factor > 0, got {disp_scale}")
    idx, stride = frame_indices(t, frame_rate, decimate, max_frames)
    labels = _node_labels(nodes, nc, a["node_xy"])
    params = a["params"]
    speed = _speed_m_s(params)
    auto_note = None
    if isinstance(road, str) and road == "auto":
        road, auto_note = _auto_road(params, speed)
    elif isinstance(road, str):
        from ..roads import road_from_spec

        road = road_from_spec(road)
    hfun = _road_height_fn(road)
    if hfun is not None and speed is None:
        raise ValueError(
            "a road was given but result.params has no speed ('speed_m_s' or 'speed_kmh'), "
            "so the road under the patch cannot be placed"
        )
    stats = LogStats(
        path=Path(path) if path is not None else None,
        n_steps=nt,
        n_frames=len(idx),
        stride=stride,
        displacement_nodes=labels,
    )

    if auto_note:
        stats.notes.append(auto_note)
    # tyre geometry first: it decides pressure vs force colouring and the blueprint
    mesh = None
    road_z = params.get("road_z")
    tyre_model = getattr(tyre, "model", tyre) if tyre is not None else None
    if tyre_model is not None:
        mesh = _tyre_mesh(tyre_model, a["node_xy"], math.radians(window_deg))
        if road_z is None:
            road_z = mesh[4]
    if road_z is None:
        road_z = float(np.min(a["node_z"])) if nc else 0.0
        stats.notes.append("road_z not in result.params: the flat strip sits at min(node_z)")
    road_z = float(road_z)

    # the result's own tributary areas first (a SimulationResult has them), else the tyre's
    node_area = a["node_area"]
    if node_area is None or node_area.shape != (nc,) or not np.all(node_area > 0):
        node_area = mesh[3] if mesh is not None else None
    f = a["node_force"]
    if node_area is not None and np.all(node_area > 0):
        q = f / node_area
        stats.colour_quantity = "pressure_Pa"
    else:
        q = f
    qf = q[idx]
    pos_q = qf[qf > 0]
    hi = float(np.percentile(pos_q, 99.0)) if pos_q.size else 1.0
    stats.colour_range = (0.0, hi)
    fmax = float(np.max(f)) if f.size and np.max(f) > 0 else 1.0
    extent = max(float(np.ptp(a["node_xy"][:, 0])) if nc else 0.0, 0.02)
    stats.arrow_scale = 0.3 * extent / fmax

    bp = None
    campbell = None
    want_campbell = (
        tyre_model is not None and campbell_speeds_kmh is not None and len(campbell_speeds_kmh)
    )
    if want_campbell:
        tc = time.perf_counter()
        campbell = campbell_data(tyre, campbell_speeds_kmh, n_modes=campbell_modes)
        stats.campbell_seconds = time.perf_counter() - tc
        stats.notes.extend(campbell[2])
    if blueprint:
        from ._blueprint import default_blueprint

        bp = default_blueprint(
            displacement=list(labels), tyre=mesh is not None, campbell=campbell is not None
        )
    rec = _recording(path, spawn, recording, app_id, bp)

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=6, desc="rerun", unit="stage", leave=False)

    def step(msg):
        if bar is not None:
            bar.set_postfix_str(msg)
            bar.update(1)

    ents = stats.entities
    rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    time_all = [rr.TimeColumn("time", duration=t)]
    series = {
        "/forces/total": (a["total_force"], "total force [N]"),
        "/forces/centroid/x": (a["centroid"][:, 0], "centroid x [m]"),
        "/forces/centroid/y": (a["centroid"][:, 1], "centroid y [m]"),
        "/contact/area": (a["contact_area"], "contact area [m^2]"),
    }
    for label, i in labels.items():
        series[f"/displacement/{label}"] = (a["node_disp"][:, i], f"u_z {label} (node {i}) [m]")
    for ent, (vals, name) in series.items():
        rec.log(ent, rr.SeriesLines(names=name), static=True)
        rec.send_columns(ent, indexes=time_all, columns=rr.Scalars.columns(scalars=vals))
        ents.append(ent)
    step("series")

    # contact patch: points coloured by pressure/force, arrows on loaded nodes
    tf = [rr.TimeColumn("time", duration=t[idx])]
    xy = a["node_xy"]
    z = a["node_z"][None, :] + a["node_disp"][idx]
    nf = len(idx)
    pts = np.empty((nf, nc, 3), dtype=np.float32)
    pts[:, :, 0] = xy[:, 0]
    pts[:, :, 1] = xy[:, 1]
    pts[:, :, 2] = z
    col = colormap(qf, 0.0, hi)
    col[f[idx] <= 0] = GREY
    radius = 0.25 * _spacing(xy)
    rec.log("/patch/points", rr.Points3D.from_fields(radii=radius), static=True)
    rec.send_columns(
        "/patch/points",
        indexes=tf,
        columns=rr.Points3D.columns(
            positions=pts.reshape(-1, 3), colors=col.reshape(-1, 3)
        ).partition([nc] * nf),
    )
    ents.append("/patch/points")
    loaded = f[idx] > 0
    counts = loaded.sum(axis=1)
    origins = pts[loaded]
    vec = np.zeros_like(origins)
    vec[:, 2] = f[idx][loaded] * stats.arrow_scale
    rec.send_columns(
        "/patch/arrows",
        indexes=tf,
        columns=rr.Arrows3D.columns(origins=origins, vectors=vec).partition(counts),
    )
    ents.append("/patch/arrows")
    step("patch")

    # road strip
    gx, gy, mx, my = _strip_grid(xy) if nc else (np.zeros(4), np.zeros(4), 2, 2)
    tri = _grid_triangles(mx, my)
    if hfun is None:
        verts = np.column_stack([gx, gy, np.full_like(gx, road_z)]).astype(np.float32)
        rec.log(
            "/road/strip",
            rr.Mesh3D(
                vertex_positions=verts,
                triangle_indices=tri,
                vertex_colors=np.tile(GREY, (len(gx), 1)),
                albedo_factor=[150, 150, 150, 180],
            ),
            static=True,
        )
    else:
        xi0 = float(params.get("xi0_m", params.get("xi0", 0.0)) or 0.0)
        xi = gx[None, :] + speed * t[idx][:, None] + xi0
        yy = np.tile(gy, nf)
        # the strip reaches past the patch: keep it on the road's data (edges repeat)
        xi = _clip_range(xi, getattr(road, "xi_range", None))
        yy = _clip_range(yy, getattr(road, "y_range", None))
        h = np.asarray(hfun(xi.ravel(), yy), dtype=float).reshape(nf, -1)
        if not np.all(np.isfinite(h)):
            raise ValueError("the road returned NaN/Inf heights under the logged strip")
        verts = np.empty((nf, len(gx), 3), dtype=np.float32)
        verts[:, :, 0] = gx
        verts[:, :, 1] = gy
        verts[:, :, 2] = road_z + h
        hr = float(np.ptp(h)) or 1.0
        rcol = colormap(h, float(h.min()), float(h.min()) + hr)
        rec.log("/road/strip", rr.Mesh3D.from_fields(triangle_indices=tri), static=True)
        rec.send_columns(
            "/road/strip",
            indexes=tf,
            columns=rr.Mesh3D.columns(
                vertex_positions=verts.reshape(-1, 3), vertex_colors=rcol.reshape(-1, 3)
            ).partition([len(gx)] * nf),
        )
    ents.append("/road/strip")
    step("road")

    # tyre surface
    if mesh is not None:
        vpos, vtri, vnode, _, _ = mesh
        nv = len(vpos)
        vv = np.repeat(vpos[None, :, :].astype(np.float32), nf, axis=0)
        zz = (a["node_z"][None, :] + disp_scale * a["node_disp"][idx]).astype(np.float32)
        cq = colormap(qf, 0.0, hi)
        vcol = np.tile(GREY, (nf, nv, 1))
        for r in range(vnode.shape[1]):
            vv[:, vnode[:, r], 2] = zz
            vcol[:, vnode[:, r]] = cq
        rec.log("/tyre/surface", rr.Mesh3D.from_fields(triangle_indices=vtri), static=True)
        rec.send_columns(
            "/tyre/surface",
            indexes=tf,
            columns=rr.Mesh3D.columns(
                vertex_positions=vv.reshape(-1, 3), vertex_colors=vcol.reshape(-1, 3)
            ).partition([nv] * nf),
        )
        ents.append("/tyre/surface")
    step("tyre")

    if campbell is not None and len(campbell[0]):
        sp, fr, _ = campbell
        seq = np.rint(sp).astype(np.int64)
        rec.send_columns(
            "/campbell/frequencies",
            indexes=[rr.TimeColumn("speed_kmh", sequence=seq)],
            columns=rr.Scalars.columns(scalars=fr),
        )
        ents.append("/campbell/frequencies")
        from ._plots import campbell_png

        png = campbell_png(sp, fr, title=getattr(tyre_model, "name", "") or "tyre")
        rec.log(
            "/campbell/diagram", rr.EncodedImage(contents=png, media_type="image/png"), static=True
        )
        ents.append("/campbell/diagram")
    step("campbell")

    name = getattr(tyre_model, "name", "") if tyre_model is not None else ""
    rec.log(
        "/info",
        rr.TextDocument(_info_markdown(a, stats, speed, name), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )
    ents.append("/info")
    rec.flush()
    if path is not None and recording is None:
        rec.disconnect()
    step("flush")
    if bar is not None:
        bar.close()
    stats.seconds = time.perf_counter() - t0
    if stats.path is not None and stats.path.exists():
        stats.file_bytes = stats.path.stat().st_size
    return stats


def _clip_range(v: np.ndarray, rng) -> np.ndarray:
    """Clip to a (lo, hi) range whose ends may be None or infinite; None range: unchanged."""
    if rng is None:
        return v
    lo, hi = rng
    lo = -np.inf if lo is None else float(lo)
    hi = np.inf if hi is None else float(hi)
    return np.clip(v, lo, hi)


def _spacing(xy: np.ndarray) -> float:
    """Typical distance between neighbouring contact nodes, m."""
    if len(xy) < 2:
        return 0.005
    from scipy.spatial import cKDTree

    d, _ = cKDTree(xy).query(xy, k=2)
    s = float(np.median(d[:, 1]))
    return s if s > 0 else 0.005
