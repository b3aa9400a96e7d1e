"""Time stepping of the texture-resolving fine-grid contact (issue 16, docs/fine-grid.md).

The structure stays on the FE contact nodes: the modal state ``z`` (FOH recursion, as the
``recursive`` engine), the step compliance ``C_fe = 2 Re(L diag(c1) R) + C_res`` and the
static one ``-2 Re(L diag(1/s) R) + C_res`` (nc x nc). The fine grid sees them through the
interpolation ``W`` (:mod:`._fine_grid`): displacements ``W u_fe``, forces ``W^T f``.
In series a tread layer of the sub-node rubber on the grid (:class:`._fft_layer.FFTLayer`).
Each step solves the LCP of the fine grid matrix-free (:func:`._fine_lcp.pcg_lcp`,
``solver="pcg"``) or, for comparison on grids of a few thousand nodes, with the dense
block-pivoting solver on the explicitly formed ``C`` (``solver="dense"``).

Gap of fine node i: ``w_i = z_i - road_z + (W u_fe)_i + (C_layer f)_i - h_i`` with
``u_fe = ubar + C_fe (W^T f - f0)`` (``f0``: the FE basis' static force). The static start
moves the road plane until the fine grid carries the model's static load on the road
under the patch at t = 0. Fixed axle only.

Each step's LCP starts from the last step's forces carried with the road: the road moves
``V dt`` towards -x in this frame and the contact spots sit on its asperities, so the
warm start is the last forces taken at ``x + V dt`` (:meth:`FineGrid.shift_x`). The LCP and
its solution are the same as from the unshifted forces (the stopping rule decides); at
1 mm on builtin:fe3d (80 km/h, dt 4.95e-5 s) it takes 26.0 instead of 30.2 CG iterations.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .._config import DEFAULT_TREAD_MODULUS, KMH
from . import _kernels as K
from ._fft_layer import FFTLayer
from ._fine_grid import FineGrid, fine_grid
from ._fine_lcp import FineOperator, pcg_lcp
from ._foh import foh_coefficients
from ._grid import check_road_covers, default_xi0
from ._lcp import lcp_groups, lcp_method_code
from ._static import static_compliance
from ._system import contact_system
from ._tread import resolve_residual

__all__ = ["FineResult", "FineRun", "prepare_fine", "simulate_fine", "SOLVERS"]

#: LCP solvers of the fine grid
SOLVERS = ("pcg", "dense")


@dataclass(eq=False)
class FineResult:
    """Result of a fine-grid run.

    Attributes
    ----------
    t : (nt,) array
        Times, s (row 0 is the static start).
    total_force : (nt,) array
        Sum of the contact forces, N.
    n_active : (nt,) int array
        Grid nodes in contact per step.
    iterations : (nt,) int array
        LCP iterations per step (CG iterations for ``pcg``, pivoting ones for ``dense``).
    residual : (nt,) array
        Natural residual of each LCP, m.
    grid : FineGrid
        The contact grid.
    road_z : float
        Road plane of the static start, m.
    node_force : (nt, n) array or None
        Forces on the grid (only with ``keep_forces=True``), N.
    frame_index : (nf,) int array or None
        Steps whose grid forces are kept in ``frame_force`` (``execute(frame_every=k)``:
        every k-th step and the last one).
    frame_force : (nf, n) array or None
        Grid forces at those steps, N.
    params : dict
        Options and set-up numbers (``setup_s``, ``loop_s``, ``ms_per_step``, ...).
    """

    t: np.ndarray
    total_force: np.ndarray
    n_active: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    grid: FineGrid
    road_z: float
    node_force: np.ndarray | None = None
    frame_index: np.ndarray | None = None
    frame_force: np.ndarray | None = None
    params: dict = field(default_factory=dict)

    @property
    def n_steps(self) -> int:
        """Time steps computed after the static start."""
        return int(self.t.size - 1)

    @property
    def interrupted(self) -> bool:
        """True when the run was stopped (SIGINT/SIGTERM) before its last step."""
        return bool(self.params.get("interrupted", False))

    def save(self, path) -> None:
        """Write the result to HDF5: the arrays (``t``, ``total_force``, ``n_active``,
        ``iterations``, ``residual``, ``node_xy``, ``node_force`` when kept) and ``params``
        as attributes (SI units: s, N, m)."""
        import h5py

        with h5py.File(path, "w") as h:
            for name in ("t", "total_force", "n_active", "iterations", "residual"):
                h[name] = getattr(self, name)
            h["node_xy"] = self.grid.xy
            for name in ("node_force", "frame_index", "frame_force"):
                if getattr(self, name) is not None:
                    h[name] = getattr(self, name)
            h.attrs["grid_spacing_m"] = self.grid.spacing
            for k, v in self.params.items():
                if v is not None:
                    h.attrs[k] = v


def _heights(road, xy: np.ndarray, t: float, speed: float, xi0: float) -> np.ndarray:
    h = np.asarray(road.height(xy[:, 0] + speed * t + xi0, xy[:, 1]), dtype=float)
    h = np.broadcast_to(h, (xy.shape[0],))
    if not np.all(np.isfinite(h)):
        raise ValueError(f"road height is NaN/Inf under the fine grid at t = {t:.6g} s")
    return h


class _Solver:
    """One LCP solver bound to an operator (pcg matrix-free, or dense pivoting)."""

    def __init__(
        self,
        op: FineOperator,
        kind: str,
        tol: float,
        max_iter: int | None,
        precondition: bool = False,
    ):
        self.op, self.kind, self.tol = op, kind, float(tol)
        self.precondition = bool(precondition)
        self.max_iter = 5000 if max_iter is None else int(max_iter)
        self.groups = None
        if kind == "dense":
            # the dense engine's own LCP path: the compiled solver with its cached
            # principal inverse carried from step to step (lcp="auto")
            C = np.ascontiguousarray(op.dense())
            self.code, _ = lcp_method_code("auto", C)
            self.C = C

    def __call__(self, q: np.ndarray, f: np.ndarray):
        if self.kind == "dense":
            if self.groups is None:
                self.groups = lcp_groups(self.C, self.code, self.tol, None, f.copy())
            args, ls = self.groups
            it, res = K._lcp(args, np.ascontiguousarray(q), ls)
            if it < 0:
                raise RuntimeError(f"dense LCP did not converge (residual {res:.3e} m)")
            return ls.f.copy(), int(it), float(res)
        r = pcg_lcp(
            self.op,
            q,
            f_init=f,
            tol=self.tol,
            max_iter=self.max_iter,
            precondition=self.precondition,
        )
        if r.iterations < 0:
            raise RuntimeError(
                f"fine-grid LCP did not converge: residual {r.residual:.3e} m after "
                f"{-r.iterations} CG iterations ({r.outer} outer passes); raise lcp_max_iter "
                "or loosen lcp_tol"
            )
        return r.f, r.iterations, r.residual


def prepare_fine(
    tyre: RollingTyre | RollingModel | ModalBasis | ContactSystem | str,  # noqa: F821
    road: Road | str,  # noqa: F821
    *,
    speed_kmh: float | None = None,
    duration: float,
    dt: float = 1e-4,
    grid_mm: float = 2.0,
    margin_mm: float = 5.0,
    tread_modulus: float = DEFAULT_TREAD_MODULUS,
    layer_thickness: float | None = None,
    nu: float = 0.5,
    residual: np.ndarray | str | None = "auto",
    load: float | None = None,
    xi0: float | None = None,
    solver: str = "pcg",
    lcp_tol: float = 1e-8,
    lcp_max_iter: int | None = None,
    precondition: bool = False,
    keep_forces: bool = False,
    allow_unstable_dt: bool = False,
    on_phase: Callable[[str], None] | None = None,
    **tyre_kw,
) -> FineRun:
    """Set up a fine-grid run: the eigen-solve, the grid, the tread layer and the static
    start; :meth:`FineRun.execute` then steps it (:func:`simulate_fine` does both).

    Parameters
    ----------
    tyre, road, speed_kmh, duration, dt
        As :func:`contactsim.contact.simulate` (speed km/h, times s).
    grid_mm : float
        Grid spacing, mm.
    margin_mm : float
        Margin of the grid around the static patch, mm.
    tread_modulus : float
        Young's modulus of the sub-node tread layer, Pa (default 5 MPa).
    layer_thickness : float, optional
        Thickness of that layer on a rigid base, m; default the FE contact nodes' spacing
        along x (the depth over which pressure detail finer than the nodes decays;
        docs/fine-grid.md says why and what it adds at node scale).
    nu : float
        Poisson's ratio of the layer (default 0.5).
    residual : "auto", "off", None or (nc, nc) array
        Residual flexibility on the FE contact nodes, as ``simulate``.
    load : float, optional
        Static load, N (default the loaded model's static load).
    xi0 : float, optional
        Road offset, m (default: the trailing FE node on the road's start).
    solver : {"pcg", "dense"}
        Matrix-free projected CG, or block pivoting on the dense ``C`` (small grids).
    lcp_tol : float
        Relative tolerance of the natural residual (of ``max|q|``).
    lcp_max_iter : int, optional
        CG iteration cap per outer pass (default 5000).
    precondition : bool
        Precondition the projected CG (``solver="pcg"`` only): the layer's periodic FFT
        inverse with the structure's low-rank part exactly (Woodbury;
        :class:`._fine_precond.FinePreconditioner`). Same stopping rule; off by default
        (it halves the iterations but costs as much as it saves on builtin:fe3d at 1 and
        0.5 mm; docs/fine-grid.md).
    on_phase : callable(str), optional
        Called with a one-line description as each set-up phase starts (the CLI prints
        them; a fine grid's static contact takes minutes below 0.25 mm).
    keep_forces : bool
        Keep the (nt, n) grid forces (memory ``8 nt n`` bytes).
    allow_unstable_dt : bool
        Run a dt above the stability limit (see below) instead of refusing it.

    Notes
    -----
    Time-step stability: ``dt`` is checked as ``simulate`` checks it
    (:func:`~contactsim.contact._stability.check_time_step`), on the FE contact nodes under
    the grid's static contact set joined with the model's flat-road footprint, with the FE
    nodes' own compliance (modes + residual) and without the grid's tread layer. The layer
    in series makes the contact softer, so the FE-node limit is the stricter one (at
    5 km/h on SMA 0/11 the 4 mm grid ran bounded at 4e-4 s, the FE nodes blew up there;
    both blew up at 5e-4 s, which the static texture set alone had passed).
    **tyre_kw
        Options of the RollingTyre (as ``simulate``).

    Returns
    -------
    FineRun
    """
    t_setup = time.perf_counter()

    def phase(text: str) -> None:
        if on_phase is not None:
            on_phase(text)

    if solver not in SOLVERS:
        raise ValueError(f"unknown fine-grid solver {solver!r}: use one of {', '.join(SOLVERS)}")
    nsteps = int(round(duration / dt))
    if nsteps < 1:
        raise ValueError(f"duration {duration} s is shorter than one step dt = {dt} s")
    phase("eigen-solve of the rolling tyre")
    system = contact_system(tyre, speed_kmh, **tyre_kw)
    from ._run import _as_road

    road = _as_road(road)
    g = system.grid
    V = system.speed
    if xi0 is None:
        xi0 = default_xi0(road, g)
    xi0 = float(xi0)
    check_road_covers(road, g, V, nsteps * dt, xi0)
    phase(f"{grid_mm:g} mm grid over the patch and its interpolation from {g.nc} FE nodes")
    fg = fine_grid(g, grid_mm, margin_mm)
    h = fg.spacing
    thick = float(g.spacing if layer_thickness is None else layer_thickness)
    phase(f"tread layer on the {fg.shape[0]} x {fg.shape[1]} grid ({fg.n} cells)")
    layer = FFTLayer(*fg.shape, h, h, float(tread_modulus), float(nu), thick)
    Cres = resolve_residual(residual, system)
    nc = g.nc
    Cres_ = np.zeros((nc, nc)) if Cres is None else Cres
    L, R, poles = system.L, system.R, system.poles
    Efac, c0, c1 = foh_coefficients(poles, dt)
    C_step = 2.0 * np.real((L * c1) @ R) + Cres_
    C_stat = static_compliance(system) + Cres_
    op_step = FineOperator(fg, C_step, layer)
    op_stat = FineOperator(fg, C_stat, layer)
    f0 = g.f0
    if load is None:
        if not g.is_loaded:
            raise ValueError("an unloaded basis needs load= (N) on the fine grid")
        load = float(f0.sum())
    stat = _Solver(op_stat, "pcg", min(lcp_tol, 1e-10), lcp_max_iter, precondition)
    h0 = _heights(road, fg.xy, 0.0, V, xi0)
    base = fg.z_static - h0 - fg.W @ (C_stat @ f0)
    state = {"f": np.zeros(fg.n)}

    def excess(road_z):
        state["n"] = state.get("n", 0) + 1
        phase(
            f"static contact on {fg.n} cells: road height for {load:.6g} N, "
            f"LCP {state['n']} (last total {float(state['f'].sum()):.6g} N)"
        )
        f, _, _ = stat(base - road_z, state["f"])
        state["f"] = f
        return float(f.sum()) - load

    from scipy.optimize import brentq

    rz0 = float(g.road_z) if g.road_z is not None else float(np.min(fg.z_static - h0))
    lo, hi = rz0 - 1e-3, rz0 + 1e-3
    while excess(lo) > 0:
        lo -= 1e-3
    while excess(hi) < 0:
        hi += 1e-3
    road_z = float(brentq(excess, lo, hi, xtol=1e-11, rtol=1e-12))
    f_s, it_s, res_s = stat(base - road_z, state["f"])
    from ._stability import check_time_step

    phase(f"time-step check at dt = {dt:.3g} s")

    fe_set = np.asarray(fg.W.T @ (f_s > 0).astype(float)).ravel() > 0
    if g.is_loaded:
        fe_set = fe_set | (f0 > 0)
    stab = check_time_step(
        system, Cres_, float(dt), fe_set, allow_unstable_dt=bool(allow_unstable_dt)
    )
    solve = _Solver(op_step, solver, lcp_tol, lcp_max_iter, precondition)
    qconst = fg.z_static - road_z - fg.W @ (C_step @ f0)
    params = {
        "grid_mm": float(grid_mm),
        "nodes": int(fg.n),
        "modes": int(poles.size),
        "fe_nodes": int(nc),
        "speed_kmh": V / KMH,
        "dt_s": float(dt),
        "solver": solver,
        "lcp_tol": float(lcp_tol),
        "layer_thickness_m": thick,
        "tread_modulus_Pa": float(tread_modulus),
        "nu": float(nu),
        "residual_flexibility": Cres is not None,
        "load_N": float(load),
        "road_z_m": road_z,
        "road_z_fe_m": None if g.road_z is None else float(g.road_z),
        "xi0_m": xi0,
        "axle": "fixed",
        "stability_radius": float(stab.radius),
        "allow_unstable_dt": bool(allow_unstable_dt),
    }
    return FineRun(
        n_steps=nsteps,
        dt=float(dt),
        speed=float(V),
        xi0=xi0,
        road=road,
        grid=fg,
        road_z=road_z,
        L=L,
        R=R,
        poles=poles,
        Efac=Efac,
        c0=c0,
        c1=c1,
        f0=f0,
        qconst=qconst,
        solve=solve,
        f_static=f_s,
        static_iterations=int(it_s),
        static_residual=float(res_s),
        keep_forces=bool(keep_forces),
        setup_s=time.perf_counter() - t_setup,
        params=params,
    )


@dataclass(eq=False)
class FineRun:
    """A prepared fine-grid run (:func:`prepare_fine`): everything but the time loop.

    :meth:`execute` steps it; SIGINT/SIGTERM (a ``KeyboardInterrupt``) during the loop
    returns the steps done so far with ``params["interrupted"] = True``.
    """

    n_steps: int
    dt: float
    speed: float
    xi0: float
    road: object
    grid: FineGrid
    road_z: float
    L: np.ndarray
    R: np.ndarray
    poles: np.ndarray
    Efac: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    f0: np.ndarray
    qconst: np.ndarray
    solve: _Solver
    f_static: np.ndarray
    static_iterations: int
    static_residual: float
    keep_forces: bool
    setup_s: float
    params: dict

    def execute(
        self,
        progress: Callable[[int, int], None] | None = None,
        frame_every: int | None = None,
    ) -> FineResult:
        """Step the run.

        Parameters
        ----------
        progress : callable(done, total), optional
            Called after every step.
        frame_every : int, optional
            Keep the grid forces of every ``frame_every``-th step (and of the last one) in
            ``frame_force`` (memory ``8 n nt / frame_every`` bytes), for the viewer.

        Returns
        -------
        FineResult
            All steps, or those done before an interrupt (``interrupted`` True).
        """
        fg, L, R, poles = self.grid, self.L, self.R, self.poles
        Efac, c0, c1, f0 = self.Efac, self.c0, self.c1, self.f0
        nsteps, V, xi0, road = self.n_steps, self.speed, self.xi0, self.road
        nt = nsteps + 1
        t = np.arange(nt) * self.dt
        total = np.zeros(nt)
        nact = np.zeros(nt, np.int64)
        its = np.zeros(nt, np.int64)
        resid = np.zeros(nt)
        F = np.zeros((nt, fg.n)) if self.keep_forces else None
        if frame_every is not None and (int(frame_every) != frame_every or frame_every < 1):
            raise ValueError(f"frame_every must be a whole number >= 1, got {frame_every!r}")
        every = None if frame_every is None else int(frame_every)
        fidx = [] if every is not None else None
        frames = [] if every is not None else None
        f = self.f_static.copy()
        total[0], nact[0] = f.sum(), np.count_nonzero(f)
        its[0], resid[0] = self.static_iterations, self.static_residual
        if F is not None:
            F[0] = f
        if frames is not None:
            fidx.append(0)
            frames.append(f.copy())
        # modal state of the static start (as the recursive engine)
        rdf = R @ (fg.W.T @ f - f0)
        z = -rdf / poles
        done, f_done = 0, f
        shift = V * self.dt / fg.spacing  # cells the road moves per step (towards -x)
        interrupted = False
        t_loop = time.perf_counter()
        try:
            for n in range(1, nt):
                z = Efac * z + c0 * rdf
                ubar = 2.0 * np.real(L @ z)
                q = self.qconst + fg.W @ ubar - _heights(road, fg.xy, t[n], V, xi0)
                # warm start: the last forces carried with the road (module docstring)
                f, it, res = self.solve(q, fg.shift_x(f, shift))
                df = fg.W.T @ f - f0
                rdf = R @ df
                z = z + c1 * rdf
                total[n], nact[n], its[n], resid[n] = f.sum(), np.count_nonzero(f), it, res
                if F is not None:
                    F[n] = f
                if frames is not None and (n % every == 0 or n == nsteps):
                    frames.append(f.copy())
                    fidx.append(n)
                done, f_done = n, f
                if progress is not None:
                    progress(n, nsteps)
        except KeyboardInterrupt:
            interrupted = True
        loop_s = time.perf_counter() - t_loop
        keep = done + 1
        if frames is not None:
            # an interrupt may land between the appends: keep the frames of steps done
            keep_f = [i for i, n in enumerate(fidx) if n <= done]
            fidx, frames = [fidx[i] for i in keep_f], [frames[i] for i in keep_f]
            if fidx[-1] != done:
                fidx.append(done)
                frames.append(f_done.copy())
        params = dict(self.params)
        params.update(
            setup_s=self.setup_s,
            loop_s=loop_s,
            ms_per_step=1e3 * loop_s / max(done, 1),
            interrupted=interrupted,
            n_steps_requested=nsteps,
        )
        return FineResult(
            t=t[:keep],
            total_force=total[:keep],
            n_active=nact[:keep],
            iterations=its[:keep],
            residual=resid[:keep],
            grid=fg,
            road_z=self.road_z,
            node_force=None if F is None else F[:keep],
            frame_index=None if fidx is None else np.asarray(fidx, dtype=np.int64),
            frame_force=None if frames is None else np.asarray(frames),
            params=params,
        )


def simulate_fine(
    tyre: RollingTyre | RollingModel | ModalBasis | ContactSystem | str,  # noqa: F821
    road: Road | str,  # noqa: F821
    *,
    progress: Callable[[int, int], None] | None = None,
    **kw,
) -> FineResult:
    """Roll a tyre over a road with the contact solved on a regular fine grid:
    ``prepare_fine(tyre, road, **kw).execute(progress)``.

    Parameters
    ----------
    tyre, road, **kw
        As :func:`prepare_fine`.
    progress : callable(done, total), optional
        Called after every step.

    Returns
    -------
    FineResult
    """
    return prepare_fine(tyre, road, **kw).execute(progress=progress)
