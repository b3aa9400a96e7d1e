"""``simulate()``: a tyre rolling over a road, step by step, in the vehicle frame.

The pipeline (CONVENTIONS section 5): Green's functions of the contact nodes as modal
factors ``(s, L, R)`` with ``g(t) = 2 Re(L diag(exp(s t)) R)``; a static contact solve on
the actual road at t = 0; then per step a predictor (everything but the unknown force),
the non-penetration LCP with ``C = C_s + C_tread``, and the update of the engine's state.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._config import DEFAULT_TREAD_MODULUS, DEFAULT_TREAD_THICKNESS, KMH
from . import _kernels as K
from ._foh import check_poles, foh_coefficients, impulse_table
from ._grid import ContactGrid, check_road_covers, default_xi0, road_heights
from ._lcp import lcp_method_code, solve_lcp
from ._tread import tread_compliance

__all__ = [
    "ContactSystem",
    "ContactSolveError",
    "ENGINES",
    "simulate",
    "contact_system",
    "static_compliance",
    "static_contact",
]

ENGINES = ("recursive", "direct", "table")
#: refuse a ``table`` larger than this many bytes unless ``history`` is given
TABLE_MEMORY_LIMIT = 2 * 1024**3


class ContactSolveError(RuntimeError):
    """The contact LCP failed at a step. ``.result`` holds the steps computed before it
    (a :class:`contactsim.results.SimulationResult`), ``.step`` and ``.residual`` say
    where and how badly."""

    def __init__(self, message: str, *, step: int, residual: float, result=None) -> None:
        super().__init__(message)
        self.step = step
        self.residual = residual
        self.result = result


@dataclass(eq=False)
class ContactSystem:
    """Everything the contact loop needs of a tyre at one speed.

    Parameters
    ----------
    poles : (m,) complex array
        One pole of each conjugate pair (and the real poles), 1/s.
    L : (nc, m) complex array
        Left factors (m/N per unit modal coordinate) so that the vertical Green's functions
        of the contact nodes are ``g(t) = 2 Re(L diag(exp(s t)) R)``, m/(N s).
    R : (m, nc) complex array
        Right factors (real poles carry their factor 1/2 here).
    grid : ContactGrid
        Contact nodes in the same order as the rows of ``L``.
    speed : float
        Travel speed V, m/s.
    spin : float
        Angular speed Omega, rad/s.
    name, provenance : str
        Labels carried into the result.
    u_offset : (nc,) array, optional
        Constant vertical displacement of the contact nodes added to the gap, m (the steady
        convective response, :mod:`contactsim.contact._convective`).
    """

    poles: np.ndarray
    L: np.ndarray
    R: np.ndarray
    grid: ContactGrid
    speed: float = 0.0
    spin: float = 0.0
    name: str = ""
    provenance: str = ""
    info: dict = field(default_factory=dict)
    u_offset: np.ndarray | None = None

    def __post_init__(self) -> None:
        self.poles = check_poles(self.poles, what=f"tyre {self.name!r}")
        m = self.poles.size
        nc = self.grid.nc
        self.L = np.ascontiguousarray(self.L, dtype=np.complex128)
        self.R = np.ascontiguousarray(self.R, dtype=np.complex128)
        if self.L.shape != (nc, m):
            raise ValueError(f"L must have shape (nc, m) = ({nc}, {m}), got {self.L.shape}")
        if self.R.shape != (m, nc):
            raise ValueError(f"R must have shape (m, nc) = ({m}, {nc}), got {self.R.shape}")
        if not (np.all(np.isfinite(self.L)) and np.all(np.isfinite(self.R))):
            raise ValueError("modal factors L, R contain NaN/Inf; rebuild the model")
        self.speed = float(self.speed)
        self.spin = float(self.spin)
        if not (math.isfinite(self.speed) and self.speed >= 0):
            raise ValueError(f"speed must be finite and >= 0 (m/s), got {self.speed}")
        if self.u_offset is not None:
            self.u_offset = np.ascontiguousarray(self.u_offset, dtype=float).ravel()
            if self.u_offset.shape != (nc,) or not np.all(np.isfinite(self.u_offset)):
                raise ValueError(f"u_offset must be ({nc},) finite m, got {self.u_offset.shape}")


def _import_rolling():
    try:
        from .. import rolling
    except ImportError as exc:  # pragma: no cover - only before the core lands
        raise ImportError(f"contactsim.rolling is needed to simulate this tyre: {exc}") from exc
    if not hasattr(rolling, "RollingTyre"):
        raise ImportError(
            "contactsim.rolling has no RollingTyre yet: pass a ContactSystem, or update "
            "contactsim (the core M-ALE module)"
        )
    return rolling


def contact_system(
    tyre, speed_kmh: float | None = None, *, steady_convective: bool = False, **tyre_kw
) -> ContactSystem:
    """The :class:`ContactSystem` of ``tyre`` at ``speed_kmh`` (km/h).

    ``tyre`` is a ``ContactSystem``, a ``RollingTyre`` (its speed is used), a
    ``RollingModel`` or ``ModalBasis`` (``speed_kmh`` required), or a tyre spec string
    resolved by ``contactsim.tyres.resolve`` ("builtin:ring", a file path, ...).
    ``tyre_kw`` go to ``RollingTyre.from_speed`` (alpha 1/s, beta s, damping_form, ...).
    ``steady_convective=True`` adds the steady convective response of the static
    deformation (beyond the paper, :mod:`contactsim.contact._convective`); it needs the
    ModalBasis (a basis or a spec that resolves to one).
    """
    if steady_convective:
        return _convective_system(tyre, speed_kmh, **tyre_kw)
    if isinstance(tyre, ContactSystem):
        if tyre_kw:
            raise ValueError(
                f"options {sorted(tyre_kw)} apply when a RollingTyre is built; this "
                "ContactSystem is already built: build it with those options"
            )
        if speed_kmh is not None and abs(speed_kmh * KMH - tyre.speed) > 1e-9 * max(
            1.0, tyre.speed
        ):
            raise ValueError(
                f"speed_kmh = {speed_kmh} does not match the ContactSystem's speed "
                f"{tyre.speed / KMH:.6g} km/h; build the system at the speed you want"
            )
        return tyre
    if isinstance(tyre, str):
        try:
            from .._models import resolve_model as resolve
        except ImportError as exc:
            raise ImportError(f"tyre specs need contactsim.tyres.resolve: {exc}") from exc
        tyre = resolve(tyre)
    if hasattr(tyre, "contact_factors"):
        if tyre_kw:
            raise ValueError(
                f"options {sorted(tyre_kw)} apply when a RollingTyre is built; this tyre "
                "is already built: set them on the RollingTyre"
            )
        if speed_kmh is not None and abs(speed_kmh * KMH - tyre.speed) > 1e-9 * max(
            1.0, abs(tyre.speed)
        ):
            raise ValueError(
                f"speed_kmh = {speed_kmh} does not match the RollingTyre's speed "
                f"{tyre.speed / KMH:.6g} km/h; pass speed_kmh=None or a model"
            )
        poles, L, R = tyre.contact_factors("z")
        model = tyre.model
        grid = ContactGrid.from_model(model)
        return ContactSystem(
            poles=poles,
            L=L,
            R=R,
            grid=grid,
            speed=float(tyre.speed),
            spin=float(tyre.spin),
            name=str(getattr(model, "name", "")),
            provenance=str(getattr(model, "provenance", "")),
        )
    rolling = _import_rolling()
    from ..basis import ModalBasis

    if isinstance(tyre, ModalBasis):
        tyre = rolling.RollingModel.from_basis(tyre, nodes="contact")
    if isinstance(tyre, rolling.RollingModel):
        if speed_kmh is None:
            raise ValueError("speed_kmh (km/h) is required to roll a model or basis")
        if not (math.isfinite(speed_kmh) and speed_kmh >= 0):
            raise ValueError(f"speed_kmh must be finite and >= 0, got {speed_kmh}")
        return contact_system(rolling.RollingTyre.from_speed(tyre, speed_kmh, **tyre_kw))
    raise TypeError(
        f"cannot simulate a {type(tyre).__name__}: pass a RollingTyre, RollingModel, "
        "ModalBasis, ContactSystem or a tyre spec such as 'builtin:ring'"
    )


def _convective_system(tyre, speed_kmh, **tyre_kw) -> ContactSystem:
    from ..basis import ModalBasis
    from ._convective import steady_convective_displacement

    if isinstance(tyre, str):
        from .._models import resolve_model as resolve

        tyre = resolve(tyre)
    if not isinstance(tyre, ModalBasis):
        raise ValueError(
            "steady_convective=True needs the ModalBasis (nodes, nodes_ref, mass, lines), "
            f"not a {type(tyre).__name__}: pass the basis or its spec"
        )
    if speed_kmh is None:
        raise ValueError("speed_kmh (km/h) is required to roll a basis")
    rolling = _import_rolling()
    model = rolling.RollingModel.from_basis(tyre, nodes="contact")
    rt = rolling.RollingTyre.from_speed(model, speed_kmh, **tyre_kw)
    system = contact_system(rt)
    system.u_offset = steady_convective_displacement(tyre, rt, system.grid.node_ids)
    return system


def static_compliance(system: ContactSystem) -> np.ndarray:
    """Steady-rolling static compliance of the contact nodes, ``-2 Re(L diag(1/s) R)``, m/N."""
    return -2.0 * np.real((system.L / system.poles) @ system.R)


def _static_solve(Cst_full, b, h0, f0, method, tol, max_iter):
    q = b - h0 - Cst_full @ f0
    return solve_lcp(Cst_full, q, method=method, tol=tol, max_iter=max_iter, f_init=f0)


def static_contact(
    system: ContactSystem,
    C_tread: np.ndarray,
    h0: np.ndarray,
    *,
    deflection: float | None = None,
    load: float | None = None,
    lcp: str = "auto",
    tol: float = 1e-12,
    max_iter: int | None = None,
    C_static: np.ndarray | None = None,
) -> tuple[np.ndarray, float, dict]:
    """Static contact solution on the road heights ``h0`` (m) under the nodes at t = 0.

    A loaded grid (``f0 != 0``) sits on its own road plane ``road_z``; an unloaded one is
    pressed on by ``deflection`` (m, beyond first touch) or ``load`` (N).

    ``C_static`` is :func:`static_compliance` of ``system`` (m/N) if the caller already has
    it (computed here otherwise).

    Returns
    -------
    f_s : (nc,) array
        Static contact forces, N.
    road_z : float
        Road plane height used, m.
    info : dict
        ``iterations``, ``residual`` (m), ``method`` of the static LCP.
    """
    grid = system.grid
    if C_static is None:
        C_static = static_compliance(system)
    Cfull = C_static + C_tread
    z = grid.z_static if system.u_offset is None else grid.z_static + system.u_offset
    first_touch = float(np.min(z - h0))
    if grid.is_loaded:
        if deflection is not None or load is not None:
            raise ValueError(
                "this tyre basis is loaded (it carries its static contact force, "
                f"{grid.f0.sum():.6g} N): deflection= and load= apply to unloaded bases only"
            )
        if grid.road_z is None:
            raise ValueError("a loaded basis must give road_z, the road plane it was loaded on")
        road_z = grid.road_z
    else:
        if deflection is None and load is None:
            raise ValueError(
                "an unloaded tyre basis needs deflection= (m) or load= (N) to press it onto "
                "the road (CLI: --deflection-mm or --load-n)"
            )
        if deflection is not None and load is not None:
            raise ValueError("give one of deflection= (m) or load= (N), not both")
        if deflection is not None:
            if not (math.isfinite(deflection) and deflection >= 0):
                raise ValueError(f"deflection must be finite and >= 0 (m), got {deflection}")
            road_z = first_touch + float(deflection)
        else:
            if not (math.isfinite(load) and load > 0):
                raise ValueError(f"load must be finite and > 0 (N), got {load}")
            road_z = _road_for_load(
                Cfull, z, grid.f0, h0, float(load), first_touch, lcp, tol, max_iter
            )
    b = z - road_z
    sol = _static_solve(Cfull, b, h0, grid.f0, lcp, tol, max_iter)
    return (
        sol.f,
        road_z,
        {"iterations": sol.iterations, "residual": sol.residual, "method": sol.method},
    )


def _road_for_load(Cfull, z, f0, h0, load, first_touch, lcp, tol, max_iter):
    from scipy.optimize import brentq

    def excess(road_z):
        sol = _static_solve(Cfull, z - road_z, h0, f0, lcp, tol, max_iter)
        return float(sol.f.sum()) - load

    d = 1e-4
    for _ in range(60):
        if excess(first_touch + d) > 0:
            break
        d *= 2.0
    else:
        raise ValueError(f"cannot reach a load of {load} N: the contact grid is too small")
    return float(brentq(excess, first_touch, first_touch + d, xtol=1e-15, rtol=1e-14))


def _as_road(road):
    if isinstance(road, str):
        try:
            from ..roads import road_from_spec
        except ImportError as exc:
            raise ImportError(f"road specs need contactsim.roads.road_from_spec: {exc}") from exc
        return road_from_spec(road)
    if not callable(getattr(road, "height", None)):
        raise TypeError(
            f"road must have a height(xi, y) method (m), got a {type(road).__name__}; "
            "use contactsim.roads or a spec such as 'flat'"
        )
    return road


def simulate(
    tyre,
    road,
    *,
    speed_kmh: float | None = None,
    duration: float,
    dt: float = 1e-4,
    engine: str = "recursive",
    tread: str = "winkler",
    tread_modulus: float = DEFAULT_TREAD_MODULUS,
    tread_thickness: float = DEFAULT_TREAD_THICKNESS,
    k_winkler: float | None = None,
    nu: float = 0.5,
    residual: np.ndarray | None = None,
    deflection: float | None = None,
    load: float | None = None,
    history: int | None = None,
    xi0: float | None = None,
    lcp: str = "auto",
    lcp_tol: float = 1e-12,
    lcp_max_iter: int | None = None,
    allow_coarse_dt: bool = False,
    chunk: int = 500,
    progress: Callable[[int, int], None] | None = None,
    steady_convective: bool = False,
    **tyre_kw,
):
    """Roll a tyre over a road and solve the contact at every time step.

    Parameters
    ----------
    tyre : RollingTyre, RollingModel, ModalBasis, ContactSystem or str
        The tyre (see :func:`contact_system`); a spec string such as "builtin:ring".
    road : object with ``height(xi, y)`` (m) and ``xi_range`` (m), or a road spec string
        The road surface, heights positive up in m.
    speed_kmh : float, optional
        Travel speed, km/h (required unless ``tyre`` is already at a speed).
    duration : float
        Simulated time, s.
    dt : float
        Time step, s (default 1e-4). Must satisfy ``V dt <= contact grid spacing`` unless
        ``allow_coarse_dt``.
    engine : {"recursive", "direct", "table"}
        ``recursive`` (default): exact FOH recursion of the modal states. ``direct``:
        convolution of the force history with Eq. (26) evaluated on demand. ``table``:
        convolution with a precomputed Green's function table. With the full history the
        three agree to round-off.
    tread : {"winkler", "halfspace", "layer", "none"}
        Local tread compliance (:mod:`contactsim.contact._tread`).
    tread_modulus, tread_thickness : float
        Tread rubber modulus (Pa, default 5 MPa) and thickness (m, default 8 mm).
    k_winkler : float, optional
        Winkler modulus (N/m^3), default ``tread_modulus / tread_thickness`` = 6.25e8.
    nu : float
        Poisson's ratio of the half-space / layer tread.
    residual : (nc, nc) array, optional
        Residual static flexibility of the truncated modes on the contact nodes, m/N.
    deflection, load : float, optional
        For an unloaded basis: press it onto the road by ``deflection`` (m, beyond first
        touch at t = 0) or to a static ``load`` (N).
    history : int, optional
        Convolution length (steps) of ``direct``/``table``; default the whole run.
    xi0 : float, optional
        Road coordinate offset, m; default puts the trailing node on the road's start.
    lcp : {"auto", "bpp", "pgs"}
        Contact solver (:mod:`contactsim.contact._lcp`).
    lcp_tol, lcp_max_iter : float, int
        LCP relative tolerance and iteration cap.
    allow_coarse_dt : bool
        Knowingly allow ``V dt`` larger than the contact grid spacing.
    chunk : int
        Steps per compiled call (road heights are sampled per chunk: bounded memory).
    progress : callable(done, total), optional
        Called after each chunk with the number of steps done and the total.
    steady_convective : bool
        Add the steady convective load of the static deformation (beyond the paper; off by
        default): with damping it moves the pressure centroid forward even on a flat road.
        Needs a ModalBasis (or a spec resolving to one).
    **tyre_kw
        Options for building a ``RollingTyre`` (alpha 1/s, beta s, damping_form, ...).

    Returns
    -------
    SimulationResult
        ``result.interrupted`` is True when Ctrl-C stopped the run (the steps computed
        before it are kept).

    Raises
    ------
    ContactSolveError
        When the LCP fails; its ``.result`` holds the steps computed before the failure.
    """
    from ..results import SimulationResult

    t_start = time.perf_counter()
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}: use one of {', '.join(ENGINES)}")
    for name, v in (("duration", duration), ("dt", dt)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite positive time in s, got {v!r}")
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk must be a positive number of steps, got {chunk!r}")
    nsteps = int(round(duration / dt))
    if nsteps < 1:
        raise ValueError(f"duration {duration} s is shorter than one step dt = {dt} s")
    system = contact_system(tyre, speed_kmh, steady_convective=steady_convective, **tyre_kw)
    road = _as_road(road)
    grid = system.grid
    nc, m = grid.nc, system.poles.size
    V = system.speed
    duration = nsteps * dt
    if V * dt > grid.spacing * (1 + 1e-9) and not allow_coarse_dt:
        raise ValueError(
            f"dt = {dt:g} s is too coarse for the road: at V = {V:.4g} m/s the road moves "
            f"{V * dt * 1e3:.4g} mm per step, more than the contact grid spacing "
            f"{grid.spacing * 1e3:.4g} mm; use dt <= {grid.spacing / V:.3g} s, or pass "
            "allow_coarse_dt=True (--allow-coarse-dt) to accept skipped road samples"
        )
    if xi0 is None:
        xi0 = default_xi0(road, grid)
    check_road_covers(road, grid, V, duration, float(xi0))

    Ct = tread_compliance(
        grid,
        tread,
        modulus=tread_modulus,
        thickness=tread_thickness,
        k_winkler=k_winkler,
        nu=nu,
        residual=residual,
    )
    h0 = road_heights(road, grid, np.array([0.0]), V, xi0)[0]
    Cst = static_compliance(system)
    f_s, road_z, sinfo = static_contact(
        system,
        Ct,
        h0,
        deflection=deflection,
        load=load,
        lcp="bpp",
        tol=lcp_tol,
        C_static=Cst,
    )
    f0 = grid.f0
    df_s = f_s - f0
    u_s = Cst @ df_s

    E, c0, c1 = foh_coefficients(system.poles, dt)
    L, R = system.L, system.R
    Cs = np.ascontiguousarray(2.0 * np.real((L * c1) @ R))
    C = np.ascontiguousarray(Cs + Ct)
    if np.any(np.diag(C) <= 0):
        raise ValueError(
            "the contact compliance C_s + C_tread has a non-positive diagonal: with "
            "tread='none' the structure alone has almost no instantaneous compliance; use a "
            "tread model or a residual flexibility"
        )
    code, method_name = lcp_method_code(lcp, C)
    max_iter = lcp_max_iter or (2 * nc + 50 if code == K.BPP else 100 * nc + 1000)
    u_off = np.zeros(nc) if system.u_offset is None else system.u_offset
    b = np.ascontiguousarray(grid.z_static + u_off - road_z)
    Cf0 = C @ f0

    nt = nsteps + 1
    t = np.arange(nt) * dt
    F = np.zeros((nt, nc))
    U = np.zeros((nt, nc))
    RES = np.zeros(nt)
    IT = np.zeros(nt, dtype=np.int64)
    F[0], U[0], RES[0], IT[0] = f_s, u_s, sinfo["residual"], sinfo["iterations"]

    f = f_s.copy()
    act = f > 0
    cidx = np.zeros(nc, np.int64)
    cn = np.array([-1, 0, 0, 0, 0], np.int64)
    cinv = np.zeros((nc, nc))
    prog = np.array([0], np.int64)
    Lr, Li = np.ascontiguousarray(L.real), np.ascontiguousarray(L.imag)
    Rr, Ri = np.ascontiguousarray(R.real), np.ascontiguousarray(R.imag)
    hist_len = nsteps if history is None else int(history)
    if engine != "recursive":
        if hist_len < 1:
            raise ValueError(f"history must be >= 1 step, got {history}")
        hist = np.zeros((hist_len, nc))
        ubase = u_s - Cs @ df_s
    if engine == "recursive":
        z0 = -(R @ df_s) / system.poles
        zr, zi = np.ascontiguousarray(z0.real), np.ascontiguousarray(z0.imag)
        rdf = R @ df_s
        rdr, rdi = np.ascontiguousarray(rdf.real), np.ascontiguousarray(rdf.imag)
        state_args = (E, c0, c1, Lr, Li, Rr, Ri, zr, zi, rdr, rdi)
        kernel = K._run_recursive
    elif engine == "table":
        need = 8 * (hist_len + 1) * nc * nc
        if need > TABLE_MEMORY_LIMIT:
            raise ValueError(
                f"the table engine would store {need / 1024**3:.1f} GiB "
                f"({hist_len + 1} lags x {nc}^2): pass history= (steps) or use the "
                "recursive engine"
            )
        H = np.ascontiguousarray(impulse_table(L, R, system.poles, dt, hist_len))
        state_args = (H, hist, ubase, df_s)
        kernel = K._run_table
    else:
        bw = c0 + c1 * E
        state_args = (system.poles, bw, float(dt), Lr, Li, Rr, Ri, hist, ubase, df_s)
        kernel = K._run_direct

    ctd = np.ascontiguousarray(np.diag(Ct))
    ct_diag = bool(np.count_nonzero(Ct - np.diag(ctd)) == 0)
    common = (
        b,
        Cf0,
        C,
        np.ascontiguousarray(np.diag(C)),
        Cs,
        ctd,
        ct_diag,
        f0,
        f,
        act,
        cidx,
        cn,
        cinv,
        code,
        float(lcp_tol),
        int(max_iter),
        F,
        U,
        RES,
        IT,
        prog,
    )
    params = {
        "speed_kmh": V / KMH,
        "speed": V,
        "spin": system.spin,
        "dt": float(dt),
        "duration": float(duration),
        "engine": engine,
        "history": int(hist_len) if engine != "recursive" else 0,
        "tyre": system.name,
        "tyre_provenance": system.provenance,
        "road": str(getattr(road, "name", type(road).__name__)),
        "tread": tread,
        "tread_modulus": float(tread_modulus),
        "tread_thickness": float(tread_thickness),
        "k_winkler": float(tread_modulus / tread_thickness if k_winkler is None else k_winkler),
        "nu": float(nu),
        "residual_flexibility": residual is not None,
        "deflection": float("nan") if deflection is None else float(deflection),
        "load": float("nan") if load is None else float(load),
        "road_z": float(road_z),
        "xi0": float(xi0),
        "lcp": method_name,
        "lcp_tol": float(lcp_tol),
        "lcp_max_iter": int(max_iter),
        "n_modes": int(m),
        "n_contact": int(nc),
        "loaded_basis": bool(grid.is_loaded),
        "allow_coarse_dt": bool(allow_coarse_dt),
        "steady_convective": system.u_offset is not None,
    }

    def build(n_rows: int, interrupted: bool = False):
        params["runtime_s"] = time.perf_counter() - t_start
        params["interrupted"] = interrupted
        params["steps"] = n_rows - 1
        return SimulationResult.from_arrays(
            t=t[:n_rows],
            node_force=F[:n_rows],
            node_disp=U[:n_rows] + u_off,
            residual=RES[:n_rows],
            iterations=IT[:n_rows],
            node_xy=grid.xy,
            node_z=grid.z_static,
            node_area=grid.area,
            node_ids=grid.node_ids,
            f0=f0,
            static_disp=u_s + u_off,
            params=dict(params),
        )

    n = 1
    try:
        while n < nt:
            n1 = min(nt, n + chunk)
            heights = road_heights(road, grid, t[n:n1], V, xi0)
            status = kernel(n, n1, heights, *state_args, *common)
            if status:
                part = build(int(status))
                raise ContactSolveError(
                    f"contact LCP ({method_name}) failed at step {status} (t = "
                    f"{status * dt:.6g} s): residual {RES[status]:.3e} m after "
                    f"{abs(int(IT[status]))} iterations (tol {lcp_tol:g} relative); the static "
                    f"start and the {status - 1} steps after it are in this error's .result. "
                    "Try lcp='bpp', a larger lcp_max_iter or a looser lcp_tol",
                    step=int(status),
                    residual=float(RES[status]),
                    result=part,
                )
            n = n1
            if progress is not None:
                progress(n - 1, nsteps)
    except KeyboardInterrupt:
        return build(int(prog[0]) + 1 if prog[0] > 0 else 1, interrupted=True)
    return build(nt)
