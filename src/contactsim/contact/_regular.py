"""The run on a regular, texture-resolving contact grid (docs/fine-grid.md).

The structure stays on the FE contact nodes: the modal state ``z`` (FOH recursion, as the
``recursive`` engine), the step compliance ``C_fe = 2 Re(L diag(c1) R) + C_res`` and the
static one ``-2 Re(L diag(1/s) R) + C_res`` (nc x nc). The grid sees them through the
interpolation ``W`` (:mod:`._fine_grid`): displacements ``W u_fe``, forces ``W^T f``. In
series a tread layer of the sub-node rubber on the grid (:class:`._fft_layer.FFTLayer`).
Each step solves the LCP of the grid matrix-free (:func:`._fine_lcp.pcg_lcp`,
``solver="pcg"``) or, for comparison on grids of a few thousand cells, with the dense
block-pivoting solver on the explicitly formed ``C`` (``solver="dense"``).

Gap of grid cell i: ``w_i = z_i - road_z - w_s + (W u_fe)_i + (C_layer f)_i - h_i`` with
``u_fe = ubar + C_fe (W^T f - f0)`` (``f0``: the FE basis' static force). The static start
moves the road plane until the grid carries the static load on the road under the patch.

The options work as on the FE nodes (:mod:`._prepare`): the suspension axle adds the rim's
pole pair (``L``, ``R`` of the suspended tyre, the rim at its static spring deflection
``w_s``), and the rolling start steps the same loop over the road upstream for the run-in
(:mod:`._start`) before the run. Refused, each in one line that says why: the direct and
table engines and single precision (the grid's loop is the recursive one in float64), the
ramp start (derived for the FE nodes' rates), the steady convective load (its offset lives
on the FE nodes' basis), a deflection (the grid is pressed by load), and tread models other
than its own sub-node layer (elastic, ``tread="auto"``, or viscoelastic,
``tread="viscoelastic"``: a Prony series stepped exactly, its history in the gap predictor
and its internal variables carried with the rubber, :mod:`._viscoelastic`, docs/tread.md).

Each step's LCP starts from the last step's forces carried with the road: the road moves
``V dt`` towards -x in this frame and the contact spots sit on its asperities, so the warm
start is the last forces taken at ``x + V dt`` (:meth:`FineGrid.shift_x`). At 1 mm on
builtin:fe3d (80 km/h, dt 4.95e-5 s) it takes 26.0 instead of 30.2 CG iterations.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from fractions import Fraction
from typing import Any

import numpy as np

from .._config import KMH, loop_blas_threads
from ..options import REGULAR_FRAMES, ImplausibleInputError, RunOptions
from ..results import RunParams, SimulationResult
from . import _kernels as K
from ._axle import Suspension, suspended_factors
from ._fft_layer import FFTLayer
from ._fine_grid import FineGrid, check_grid_mm, fine_grid
from ._fine_lcp import FineOperator, pcg_lcp
from ._foh import foh_coefficients
from ._grid import check_road_covers, default_xi0
from ._lcp import lcp_groups, lcp_method_code
from ._plausible import check_run_inputs
from ._run import Run, as_road
from ._start import RunInRoad, run_in_steps, run_in_time
from ._static import static_compliance
from ._system import contact_system
from ._timestep import GRID_CELLS_PER_STEP, GRID_ROAD_STEP, grid_auto_dt, resolve_dt
from ._tread import resolve_residual
from ._viscoelastic import GridLayer, LayerState, tread_prony

__all__ = ["SOLVERS", "RegularRun", "prepare_regular"]

#: LCP solvers of the regular grid
SOLVERS = ("pcg", "dense")


def _heights(road, xy: np.ndarray, t: float, speed: float, xi0: float) -> np.ndarray:
    h = np.asarray(road.height(xy[:, 0] + speed * t + xi0, xy[:, 1]), dtype=float)
    h = np.broadcast_to(h, (xy.shape[0],))
    if not np.all(np.isfinite(h)):
        raise ValueError(f"road height is NaN/Inf under the regular grid at t = {t:.6g} s")
    return h


def _cells_per_step(speed: float, dt: float, spacing: float) -> float:
    """Grid cells the road moves a step, ``V dt / h``; a whole number when it is one to
    1e-9 (dt auto makes it whole: its round-off would leave the viscoelastic layer's
    lattice a 1e-16 fraction of a cell off the grid, read by interpolation every step)."""
    cells = float(speed) * float(dt) / float(spacing)
    return float(round(cells)) if abs(cells - round(cells)) < 1e-9 else cells


class _Solver:
    """One LCP solver bound to an operator (pcg matrix-free, or dense pivoting)."""

    def __init__(self, op: FineOperator, kind: str, tol: float, max_iter: int | None,
                 precondition: bool = False):  # fmt: skip
        self.op, self.kind, self.tol = op, kind, float(tol)
        self.precondition = bool(precondition)
        self.max_iter = 5000 if max_iter is None else int(max_iter)
        self.groups = None
        if kind == "dense":
            # the FE-node engine's own LCP path: the compiled solver with its cached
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
        r = pcg_lcp(self.op, q, f_init=f, tol=self.tol, max_iter=self.max_iter,
                    precondition=self.precondition)  # fmt: skip
        if r.iterations < 0:
            raise RuntimeError(
                f"regular-grid LCP did not converge: residual {r.residual:.3e} m after "
                f"{-r.iterations} CG iterations ({r.outer} outer passes); raise lcp_max_iter "
                "or loosen lcp_tol"
            )
        return r.f, r.iterations, r.residual


def _refuse(o: RunOptions) -> None:
    """One line for each option the regular grid does not run, saying why."""
    why = {
        "engine": (o.engine.kind != "recursive", f"engine={o.engine.kind!r}: the regular grid "
                   "steps the recursive engine only (its convolution engines would hold "
                   "(nt, n) histories of 16,000 cells)"),
        "precision": (o.engine.precision != "double", "precision='single': the regular grid "
                      "keeps the modal state and its factors in float64 (its search "
                      "directions already run in float32)"),
        "start": (o.start.kind == "ramp", "start='ramp' is derived for the FE nodes' road "
                  "rates: use start='rolling' or 'static' on a regular grid"),
        "steady_convective": (o.tyre.steady_convective, "steady_convective: its offset lives "
                              "on the FE nodes' basis; run it with grid 'nodes'"),
        "deflection": (o.load.deflection_m is not None, "deflection: the regular grid is "
                       "pressed by load= (N), not by a deflection"),
        "tread": (o.tread.model not in ("auto", "viscoelastic"), f"tread={o.tread.model!r}: "
                  "the regular grid's tread is its own sub-node layer (tread='auto', of "
                  "tread.modulus_Pa, or 'viscoelastic'; its thickness is "
                  "tread.layer_thickness_m)"),
        "lcp": (o.lcp.method not in ("auto",), f"lcp={o.lcp.method!r}: the regular grid "
                "solves its LCP with grid.solver ('pcg' or 'dense')"),
    }  # fmt: skip
    for _name, (bad, text) in why.items():
        if bad:
            raise ValueError(f"a regular contact grid does not run {text}")


def prepare_regular(
    tyre: Any,
    road: Any,
    speed_kmh: float | None,
    opts: RunOptions,
    *,
    on_phase: Callable[[str], None] | None = None,
    run_in_progress: Callable[[int, int], None] | None = None,
) -> RegularRun:
    """Set up a run on a regular grid (``opts.grid.kind == "regular"``): the eigen-solve,
    the grid, the tread layer, the static start, the axle and the time-step check.

    Parameters are those of :func:`contactsim.contact.prepare_run` (which calls this);
    ``on_phase(text)`` is called as each phase starts (a fine grid's static contact takes
    minutes below 0.25 mm), ``run_in_progress(done, total)`` during the rolling start's
    run-in (steps).

    Notes
    -----
    ``dt="auto"`` is ``min(1e-4 s, 2 mm / V, 2 spacing / V)``: no more than two grid
    cells and 2 mm of road per step (:func:`._timestep.grid_auto_dt`). The time step is
    checked as on the FE nodes
    (:func:`~contactsim.contact._stability.check_time_step`), on the FE contact nodes under
    the grid's static contact set joined with the model's flat-road footprint, with the FE
    nodes' own compliance (modes + residual) and without the grid's tread layer: the layer
    in series makes the contact softer, so the FE-node limit is the stricter one.
    """
    t_setup = time.perf_counter()

    def phase(text: str) -> None:
        if on_phase is not None:
            on_phase(text)

    _refuse(opts)
    s = _GridSetup(opts=opts, phase=phase)
    _grid_stage_system(s, tyre, road, speed_kmh)
    _grid_stage_start(s)
    _grid_stage_grid(s)
    _grid_stage_step(s)
    run = RegularRun(
        params=_grid_stage_params(s),
        system=s.system,
        road=s.road,
        setup_s=time.perf_counter() - t_setup,
        stability=s.stab,
        notes=s.notes,
        start_info={"run_in_steps": s.n_in, "run_in_s": s.n_in * s.dt, "run_in_wall_s": 0.0},
        fine=s.fg,
        layer=s.layer,
        op=s.op_step,
        solve=s.solve,
        Efac=s.Efac,
        c0=s.c0,
        c1=s.c1,
        f0=s.f0,
        qconst=s.qconst,
        f_static=s.f_s,
        static_iterations=int(s.it_s),
        static_residual=float(s.res_s),
        road_in=s.road_in,
        xi_in=float(s.xi_in),
        lw=s.lw,
        w_static=float(s.w_s),
        suspension=s.susp if s.axle == "suspension" else None,
        C_residual=s.Cres,
        fe_spacing_m=float(s.fe.grid.spacing),
        visco=s.visco,
    )
    if s.n_in:
        phase(f"rolling start: run-in of {s.n_in} steps upstream on the grid")
        run.run_in(run_in_progress)
    return run


@dataclass(eq=False)
class _GridSetup:
    """What the stages of :func:`prepare_regular` have computed so far (SI units)."""

    opts: RunOptions
    phase: Callable[[str], None]
    notes: list = field(default_factory=list)
    tyre_spec: str = ""
    road_spec: str = ""
    fe: Any = None  # the contact system on the FE nodes (rim fixed)
    system: Any = None  # the system the loop steps (suspended with a moving axle)
    road: Any = None
    grid_mm: float = 0.0
    dt: float = 0.0
    nsteps: int = 0
    xi0: float = 0.0
    axle: str = "fixed"
    susp: Suspension | None = None
    n_in: int = 0
    road_in: Any = None
    xi_in: float = 0.0
    fg: FineGrid | None = None
    layer: FFTLayer | None = None
    thick: float = 0.0
    Cres: np.ndarray | None = None
    Cres_: Any = None
    f0: Any = None
    load: float = 0.0
    lcp_tol: float = 0.0
    road_z: float = 0.0
    f_s: Any = None
    it_s: int = 0
    res_s: float = 0.0
    lw: Any = None
    w_s: float = 0.0
    Efac: Any = None
    c0: Any = None
    c1: Any = None
    op_step: FineOperator | None = None
    prony: Any = None  # the viscoelastic layer's Prony series (tread="viscoelastic")
    visco: GridLayer | None = None
    solve: _Solver | None = None
    stab: Any = None
    qconst: Any = None


def _grid_stage_system(s: _GridSetup, tyre, road, speed_kmh) -> None:
    """The contact system at its speed, the road, the load rule, the time step (no more
    than two grid cells of road per step under ``"auto"``), the road's coverage and the
    axle model."""
    o = s.opts
    s.grid_mm = float(o.grid.spacing_mm)
    check_grid_mm(s.grid_mm)  # before dt auto divides by it
    s.phase("eigen-solve of the rolling tyre")
    s.tyre_spec = tyre if isinstance(tyre, str) else ""
    s.road_spec = road if isinstance(road, str) else ""
    kw = o.tyre.rolling_kw()
    if not o.tyre.cache:
        kw["cache"] = False
    s.fe = system = contact_system(tyre, speed_kmh, **kw)
    s.road = as_road(road)
    g = system.grid
    s.opts = o = replace(o, load=o.load.for_basis(g.is_loaded))  # the load rule (LoadOptions)
    V, h = float(system.speed), s.grid_mm * 1e-3
    dt = resolve_dt(o.steps.dt_s, V)
    if o.steps.auto_dt and V > 0:
        # at most two cells and 2 mm of road a step (_timestep.grid_auto_dt); with the
        # viscoelastic tread a whole number of cells (or a whole fraction of one), so that
        # its history is read at whole-cell shifts (_viscoelastic.GridLayer), not with
        # weights that cycle at a fraction of the cell-passing frequency inside the bands
        dt = grid_auto_dt(V, h, whole_cells=o.tread.model == "viscoelastic")
    most = min(GRID_CELLS_PER_STEP * h, GRID_ROAD_STEP)
    if not o.steps.allow_coarse_dt and V * dt > most * (1 + 1e-9):
        raise ValueError(
            f"dt = {dt:.4g} s moves the road {V * dt * 1e3:.3g} mm per step, more than "
            f"{most * 1e3:.3g} mm (two cells of the {s.grid_mm:g} mm grid, at most 2 mm: "
            f"docs/convergence/converged.md): use dt <= {most / V:.3g} s or pass "
            "allow_coarse_dt=True (--allow-coarse-dt)"
        )
    s.dt = dt
    s.nsteps = int(round(o.steps.duration_s / dt))
    if s.nsteps < 1:
        raise ValueError(f"duration {o.steps.duration_s} s is shorter than one step dt = {dt} s")
    s.xi0 = float(default_xi0(s.road, g) if o.start.xi0_m is None else o.start.xi0_m)
    check_road_covers(s.road, g, V, s.nsteps * dt, s.xi0)
    # plausibility of the physical inputs against this tyre and road (issue 27), and a
    # grid that resolves more than the FE nodes do
    s.notes.extend(check_run_inputs(system, s.road, o, duration_s=s.nsteps * dt, xi0_m=s.xi0))
    # (half a node spacing of slack: a 4 mm grid on builtin:fe3d's 3.94 mm nodes resolves
    # as much as they do; the slip this catches is 50 or 200 mm, a handful of cells)
    if h > 1.5 * g.spacing and not o.checks.allow_implausible:
        raise ImplausibleInputError(
            f"a {s.grid_mm:g} mm regular grid is coarser than the FE contact nodes "
            f"({g.spacing * 1e3:.3g} mm apart): it resolves less than they do; use a spacing "
            f"below {1.5 * g.spacing * 1e3:.3g} mm, or the FE nodes (grid 'nodes': drop grid_mm; "
            "--grid nodes), or pass allow_implausible=True (--allow-implausible)"
        )
    s.axle = o.axle.model or ("suspension" if system.rim is not None else "fixed")
    if s.axle == "suspension" and system.rim is None:
        raise ValueError(
            f"tyre {system.name!r} carries no rim participation, which axle='suspension' "
            "needs: pass axle='fixed' (CLI --axle fixed)"
        )
    s.susp = Suspension(o.axle.unsprung_mass_kg, o.axle.stiffness_N_m, o.axle.damping_N_s_m)


def _grid_stage_start(s: _GridSetup) -> None:
    """The rolling start's run-in length and road (as on the FE nodes, :mod:`._start`)."""
    o, system = s.opts, s.fe
    s.n_in = 0
    if o.start.kind == "rolling":
        decay = 0.0
        if o.start.run_in_s is None:
            fac = (system.poles, system.L, system.R)
            if s.axle == "suspension":
                fac = suspended_factors(system.rim, s.susp, cache=o.tyre.cache)[:3]
            decay = run_in_time(*fac, system.grid.f0 > 0)
        s.n_in = int(run_in_steps(o.start.run_in_s, s.dt, decay))
    if s.n_in:
        s.road_in, s.xi_in = RunInRoad(s.road), s.xi0 - system.speed * s.n_in * s.dt
    else:
        s.road_in, s.xi_in = s.road, s.xi0


def _grid_stage_grid(s: _GridSetup) -> None:
    """The grid, its tread layer, the residual flexibility and the static contact at the
    load on the road under the patch at the start."""
    o, system, phase = s.opts, s.fe, s.phase
    g = system.grid
    phase(f"{s.grid_mm:g} mm grid over the patch and its interpolation from {g.nc} FE nodes")
    s.fg = fg = fine_grid(g, s.grid_mm, o.grid.margin_mm)
    h = fg.spacing
    s.thick = float(g.spacing if o.tread.layer_thickness_m is None else o.tread.layer_thickness_m)
    phase(f"tread layer on the {fg.shape[0]} x {fg.shape[1]} grid ({fg.n} cells)")
    E_layer = float(o.tread.modulus_Pa)
    if o.tread.model == "viscoelastic":
        # rubber at rest under the static load long enough is fully relaxed: J(inf)
        s.prony = tread_prony(o.tread.compound, o.tread.spread)
        E_layer = 1.0 / s.prony.relaxed
    s.layer = FFTLayer(*fg.shape, h, h, E_layer, float(o.tread.nu), s.thick)
    s.Cres = resolve_residual(o.tyre.residual, system)
    s.Cres_ = np.zeros((g.nc, g.nc)) if s.Cres is None else s.Cres
    C_stat = static_compliance(system) + s.Cres_
    s.f0 = g.f0
    s.load = o.load.load_N
    if s.load is None:
        if not g.is_loaded:
            raise ValueError("an unloaded basis needs load= (N) on a regular grid")
        s.load = float(s.f0.sum())
    s.lcp_tol = o.lcp.tol_for("regular")
    op_stat = FineOperator(fg, C_stat, s.layer)
    stat = _Solver(op_stat, "pcg", min(s.lcp_tol, 1e-10), o.lcp.max_iter, o.grid.precondition)
    h0 = _heights(s.road_in, fg.xy, 0.0, system.speed, s.xi_in)
    s.road_z, s.f_s, s.it_s, s.res_s = _static_start(fg, g, C_stat, stat, h0, s.f0, s.load, phase)


def _grid_stage_step(s: _GridSetup) -> None:
    """The suspended rim (the suspended tyre's factors, the rim at its static deflection),
    the FOH coefficients, the step operator, the time-step check and the LCP solver."""
    o, system, fg = s.opts, s.fe, s.fg
    L, R, poles = system.L, system.R, system.poles
    if s.axle == "suspension":
        poles, L, R, s.lw = suspended_factors(system.rim, s.susp, cache=o.tyre.cache)
        s.w_s = float(-2.0 * np.real((s.lw / poles) @ (R @ (fg.W.T @ s.f_s - s.f0))))
    s.system = replace(system, poles=poles, L=L, R=R)
    s.Efac, s.c0, s.c1 = foh_coefficients(poles, s.dt)
    C_step = 2.0 * np.real((L * s.c1) @ R) + s.Cres_
    if s.prony is not None:  # the step's LCP sees the instantaneous layer, 1 / J_eff
        st = s.prony.step(s.dt)
        h, nu = fg.spacing, float(o.tread.nu)
        s.layer = FFTLayer(*fg.shape, h, h, 1.0 / st.J_eff, nu, s.thick)
        s.visco = GridLayer(st, s.layer, fg)
        cells = float(system.speed) * s.dt / h
        whole = abs(cells - round(cells)) < 1e-9 or abs(1 / cells - round(1 / cells)) < 1e-9
        if not whole:
            period = Fraction(cells).limit_denominator(10_000).denominator  # of the weights
            dt_ok = h / (system.speed * math.ceil(1 / cells - 1e-9))
            s.notes.append(
                f"tread='viscoelastic': the road moves {cells:.4g} grid cells a step, so the "
                "layer's history is read between grid columns with weights that repeat every "
                f"{period} steps: a spurious line at {1 / (period * s.dt):.4g} Hz and its "
                f"harmonics; dt = {dt_ok:.4g} s (a whole fraction of a cell a step, as dt "
                "auto) puts it at the cell-passing frequency (docs/tread.md)"
            )
    s.op_step = FineOperator(fg, C_step, s.layer)
    from ._stability import check_time_step

    s.phase(f"time-step check at dt = {s.dt:.3g} s")
    fe_set = np.asarray(fg.W.T @ (s.f_s > 0).astype(float)).ravel() > 0
    if system.grid.is_loaded:
        fe_set = fe_set | (s.f0 > 0)
    s.stab = check_time_step(
        s.system, s.Cres_, float(s.dt), fe_set, allow_unstable_dt=o.steps.allow_unstable_dt
    )
    s.solve = _Solver(s.op_step, o.grid.solver, s.lcp_tol, o.lcp.max_iter, o.grid.precondition)
    s.qconst = fg.z_static - s.road_z - s.w_s - fg.W @ (C_step @ s.f0)


def _grid_stage_params(s: _GridSetup) -> RunParams:
    """The resolved options and the computed values of the run."""
    o, system = s.opts, s.system
    V = float(system.speed)
    resolved = replace(
        o,
        steps=replace(o.steps, dt_s=float(s.dt), duration_s=s.nsteps * s.dt),
        tread=replace(o.tread, layer_thickness_m=s.thick),
        axle=replace(o.axle, model=s.axle),
        start=replace(o.start, xi0_m=s.xi0),
        load=replace(o.load, load_N=float(s.load)),
        lcp=replace(o.lcp, tol=s.lcp_tol),
        tyre=replace(o.tyre, residual="off" if s.Cres is None else "auto"),
    )
    return RunParams(
        tyre=system.name,
        tyre_provenance=system.provenance,
        road=str(getattr(s.road, "name", type(s.road).__name__)),
        speed_kmh=V / KMH,
        speed_m_s=V,
        spin_rad_s=system.spin,
        n_steps=s.nsteps,
        road_z_m=float(s.road_z),
        lcp=o.grid.solver,
        lcp_max_iter=s.solve.max_iter,
        n_modes=int(system.poles.size),
        n_contact=int(s.fg.n),
        loaded_basis=bool(system.grid.is_loaded),
        residual_flexibility=s.Cres is not None,
        options=resolved,
        tyre_spec=s.tyre_spec,
        road_spec=s.road_spec,
        stability_radius=float(s.stab.radius),
        dt_stable_max_s=s.stab.dt_max,
        top_mode_hz=float(np.max(np.abs(system.poles.imag), initial=0.0)) / (2 * np.pi),
        fe_spacing_m=float(system.grid.spacing),
    )


def _static_start(fg, g, C_stat, stat, h0, f0, load, phase):
    """The road plane at which the grid carries ``load`` (N) on the heights ``h0``, and the
    static contact there: ``(road_z, f, iterations, residual)``."""
    base = fg.z_static - h0 - fg.W @ (C_stat @ f0)
    state = {"f": np.zeros(fg.n), "n": 0}

    def excess(road_z):
        state["n"] += 1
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
    return road_z, f_s, it_s, res_s


@dataclass(eq=False)
class _Loop:
    """The loop's state between steps: the modal state and its last force term."""

    z: np.ndarray
    rdf: np.ndarray
    f: np.ndarray
    #: the viscoelastic layer's state (None: the elastic layer)
    q: LayerState | None = None

    def copy(self) -> _Loop:
        return _Loop(self.z.copy(), self.rdf.copy(), self.f.copy(),
                     None if self.q is None else self.q.copy())  # fmt: skip


@dataclass(eq=False, repr=False)
class RegularRun(Run):
    """A prepared run on a regular contact grid (:func:`prepare_regular`).

    :meth:`execute` runs the rolling start's run-in (if any) and the loop and returns a
    :class:`SimulationResult` like the FE-node run's: the series (total force, contact
    area, centroid, residual, iterations, axle) at every step, and the grid's forces and
    displacements at ``output.node_frames`` steps (``frame_index``). SIGINT/SIGTERM (a
    ``KeyboardInterrupt``) in the loop returns the steps done so far, marked interrupted.
    """

    params: RunParams
    system: Any
    road: Any
    setup_s: float
    stability: Any
    notes: list
    start_info: dict
    fine: FineGrid
    layer: FFTLayer
    op: FineOperator
    solve: _Solver
    Efac: np.ndarray
    c0: np.ndarray
    c1: np.ndarray
    f0: np.ndarray
    qconst: np.ndarray
    f_static: np.ndarray
    static_iterations: int
    static_residual: float
    road_in: Any
    xi_in: float
    lw: np.ndarray | None
    w_static: float
    suspension: Suspension | None
    C_residual: np.ndarray | None
    fe_spacing_m: float
    #: the viscoelastic layer (tread="viscoelastic"; None: the elastic layer)
    visco: GridLayer | None = None
    #: the loop's state at t = 0 (set by :meth:`run_in`; None: the static start)
    start_state: _Loop | None = field(default=None, repr=False)
    _executed: bool = field(default=False, repr=False)

    @property
    def grid(self) -> FineGrid:
        """The regular contact grid."""
        return self.fine

    @property
    def frames(self) -> int:
        """Steps whose grid forces the result keeps (``output.node_frames``, within
        ``output.frame_memory_bytes``)."""
        out = self.params.options.output
        want = REGULAR_FRAMES if out.node_frames is None else int(out.node_frames)
        fit = max(2, out.frame_memory_bytes // (16 * max(self.fine.n, 1)))
        return max(1, min(want, fit, self.n_steps + 1))

    @property
    def result_nbytes(self) -> int:
        """Bytes of the result's arrays: the series and the kept frames."""
        nt, n = self.n_steps + 1, self.fine.n
        return 8 * (nt * 9 + 2 * self.frames * n + 6 * n)

    @property
    def state_nbytes(self) -> int:
        """Bytes the loop holds: the layer's FFT work arrays, the FE factors, W (and the
        viscoelastic layer's internal variables, three copies in a step)."""
        nx, ny = self.fine.shape
        q = 0 if self.visco is None else 24 * self.visco.step.a.size * self.fine.n
        return int(16 * 4 * nx * ny + 16 * self.system.L.size * 2 + 12 * self.fine.W.nnz + q)

    def load_kernel(self) -> float:
        """Load the LCP and fused CG kernels (a solve on a zero gap vector), s."""
        t0 = time.perf_counter()
        self.solve(np.ones(self.fine.n), np.zeros(self.fine.n))
        return time.perf_counter() - t0

    def frame_steps(self) -> np.ndarray:
        """The steps whose grid forces are kept: evenly spaced, the first and last among
        them."""
        nt = self.n_steps + 1
        return np.unique(np.linspace(0, nt - 1, self.frames).round().astype(np.int64))

    def _step(self, s: _Loop, h: np.ndarray, shift: float):
        """One step over the heights ``h`` (m): returns (iterations, residual, ubar)."""
        s.z = self.Efac * s.z + self.c0 * s.rdf
        ubar = 2.0 * np.real(self.system.L @ s.z)
        q = self.qconst + self.fine.W @ ubar - h
        # warm start: the last forces carried with the road (module docstring)
        f_prev = self.fine.shift_x(s.f, shift)
        if self.visco is not None:  # the layer's history, carried with the rubber
            s.q = self.visco.advance(s.q, shift)
            q = q + self.visco.history_displacement(s.q)
        s.f, it, res = self.solve(q, f_prev)
        if self.visco is not None:
            s.q = self.visco.update(s.q, s.f)
        s.rdf = self.system.R @ (self.fine.W.T @ s.f - self.f0)
        s.z = s.z + self.c1 * s.rdf
        return it, res, ubar

    def _disp(self, f: np.ndarray, z: np.ndarray, q: LayerState | None = None) -> np.ndarray:
        """Displacement of the grid's surface from the basis' static state, m (+z up),
        measured from the static start's axle height: the modes' ``2 Re(L z)`` (``z``
        after the step's update) and the residual flexibility's quasi-static part, through
        ``W``, plus the tread layer's compression (the viscoelastic layer's of its internal
        variables ``q``)."""
        fe = 2.0 * np.real(self.system.L @ z)
        if self.C_residual is not None:
            fe = fe + self.C_residual @ (self.fine.W.T @ f - self.f0)
        if self.visco is not None:
            return self.fine.W @ fe - self.w_static + self.visco.displacement(q, f)
        return self.fine.W @ fe - self.w_static + self.layer.apply_masked(f, self.fine.mask)

    def _rim(self, z: np.ndarray) -> tuple[float, float]:
        w = 2.0 * float(np.real(self.lw @ z))
        v = 2.0 * float(np.real((self.lw * self.system.poles) @ z))
        return w, v

    def _start_state(self) -> _Loop:
        """The loop's state at t = 0: the static start, or the end of the run-in."""
        if self.start_state is None:
            f = self.f_static.copy()
            rdf = self.system.R @ (self.fine.W.T @ f - self.f0)
            q = None if self.visco is None else self.visco.relaxed_state(f)
            self.start_state = _Loop(z=-rdf / self.system.poles, rdf=rdf, f=f, q=q)
        return self.start_state

    def run_in(self, progress: Callable[[int, int], None] | None = None) -> None:
        """The rolling start's run-in (part of the set-up, :func:`prepare_regular` calls
        it): the grid's own loop over the road upstream of ``xi0`` from the static start
        there; its end is the state the run starts from. ``progress(done, total)`` is
        called every 50 steps and at the end."""
        n_in = int(self.start_info["run_in_steps"])
        s = self._start_state()
        if not n_in:
            return
        fg, p = self.fine, self.params
        V, dt = p.speed_m_s, p.dt_s
        shift = _cells_per_step(V, dt, fg.spacing)
        t_in = time.perf_counter()
        with loop_blas_threads():  # as the run's loop (execute)
            for k in range(1, n_in + 1):
                self._step(s, _heights(self.road_in, fg.xy, k * dt, V, self.xi_in), shift)
                if progress is not None and (k % 50 == 0 or k == n_in):
                    progress(k, n_in)
        self.start_info["run_in_wall_s"] = time.perf_counter() - t_in
        self.setup_s += self.start_info["run_in_wall_s"]

    def execute(
        self, progress: Callable[[int, int], None] | None = None, chunk: int | None = None
    ) -> SimulationResult:
        """Run the loop from the start state (the static start, or the run-in's end).

        Parameters
        ----------
        progress : callable(done, total), optional
            Called after every step of the loop (the run-in reports through the set-up).
        chunk : int, optional
            Ignored here (the grid's loop samples the road one step at a time); accepted
            for the same call as the FE-node run.

        Returns
        -------
        SimulationResult
            ``frame_index`` the steps whose grid forces are kept; ``params`` the run's
            status (``runtime_s``, ``loop_s``, ``ms_per_step``, ``interrupted``, ``steps``).
        """
        if self._executed:
            raise RuntimeError("this Run was executed already: prepare a new one with prepare_run")
        self._executed = True
        t_exec = time.perf_counter()
        p, fg = self.params, self.fine
        V, dt, nsteps = p.speed_m_s, p.dt_s, p.n_steps
        s = self._start_state()
        s = s.copy()
        shift = _cells_per_step(V, dt, fg.spacing)  # cells the road moves a step (to -x)
        n_in = int(self.start_info["run_in_steps"])
        ubar = 2.0 * np.real(self.system.L @ s.z)
        nt = nsteps + 1
        t = np.arange(nt) * dt
        out = {k: np.zeros(nt) for k in ("total", "area", "res")}
        its = np.zeros(nt, np.int64)
        cen = np.full((nt, 2), np.nan)
        susp = self.lw is not None
        wd = np.zeros(nt) if susp else None
        sf = np.zeros(nt) if susp else None
        keep = set(self.frame_steps().tolist())
        fidx, ff, fu = [], [], []

        def record(n, it, res, ubar):
            tot = float(s.f.sum())
            out["total"][n], out["area"][n], out["res"][n] = (
                tot,
                np.count_nonzero(s.f) * fg.area,
                res,
            )
            its[n] = it
            if tot > 0:
                cen[n] = (s.f @ fg.xy) / tot
            if susp:
                w, v = self._rim(s.z)
                d = w - self.w_static
                wd[n] = d
                sf[n] = p.load_N + self.suspension.stiffness * d + self.suspension.damping * v
            if n in keep:
                fidx.append(n)
                ff.append(s.f.copy())
                fu.append(self._disp(s.f, s.z, s.q))

        record(0, self.static_iterations if not n_in else 0, self.static_residual, ubar)
        done, last = 0, None
        interrupted = False
        t_loop = time.perf_counter()
        try:
            # BLAS at one thread (the modal products): its threads spin on a shared machine
            with loop_blas_threads():
                for n in range(1, nt):
                    h = _heights(self.road, fg.xy, t[n], V, p.xi0_m)
                    it, res, ubar = self._step(s, h, shift)
                    record(n, it, res, ubar)
                    done, last = n, (s.f.copy(), s.z.copy(), s.q)  # q: a new state a step
                    if progress is not None:
                        progress(n, nsteps)
        except KeyboardInterrupt:
            interrupted = True
        loop_s = time.perf_counter() - t_loop
        rows = done + 1
        if fidx and fidx[-1] > done:  # an interrupt may land between the appends
            k = [i for i, n in enumerate(fidx) if n <= done]
            fidx, ff, fu = [fidx[i] for i in k], [ff[i] for i in k], [fu[i] for i in k]
        if last is not None and (not fidx or fidx[-1] != done):
            fidx.append(done)
            ff.append(last[0])
            fu.append(self._disp(*last))
        n = fg.n
        params = {
            "runtime_s": self.setup_s + (time.perf_counter() - t_exec),
            "loop_s": loop_s,
            "ms_per_step": 1e3 * loop_s / max(done, 1),
            "interrupted": interrupted,
            "steps": done,
        }
        return SimulationResult(
            t=t[:rows],
            node_force=np.asarray(ff),
            node_disp=np.asarray(fu),
            total_force=out["total"][:rows],
            contact_area=out["area"][:rows],
            centroid=cen[:rows],
            residual=out["res"][:rows],
            iterations=its[:rows],
            node_xy=fg.xy,
            node_z=fg.z_static,
            node_area=np.full(n, fg.area),
            node_ids=np.arange(n),
            f0=np.zeros(n),
            static_disp=fu[0] if fidx and fidx[0] == 0 else np.zeros(n),
            params=params,
            run_params=p,
            axle_disp=None if wd is None else wd[:rows],
            suspension_force=None if sf is None else sf[:rows],
            frame_index=np.asarray(fidx, dtype=np.int64),
        )
