"""The set-up of a contact run on the FE contact nodes, stage by stage.

:func:`prepare_run` resolves the :class:`~contactsim.options.RunOptions` and calls the
stages in order, each on one :class:`_Setup` that carries what the earlier ones computed:

1. :func:`_stage_system`: the contact system of the tyre at its speed, the road, the time
   step and the road's coverage;
2. :func:`_stage_compliance`: the residual flexibility, the tread compliance, the static
   compliance and the axle model;
3. :func:`_stage_start_road`: the rolling start's run-in road and the heights at t = 0;
4. :func:`_stage_static`: the static contact at the load (and the ramp start's rates);
5. :func:`_stage_axle`: the suspension's pole pair and the rim's static deflection;
6. :func:`_stage_step`: the first-order-hold coefficients, the per-step compliance, the
   time-step stability and the LCP method;
7. :func:`_stage_kernels`: the engine state, the outputs and the axle's kernel group;
8. :func:`_stage_run_in`: the rolling start's run-in (the one stage that steps the loop);
9. :func:`_stage_params`: the resolved options and computed values as :class:`RunParams`.

A regular contact grid (``options.grid.kind == "regular"``) is set up by
:func:`._regular.prepare_regular` instead; both return a :class:`~._run.Run`.
"""

from __future__ import annotations

import math
import numbers
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from .._config import DEFAULT_TREAD_THICKNESS, KMH, loop_blas_threads
from ..options import RunOptions
from ..results import RunParams
from . import _kernels as K
from ._axle import Suspension, suspended_factors
from ._foh import foh_coefficients, impulse_table, lag_weights
from ._grid import check_road_covers, default_xi0, road_heights
from ._kernel_args import (
    Axle,
    DirectState,
    LCPArgs,
    Outputs,
    RecursiveState,
    TableState,
    fixed_axle,
)
from ._kernel_args import Gap as GapArgs
from ._lcp import lcp_groups, lcp_method_code
from ._plausible import check_run_inputs
from ._run import ContactSolveError, NodeRun, Run, as_road
from ._stability import check_time_step, history_report
from ._start import RunInRoad, road_rates, rolling_start, run_in_steps, run_in_time
from ._static import _road_for_load, _static_solve, static_compliance, static_contact
from ._system import ContactSystem, contact_system
from ._timestep import resolve_dt
from ._tread import resolve_residual, resolve_tread, tread_compliance

__all__ = ["TABLE_MEMORY_LIMIT", "prepare_run", "run_options"]

#: refuse a ``table`` larger than this many bytes unless ``history`` is given
TABLE_MEMORY_LIMIT = 2 * 1024**3


def run_options(options: RunOptions | None, keywords: dict[str, Any]) -> RunOptions:
    """The run's options: ``options``, or built from simulate's flat ``keywords``
    (:meth:`RunOptions.from_keywords`); both at once is refused."""
    if options is not None:
        if keywords:
            raise TypeError(
                f"give options= or keywords, not both (got options and {sorted(keywords)})"
            )
        if not isinstance(options, RunOptions):
            raise TypeError(f"options must be a RunOptions, got {type(options).__name__}")
        return options
    if "duration" not in keywords:
        raise TypeError("prepare_run needs duration= (s) or options=RunOptions(...)")
    return RunOptions.from_keywords(**keywords)


def prepare_run(
    tyre: RollingTyre | RollingModel | ModalBasis | ContactSystem | str,  # noqa: F821
    road: Road | str,  # noqa: F821
    speed_kmh: float | None = None,
    options: RunOptions | None = None,
    *,
    run_in_progress: Callable[[int, int], None] | None = None,
    on_phase: Callable[[str], None] | None = None,
    **keywords: Any,
) -> Run:
    """Validate the options and do all the set-up of a contact simulation.

    Parameters
    ----------
    tyre : RollingTyre, RollingModel, ModalBasis, ContactSystem or str
        The tyre (:func:`contact_system`); a spec string such as "builtin:fe3d".
    road : object with ``height(xi, y)`` (m) or a road spec string
        The road surface, heights positive up in m.
    speed_kmh : float, optional
        Travel speed, km/h (required unless ``tyre`` is already at a speed).
    options : RunOptions, optional
        What the run is asked for (:mod:`contactsim.options`). Instead of it, the flat
        keywords of :func:`contactsim.contact.simulate` (``duration=``, ``dt=``, ...) are
        accepted and turned into one.
    run_in_progress : callable(done, total), optional
        Called during the rolling start's run-in (steps), the one part of the set-up that
        steps the contact loop.
    on_phase : callable(str), optional
        Called with a one-line description as each set-up phase starts (regular grid).

    Returns
    -------
    Run
        ``run.params`` (RunParams), ``run.n_steps``, ``run.result_nbytes`` and
        ``run.state_nbytes`` are known before :meth:`Run.execute` does the work.

    Raises
    ------
    ValueError
        For invalid options, a road that does not cover the run, a time step too coarse
        for the grid, or a ``table`` that would need more than 2 GiB (pass ``history=``).
    UnstableTimeStepError
        (a ValueError) When ``dt`` is above the stability limit of the discretised contact
        system (:mod:`._stability`), unless ``allow_unstable_dt``.

    Notes
    -----
    ``axle="suspension"`` (the default when the tyre model carries its rim participation
    ``Phi^T M 1_z``; docs/axle.md) lets the rim move vertically on a suspension carrying
    the prescribed load (default the model's static load). ``start="rolling"`` (default)
    starts from the end of a run-in over the road upstream (docs/start.md).
    """
    opts = run_options(options, keywords)
    _check_speed(speed_kmh)
    if opts.grid.is_regular:
        from ._regular import prepare_regular

        return prepare_regular(
            tyre, road, speed_kmh, opts, on_phase=on_phase, run_in_progress=run_in_progress
        )
    t_start = time.perf_counter()

    def phase(text: str) -> None:
        if on_phase is not None:
            on_phase(text)

    s = _Setup(opts=opts)
    n_modes = getattr(tyre, "n_modes", None) or np.size(getattr(tyre, "omega", []))
    at = f" at {speed_kmh:g} km/h" if speed_kmh is not None else ""
    phase(f"eigen-solve of the rolling tyre{at}" + (f" ({n_modes} modes)" if n_modes else ""))
    _stage_system(s, tyre, road, speed_kmh)
    eig = s.system.info.get("eigen") if isinstance(s.system.info, dict) else None
    if eig:
        how = "read from the eigen cache" if eig["source"] == "cache" else "computed"
        phase(f"eigen-solve {how} in {eig['seconds']:.2f} s")
    phase(
        f"road {s.road_spec or getattr(s.road, 'name', 'road')}, static contact and "
        f"compliances ({s.system.grid.nc} contact nodes)"
    )
    _stage_compliance(s)
    _stage_start_road(s)
    _stage_static(s)
    _stage_axle(s)
    _stage_step(s)
    _stage_kernels(s)
    _stage_run_in(s, run_in_progress)
    params = _stage_params(s)
    return NodeRun(
        params=params,
        system=s.system,
        road=s.road,
        C_tread=s.Ct,
        C_static=s.Cst,
        f_static=s.f_s,
        u_static=s.u_start,
        static_info=s.sinfo,
        t=np.arange(s.nsteps + 1) * s.dt,
        state=s.state,
        gap=s.gap,
        lcp=s.lcp_args,
        lcp_state=s.lcp_state,
        outputs=s.outputs,
        axle=s.ax,
        setup_s=time.perf_counter() - t_start,
        prehistory=s.prehistory,
        stability=s.stab,
        notes=s.notes,
        C_residual=s.Cres,
        start_info=s.start_info,
    )


def _check_speed(speed_kmh) -> None:
    """TypeError for a speed that is not a real number, ValueError for NaN, an infinity or
    a negative one (None: the tyre's own speed)."""
    if speed_kmh is None:
        return
    if isinstance(speed_kmh, bool) or not isinstance(speed_kmh, numbers.Real):
        raise TypeError(
            f"speed_kmh must be a real number in km/h, got {type(speed_kmh).__name__} {speed_kmh!r}"
        )
    if not (math.isfinite(speed_kmh) and speed_kmh >= 0):
        raise ValueError(f"speed_kmh must be a finite number >= 0 in km/h, got {speed_kmh!r}")


@dataclass(eq=False)
class _Setup:
    """What the stages of :func:`prepare_run` have computed so far (SI units)."""

    opts: RunOptions
    tyre_spec: str = ""
    road_spec: str = ""
    system: Any = None
    road: Any = None
    dt: float = 0.0
    nsteps: int = 0
    xi0: float = 0.0
    suspension: Suspension | None = None
    Cres: np.ndarray | None = None
    Ct: Any = None
    Cst: Any = None
    tread: str = "none"
    tread_thickness: float = 0.0
    k_winkler: float | None = None
    axle: str = "fixed"
    n_in: int = 0
    h_in: Any = None
    h0: Any = None
    f_s: Any = None
    road_z: float = 0.0
    sinfo: dict = field(default_factory=dict)
    rs: Any = None
    df_s: Any = None
    u_s: Any = None
    load_N: float | None = None
    w_s: float = 0.0
    lw: Any = None
    E: Any = None
    c0: Any = None
    c1: Any = None
    Cs: Any = None
    stab: Any = None
    method_name: str = ""
    hist_len: int = 0
    notes: list = field(default_factory=list)
    state: Any = None
    gap: Any = None
    lcp_args: LCPArgs | None = None
    lcp_state: Any = None
    outputs: Outputs | None = None
    ax: Axle = field(default_factory=fixed_axle)
    prehistory: Any = None
    u_start: Any = None
    start_info: dict = field(default_factory=dict)
    solve_static: Callable | None = None


def _stage_system(s: _Setup, tyre, road, speed_kmh) -> None:
    """The contact system at its speed, the road, the time step and its coverage."""
    o = s.opts
    s.suspension = Suspension(
        float(o.axle.unsprung_mass_kg), float(o.axle.stiffness_N_m), float(o.axle.damping_N_s_m)
    )
    s.tyre_spec = tyre if isinstance(tyre, str) else ""
    s.road_spec = road if isinstance(road, str) else ""
    s.system = contact_system(
        tyre,
        speed_kmh,
        steady_convective=o.tyre.steady_convective,
        **_tyre_kw(o, tyre),
    )
    s.road = as_road(road)
    grid = s.system.grid
    # the load rule, in one place (LoadOptions.for_basis): an unloaded basis given neither
    # a load nor a deflection is pressed to DEFAULT_LOAD_N
    s.opts = o = replace(o, load=o.load.for_basis(grid.is_loaded))
    V = s.system.speed
    s.dt = dt = resolve_dt(o.steps.dt_s, V)
    s.nsteps = _check_steps(o.steps.duration_s, dt)
    if V * dt > grid.spacing * (1 + 1e-9) and not o.steps.allow_coarse_dt:
        raise ValueError(
            f"dt = {dt:g} s is too coarse for the road: at V = {V:.4g} m/s the road moves "
            f"{V * dt * 1e3:.4g} mm per step, more than the contact grid spacing "
            f"{grid.spacing * 1e3:.4g} mm; use dt <= {grid.spacing / V:.3g} s, or pass "
            "allow_coarse_dt=True (--allow-coarse-dt) to accept skipped road samples"
        )
    xi0 = o.start.xi0_m
    s.xi0 = float(default_xi0(s.road, grid) if xi0 is None else xi0)
    check_road_covers(s.road, grid, V, s.nsteps * dt, s.xi0)
    # plausibility of the physical inputs against this tyre and road (issue 27)
    s.notes.extend(check_run_inputs(s.system, s.road, o, duration_s=s.nsteps * dt, xi0_m=s.xi0))


def _tyre_kw(o: RunOptions, tyre) -> dict:
    """Keywords of the rolling tyre's construction (and the eigen cache's switch)."""
    kw = o.tyre.rolling_kw()
    if not o.tyre.cache:
        kw["cache"] = False
    return kw


def _check_steps(duration: float, dt: float) -> int:
    """The number of steps of ``duration`` at ``dt``; ValueError for less than one."""
    nsteps = int(round(duration / dt))
    if nsteps < 1:
        raise ValueError(f"duration {duration} s is shorter than one step dt = {dt:.6g} s")
    return nsteps


def _stage_compliance(s: _Setup) -> None:
    """Residual flexibility, tread and static compliance (docs/residual.md), axle model.

    The structure's static compliance C_st and its per-step compliance C_s both carry the
    residual flexibility C_res of the truncated modes (quasi-static: node_disp includes
    it); the tread layer C_tread is in series."""
    o, system = s.opts, s.system
    grid = system.grid
    if o.tread.model == "viscoelastic":
        raise ValueError(
            "tread='viscoelastic' runs on a regular grid: the viscoelastic layer is the "
            "regular grid's sub-node layer (grid_mm=, CLI --grid-mm; docs/tread.md)"
        )
    s.Cres = resolve_residual(o.tyre.residual, system)
    tread = o.tread.model
    s.k_winkler = o.tread.k_winkler_N_m3
    if tread == "auto" and s.k_winkler is not None:
        tread = "winkler"  # an explicit Winkler modulus asks for the layer
    s.tread, s.tread_thickness = resolve_tread(
        tread, o.tread.thickness_m, s.Cres is not None, system.tread_thickness_m
    )
    s.Ct = tread_compliance(
        grid,
        s.tread,
        modulus=o.tread.modulus_Pa,
        thickness=s.tread_thickness if s.tread_thickness > 0 else DEFAULT_TREAD_THICKNESS,
        k_winkler=s.k_winkler,
        nu=o.tread.nu,
    )
    s.Cst = static_compliance(system)
    if s.Cres is not None:
        s.Cst = s.Cst + s.Cres
    axle = o.axle.model
    if axle is None:
        axle = "suspension" if system.rim is not None else "fixed"
    if axle == "suspension" and system.rim is None:
        raise ValueError(
            f"tyre {system.name!r} carries no rim participation (Phi^T M 1_z and the tyre "
            "mass), which axle='suspension' needs: rebuild the model (RollingModel.from_basis "
            "stores it) or pass axle='fixed' (CLI --axle fixed)"
        )
    if o.start.kind == "ramp" and axle == "suspension":
        raise ValueError(
            "start='ramp' is derived for the rim held at its height: with the moving axle "
            "use start='rolling' or 'static' (CLI --start), or axle='fixed' (--axle fixed)"
        )
    s.axle = axle


def _stage_start_road(s: _Setup) -> None:
    """The rolling start (issue 10, _start.py): the set-up is the static start at xi_in, a
    run-in of n_in steps upstream of xi0 whose end is the state at t = 0; the heights
    under the nodes at the static start."""
    o, system, grid, dt = s.opts, s.system, s.system.grid, s.dt
    V = system.speed
    s.n_in, s.h0 = 0, None
    if o.start.kind == "rolling":
        decay = 0.0
        if o.start.run_in_s is None:
            fac = (system.poles, system.L, system.R)
            if s.axle == "suspension":  # the rim's pole pair is part of the run's system
                fac = suspended_factors(system.rim, s.suspension, cache=o.tyre.cache)[:3]
            decay = run_in_time(*fac, grid.f0 > 0)
        s.n_in = run_in_steps(o.start.run_in_s, float(dt), decay)
        if s.n_in:
            road_in = RunInRoad(s.road)
            xi_in = s.xi0 - V * s.n_in * dt
            s.h_in = road_heights(road_in, grid, np.arange(s.n_in + 1) * dt, V, xi_in)
            if np.all(s.h_in == s.h_in[-1]):  # no road change under the patch: static is exact
                s.n_in, s.h0 = 0, s.h_in[-1]
    if s.h0 is None:
        s.h0 = s.h_in[0] if s.n_in else road_heights(s.road, grid, np.array([0.0]), V, s.xi0)[0]


def _stage_static(s: _Setup) -> None:
    """The static contact at the prescribed load on the road under the patch (and the ramp
    start's forces, rates and modal state at t = 0)."""
    o, system, grid = s.opts, s.system, s.system.grid
    load, deflection, tol = o.load.load_N, o.load.deflection_m, o.lcp.tol_for("nodes")
    Ct, Cst = s.Ct, s.Cst

    def solve_static(h):
        if grid.is_loaded and load is not None:
            return _loaded_to_load(system, Ct, h, load, deflection, tol, Cst)
        if s.axle == "suspension" and grid.is_loaded:
            # the prescribed load defaults to the model's static load, on the road under
            # the patch at t = 0 (not on the basis' plane, where texture would change it)
            return _loaded_to_load(system, Ct, h, float(grid.f0.sum()), deflection, tol, Cst)
        return static_contact(
            system, Ct, h, deflection=deflection, load=load, lcp="bpp", tol=tol, C_static=Cst
        )

    s.solve_static = solve_static
    s.f_s, s.road_z, s.sinfo = solve_static(s.h0)
    s.rs = None
    if o.start.kind == "ramp":
        hdot = road_rates(s.road, grid, system.speed, s.xi0, s.dt)
        if np.any(hdot != 0):
            first = (s.f_s, s.road_z, s.sinfo)
            s.rs = rolling_start(system, Ct, Cst, s.h0, hdot, solve_static, first=first)
            s.f_s, s.road_z, s.sinfo = s.rs.f, s.rs.road_z, s.rs.info
    s.df_s = s.f_s - grid.f0
    s.u_s = Cst @ s.df_s
    s.load_N = float(s.f_s.sum()) if s.axle == "suspension" else load


def _stage_axle(s: _Setup) -> None:
    """The suspended rim: one more pole pair, and its static spring deflection ``w_s``
    under ``f_s - f0`` (the spring's preload makes the suspension force the load there)."""
    if s.axle != "suspension":
        return
    system = s.system
    poles_a, L_a, R_a, s.lw = suspended_factors(system.rim, s.suspension, cache=s.opts.tyre.cache)
    s.system = replace(system, poles=poles_a, L=L_a, R=R_a)
    s.w_s = float(-2.0 * np.real((s.lw / s.system.poles) @ (s.system.R @ s.df_s)))


def _stage_step(s: _Setup) -> None:
    """FOH coefficients, the per-step compliance ``C = C_s + C_tread``, the time-step
    stability (issue 10, _stability.py), the LCP method and the history guard."""
    o, system, dt = s.opts, s.system, s.dt
    s.E, s.c0, s.c1 = foh_coefficients(system.poles, dt)
    Cs = 2.0 * np.real((system.L * s.c1) @ system.R)
    if s.Cres is not None:
        Cs = Cs + s.Cres
    s.Cs = np.ascontiguousarray(Cs)
    C = np.ascontiguousarray(s.Cs + s.Ct)
    if np.any(np.diag(C) <= 0):
        raise ValueError(
            "the contact compliance C_s + C_tread has a non-positive diagonal: with "
            "tread='none' the structure alone has almost no instantaneous compliance; use a "
            "tread model or a residual flexibility"
        )
    # everything in C beyond the modal part 2 Re(L c1 R): the tread and the residual
    C_extra = s.Ct if s.Cres is None else s.Ct + s.Cres
    # the map's contact set: the static start's, joined with the footprint on a flat road
    # at the same load. On a texture the start's set is sparse (126 of the flat patch's
    # 231 nodes on builtin:fe3d at 5 km/h), and a denser set is stiffer: its limit (3.0e-4 s
    # against 5.5e-4 s there) is the one a run meets when the patch closes; a run at 5e-4 s
    # passed the sparse set's check and its force swung between 0 and 25 kN.
    h0 = s.h0
    check_set = s.f_s > 0
    if not np.all(h0 == h0.flat[0]):
        check_set = check_set | (s.solve_static(np.full_like(h0, h0.flat[0]))[0] > 0)
    s.stab = check_time_step(
        system, C_extra, float(dt), check_set, allow_unstable_dt=o.steps.allow_unstable_dt
    )
    code, s.method_name = lcp_method_code(o.lcp.method, C)
    engine, history = o.engine.kind, o.engine.history_steps
    s.hist_len = s.nsteps if history is None else int(history)
    if engine != "recursive" and s.hist_len < 1:
        raise ValueError(f"history must be >= 1 step, got {history}")
    # the history guard: a memory shorter than g's decay
    if engine != "recursive" and history is not None:
        hrep = history_report(system, float(dt), s.hist_len, s.f_s > 0)
        if hrep.short:
            s.notes.append(hrep.message())
            warnings.warn(hrep.message(), RuntimeWarning, stacklevel=4)
    if engine == "table":
        need = 8 * (s.hist_len + 1) * system.grid.nc**2
        if need > TABLE_MEMORY_LIMIT:
            raise ValueError(
                f"the table engine would store {need / 1024**3:.1f} GiB "
                f"({s.hist_len + 1} lags x {system.grid.nc}^2): pass history= (steps) or use "
                "the recursive engine"
            )
    tol = o.lcp.tol_for("nodes")
    s.lcp_args, s.lcp_state = lcp_groups(C, code, tol, o.lcp.max_iter, s.f_s.copy())
    ctd = np.ascontiguousarray(np.diag(s.Ct))
    grid = system.grid
    u_off = np.zeros(grid.nc) if system.u_offset is None else system.u_offset
    s.gap = GapArgs(
        b=np.ascontiguousarray(grid.z_static + u_off - s.road_z - s.w_s),
        Cf0=C @ grid.f0,
        f0=grid.f0,
        Cs=s.Cs,
        ctd=ctd,
        ct_diag=bool(np.count_nonzero(s.Ct - np.diag(ctd)) == 0),
    )


def _stage_kernels(s: _Setup) -> None:
    """The outputs (row 0 the static start), the engine's state and the axle group."""
    o, system = s.opts, s.system
    engine, nc = o.engine.kind, system.grid.nc
    nt = s.nsteps + 1
    s.outputs = Outputs(
        F=np.zeros((nt, nc)),
        U=np.zeros((nt, nc)),
        RES=np.zeros(nt),
        IT=np.zeros(nt, dtype=np.int64),
        progress=np.array([0], np.int64),
    )
    rs = s.rs
    s.outputs.F[0], s.outputs.U[0] = s.f_s, (s.u_s + s.w_s if rs is None else rs.u)
    s.outputs.RES[0], s.outputs.IT[0] = s.sinfo["residual"], s.sinfo["iterations"]
    s.state = _engine_state(
        engine, system, s.dt, s.E, s.c0, s.c1, s.df_s, s.u_s + s.w_s, s.Cs, s.hist_len,
        o.engine.precision,
    )  # fmt: skip
    s.prehistory = None
    if rs is not None:
        if engine == "recursive":
            s.state.zr[:], s.state.zi[:] = rs.z0.real, rs.z0.imag
        else:
            from ._start import PreHistory

            s.prehistory = PreHistory(L=system.L, poles=system.poles, zeta=rs.zeta, dt=s.dt)
    if s.axle == "suspension":
        s.ax = _axle_group(
            engine, system, s.lw, s.dt, s.c1, s.df_s, s.w_s, s.load_N, s.suspension,
            s.hist_len, nt,
        )  # fmt: skip
    s.u_start = s.u_s if rs is None else rs.u
    s.start_info = {"run_in_steps": int(s.n_in), "run_in_s": s.n_in * s.dt, "run_in_wall_s": 0.0}


def _stage_run_in(s: _Setup, progress: Callable[[int, int], None] | None) -> None:
    """The rolling start's run-in (recursive engine, whatever the run's), from whose end
    the run starts; the convolution engines carry the run-in's modal state as a
    pre-history (as for the ramp)."""
    if not s.n_in:
        return
    o, system, dt, engine = s.opts, s.system, s.dt, s.opts.engine.kind
    susp = s.axle == "suspension"
    t_in = time.perf_counter()
    rstate = s.state
    if engine != "recursive":
        rstate = _engine_state(
            "recursive", system, dt, s.E, s.c0, s.c1, s.df_s, s.u_s + s.w_s, s.Cs, 0
        )
    rax = fixed_axle()
    if susp:
        rax = _axle_group(
            "recursive", system, s.lw, dt, s.c1, s.df_s, s.w_s, s.load_N, s.suspension, 0,
            s.n_in + 1,
        )  # fmt: skip
    with loop_blas_threads():
        rout = _run_in(
            rstate, s.gap, s.lcp_args, s.lcp_state, rax, s.outputs, s.h_in, s.n_in, progress
        )
    s.f_s = rout.F[-1].copy()
    s.outputs.F[0], s.outputs.U[0] = s.f_s, rout.U[-1]
    s.outputs.RES[0], s.outputs.IT[0] = rout.RES[-1], rout.IT[-1]
    s.u_start = rout.U[-1] - s.w_s
    df0 = s.f_s - system.grid.f0
    if engine != "recursive":
        from ._start import PreHistory

        zeta = (rstate.zr + 1j * rstate.zi) + (system.R @ df0) / system.poles
        w_e = 0.0
        nt = s.nsteps + 1
        if susp:
            w_e = float(-2.0 * np.real((s.lw / system.poles) @ (system.R @ df0)))
            s.ax = _axle_group(
                engine, system, s.lw, dt, s.c1, df0, w_e, s.load_N, s.suspension, s.hist_len,
                nt,
            )._replace(w_static=float(s.w_s))  # fmt: skip
        s.state = _engine_state(
            engine, system, dt, s.E, s.c0, s.c1, df0, s.Cst @ df0 + w_e, s.Cs, s.hist_len
        )
        s.prehistory = PreHistory(
            L=system.L, poles=system.poles, zeta=zeta, dt=float(dt), lw=s.lw if susp else None
        )
    if susp:
        s.ax.disp[0], s.ax.force[0] = rax.disp[-1], rax.force[-1]
    s.start_info["run_in_wall_s"] = time.perf_counter() - t_in
    s.sinfo = dict(s.sinfo, **s.start_info)
    del o


def _resolved_load(o: RunOptions, load_N: float | None) -> LoadOptions:  # noqa: F821
    """The load record: the static load the run carries. A deflection pressed onto a
    suspension becomes the load it produced (the suspension carries that force; a run of
    the record at that load starts from the same static state), since a record holds one
    of the two."""
    if load_N is None:
        return o.load
    return replace(o.load, load_N=float(load_N), deflection_m=None)


def _stage_params(s: _Setup) -> RunParams:
    """The resolved options and the computed values of the run."""
    o, system, grid = s.opts, s.system, s.system.grid
    engine = o.engine.kind
    k_w = s.k_winkler
    if k_w is None:
        k_w = o.tread.modulus_Pa / s.tread_thickness if s.tread_thickness > 0 else 0.0
    resolved = replace(
        o,
        steps=replace(o.steps, dt_s=float(s.dt), duration_s=s.nsteps * s.dt),
        tread=replace(
            o.tread,
            model=s.tread,
            # a tread that resolved to no layer keeps the given thickness (0 is no input)
            thickness_m=float(s.tread_thickness) or o.tread.thickness_m,
            k_winkler_N_m3=float(k_w) if k_w > 0 else None,
        ),
        axle=replace(o.axle, model=s.axle),
        start=replace(o.start, xi0_m=s.xi0),
        load=_resolved_load(o, s.load_N),
        engine=replace(o.engine, history_steps=int(s.hist_len) if engine != "recursive" else None),
        tyre=replace(o.tyre, residual="off" if s.Cres is None else "auto"),
        lcp=replace(o.lcp, tol=o.lcp.tol_for("nodes")),
    )
    return RunParams(
        tyre=system.name,
        tyre_provenance=system.provenance,
        road=str(getattr(s.road, "name", type(s.road).__name__)),
        speed_kmh=system.speed / KMH,
        speed_m_s=system.speed,
        spin_rad_s=system.spin,
        n_steps=s.nsteps,
        road_z_m=float(s.road_z),
        lcp=s.method_name,
        lcp_max_iter=int(s.lcp_args.max_iter),
        n_modes=int(system.poles.size),
        n_contact=int(grid.nc),
        loaded_basis=bool(grid.is_loaded),
        residual_flexibility=s.Cres is not None,
        options=resolved,
        tyre_spec=s.tyre_spec,
        road_spec=s.road_spec,
        stability_radius=float(s.stab.radius),
        dt_stable_max_s=s.stab.dt_max,
        top_mode_hz=float(np.max(np.abs(system.poles.imag), initial=0.0)) / (2 * np.pi),
        fe_spacing_m=float(grid.spacing),
    )


def _run_in(state, gap, lcp_args, lcp_state, ax, outputs, heights, n_in, progress=None, chunk=500):
    """Integrate the run-in of the rolling start (recursive engine) over ``heights``
    ((n_in + 1, nc) m, row 0 the static start's), updating ``state`` and ``lcp_state`` in
    place; returns its :class:`Outputs` (row 0 copied from ``outputs``). ``progress(done,
    total)`` is called after each chunk of steps."""
    nc = heights.shape[1]
    rout = Outputs(
        F=np.zeros((n_in + 1, nc)),
        U=np.zeros((n_in + 1, nc)),
        RES=np.zeros(n_in + 1),
        IT=np.zeros(n_in + 1, dtype=np.int64),
        progress=np.array([0], np.int64),
    )
    rout.F[0], rout.U[0] = outputs.F[0], outputs.U[0]
    rout.RES[0], rout.IT[0] = outputs.RES[0], outputs.IT[0]
    n = 1
    while n <= n_in:
        n1 = min(n_in + 1, n + chunk)
        status = K._run_recursive(n, n1, heights[n:n1], state, gap, lcp_args, lcp_state, rout, ax)
        if status:
            raise ContactSolveError(
                f"contact LCP failed at step {status} of the rolling start's run-in "
                f"(residual {rout.RES[status]:.3e} m): use start='static' (CLI --start "
                "static) or a looser lcp_tol",
                step=int(status),
                residual=float(rout.RES[status]),
                result=None,
            )
        n = n1
        if progress is not None:
            progress(n - 1, n_in)
    return rout


def _loaded_to_load(system, Ct, h0, load, deflection, tol, Cst):
    """Static contact of a loaded basis pressed to ``load`` (N) on the heights ``h0``: the
    road plane (the axle height) moves until the static force is the load."""
    grid = system.grid
    if deflection is not None:
        raise ValueError(
            "this tyre basis is loaded (it carries its static contact force, "
            f"{grid.f0.sum():.6g} N): deflection= applies to unloaded bases only; give load="
        )
    if not (isinstance(load, int | float) and math.isfinite(load) and load > 0):
        raise ValueError(f"load must be finite and > 0 (N), got {load}")
    Cfull = Cst + Ct
    z = grid.z_static if system.u_offset is None else grid.z_static + system.u_offset
    first_touch = float(np.min(z - h0))
    road_z = _road_for_load(Cfull, z, grid.f0, h0, float(load), first_touch, "bpp", tol, None)
    sol = _static_solve(Cfull, z - road_z, h0, grid.f0, "bpp", tol, None)
    info = {"iterations": sol.iterations, "residual": sol.residual, "method": sol.method}
    return sol.f, road_z, info


def _axle_group(engine, system, lw, dt, c1, df_s, w_s, load, suspension, hist_len, nt):
    """The :class:`Axle` of a suspended run at its static start (rim at ``w_s``, m)."""
    R, poles = system.R, system.poles
    lv = lw * poles
    nc = system.grid.nc
    if engine == "table":
        wk = lag_weights(poles, dt, hist_len)  # (K + 1, m)
        hw = 2.0 * np.real((wk * lw) @ R)
        hv = 2.0 * np.real((wk * lv) @ R)
    elif engine == "direct":
        hw = 2.0 * np.real((c1 * lw) @ R)[None, :]
        hv = 2.0 * np.real((c1 * lv) @ R)[None, :]
    else:
        hw = hv = np.zeros((0, nc))
    wbase = w_s - float(hw[0] @ df_s) if hw.shape[0] else 0.0
    vbase = -float(hv[0] @ df_s) if hv.shape[0] else 0.0
    disp = np.zeros(nt)
    force = np.zeros(nt)
    force[0] = load
    return Axle(
        active=True,
        lwr=np.ascontiguousarray(lw.real),
        lwi=np.ascontiguousarray(lw.imag),
        lvr=np.ascontiguousarray(lv.real),
        lvi=np.ascontiguousarray(lv.imag),
        hw=np.ascontiguousarray(hw),
        hv=np.ascontiguousarray(hv),
        wbase=float(wbase),
        vbase=float(vbase),
        w_static=float(w_s),
        load=float(load),
        stiffness=float(suspension.stiffness),
        damping=float(suspension.damping),
        disp=disp,
        force=force,
    )


def _engine_state(engine, system, dt, E, c0, c1, df_s, u_s, Cs, hist_len, precision="double"):
    """The engine's argument group, its state at the static start.

    Recursive: ``Lr``/``Li`` C-ordered and ``Rr``/``Ri`` column-major (the kernel walks the
    columns of R), in float32 for ``precision="single"``. Direct: float64, C-ordered.
    """
    L, R, poles = system.L, system.R, system.poles
    if engine == "table":
        return TableState(
            H=np.ascontiguousarray(impulse_table(L, R, poles, dt, hist_len)),
            hist=np.zeros((hist_len, system.grid.nc)),
            ubase=u_s - Cs @ df_s,
            dfs=df_s,
        )
    if engine == "recursive":
        ft = np.float32 if precision == "single" else np.float64
        z0 = -(R @ df_s) / poles
        rdf = R @ df_s
        return RecursiveState(
            E=E,
            c0=c0,
            c1=c1,
            Lr=np.ascontiguousarray(L.real, dtype=ft),
            Li=np.ascontiguousarray(L.imag, dtype=ft),
            Rr=np.asfortranarray(R.real, dtype=ft),
            Ri=np.asfortranarray(R.imag, dtype=ft),
            zr=np.ascontiguousarray(z0.real),
            zi=np.ascontiguousarray(z0.imag),
            rdr=np.ascontiguousarray(rdf.real),
            rdi=np.ascontiguousarray(rdf.imag),
        )
    return DirectState(
        poles=poles,
        bw=c0 + c1 * E,
        dt=float(dt),
        Lr=np.ascontiguousarray(L.real),
        Li=np.ascontiguousarray(L.imag),
        Rr=np.ascontiguousarray(R.real),
        Ri=np.ascontiguousarray(R.imag),
        hist=np.zeros((hist_len, system.grid.nc)),
        ubase=u_s - Cs @ df_s,
        dfs=df_s,
    )
