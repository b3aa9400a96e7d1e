"""A prepared contact run: :func:`prepare_run` does all the set-up of a simulation,
:meth:`Run.execute` runs the time loop.

Set-up (CONVENTIONS section 5): the contact system of the tyre at its speed, the road and
its coverage, the tread compliance, the static contact solve on the road at t = 0, the
first-order-hold coefficients, the per-step compliance ``C = C_s + C_tread``, the LCP
method, the engine's state arrays and the outputs. Everything the kernels need is held in
the argument groups of :mod:`._kernel_args`, so a benchmark or a sweep can time or drive
the kernels without copying any of it.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np

from .._config import DEFAULT_TREAD_MODULUS, DEFAULT_TREAD_THICKNESS, KMH
from ..results import RunParams, SimulationResult
from . import _kernels as K
from ._foh import foh_coefficients, impulse_table
from ._grid import ContactGrid, check_road_covers, default_xi0, road_heights
from ._kernel_args import (
    DirectState,
    Gap,
    LCPArgs,
    LCPState,
    Outputs,
    RecursiveState,
    TableState,
    new_counters,
)
from ._lcp import lcp_method_code
from ._static import static_compliance, static_contact
from ._system import ContactSystem, contact_system
from ._tread import resolve_residual, resolve_tread, tread_compliance

__all__ = ["ENGINES", "TABLE_MEMORY_LIMIT", "ContactSolveError", "Run", "prepare_run"]

ENGINES = ("recursive", "direct", "table")
#: refuse a ``table`` larger than this many bytes unless ``history`` is given
TABLE_MEMORY_LIMIT = 2 * 1024**3
#: kernel of each engine, looked up in :mod:`._kernels` when a run executes
_KERNELS = {"recursive": "_run_recursive", "direct": "_run_direct", "table": "_run_table"}


class ContactSolveError(RuntimeError):
    """The contact LCP failed at a step. ``.result`` holds the steps computed before it
    (a :class:`contactsim.results.SimulationResult`), ``.step`` and ``.residual`` say
    where and how badly."""

    def __init__(
        self,
        message: str,
        *,
        step: int,
        residual: float,
        result: SimulationResult | None = None,
    ) -> None:
        super().__init__(message)
        self.step = step
        self.residual = residual
        self.result = result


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


def _check_chunk(chunk) -> None:
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk must be a positive number of steps, got {chunk!r}")


def _nbytes(*groups: NamedTuple) -> int:
    seen: dict[int, int] = {}
    for g in groups:
        for v in g:
            if isinstance(v, np.ndarray):
                seen[id(v)] = v.nbytes
    return sum(seen.values())


@dataclass(eq=False)
class Run:
    """A contact simulation ready to execute (made by :func:`prepare_run`).

    Attributes
    ----------
    params : RunParams
        The run's parameters (units in the field names).
    system : ContactSystem
        Modal factors and contact grid of the tyre at its speed.
    road : object
        The road (``height(xi, y)`` in m).
    C_tread : (nc, nc) array
        Tread compliance, m/N (the layer only).
    C_static : (nc, nc) array
        Steady-rolling static compliance of the structure, m/N (with the residual
        flexibility when one is applied).
    f_static : (nc,) array
        Static contact forces on the road at t = 0, N.
    u_static : (nc,) array
        Static displacement from the basis' static state, ``C_static (f_static - f0)``,
        m (without the steady convective offset).
    static_info : dict
        ``iterations``, ``residual`` (m) and ``method`` of the static LCP.
    t : (n_steps + 1,) array
        Output times, s (row 0 is the static start).
    state : RecursiveState, TableState or DirectState
        The engine's kernel arguments (its state arrays are updated by :meth:`execute`).
    gap : Gap
        Gap and displacement terms of the kernels.
    lcp : LCPArgs
        The per-step LCP (``C = C_s + C_res + C_tread``, solver, tolerance, cap).
    lcp_state : LCPState
        Warm start and cache of the LCP solver (updated by :meth:`execute`).
    outputs : Outputs
        Preallocated output rows (row 0 holds the static start).
    setup_s : float
        Wall time of the set-up, s (part of the result's ``runtime_s``).
    C_residual : (nc, nc) array or None
        Residual flexibility of the truncated modes added to ``C_static`` and to the
        per-step ``C_s``, m/N (None: none applied).
    """

    params: RunParams
    system: ContactSystem
    road: Any
    C_tread: np.ndarray
    C_static: np.ndarray
    f_static: np.ndarray
    u_static: np.ndarray
    static_info: dict
    t: np.ndarray
    state: RecursiveState | TableState | DirectState
    gap: Gap
    lcp: LCPArgs
    lcp_state: LCPState
    outputs: Outputs
    setup_s: float = 0.0
    C_residual: np.ndarray | None = None
    _executed: bool = field(default=False, repr=False)

    @property
    def grid(self) -> ContactGrid:
        """The contact grid (:class:`ContactGrid`)."""
        return self.system.grid

    @property
    def n_steps(self) -> int:
        """Time steps after the static start."""
        return self.params.n_steps

    @property
    def u_offset(self) -> np.ndarray:
        """Constant displacement added to every output row, (nc,) m (the steady convective
        response, zeros without it)."""
        u = self.system.u_offset
        return np.zeros(self.grid.nc) if u is None else u

    @property
    def kernel(self) -> Callable:
        """The engine's compiled kernel, ``kernel(n0, n1, heights, *kernel_args)``."""
        return getattr(K, _KERNELS[self.params.engine])

    @property
    def kernel_args(self) -> tuple:
        """``(state, gap, lcp, lcp_state, outputs)``: the kernel's argument groups."""
        return (self.state, self.gap, self.lcp, self.lcp_state, self.outputs)

    @property
    def result_nbytes(self) -> int:
        """Bytes of the arrays of the :class:`SimulationResult` of the full run (its
        ``node_force`` is the run's output buffer, counted here and in ``state_nbytes``)."""
        nt, nc = self.t.size, self.grid.nc
        return 8 * (nt * (2 * nc + 7) + 7 * nc)

    @property
    def state_nbytes(self) -> int:
        """Bytes of the arrays held for the kernels (engine state, compliances, outputs)."""
        return _nbytes(*self.kernel_args)

    def load_kernel(self) -> float:
        """Compile the engine's kernel, or load it from the Numba cache, before the loop.

        A call over an empty step range: it runs no step and changes no state, so the loop
        of :meth:`execute` starts at once and a caller can report (and interrupt) this
        phase on its own. Returns the wall time it took, s.
        """
        t0 = time.perf_counter()
        empty = np.zeros((0, self.grid.nc))
        status = self.kernel(1, 1, empty, *self.kernel_args)
        if status:  # pragma: no cover - an empty range cannot fail
            raise RuntimeError(f"the {self.params.engine} kernel failed on an empty range")
        return time.perf_counter() - t0

    def execute(
        self, progress: Callable[[int, int], None] | None = None, chunk: int = 500
    ) -> SimulationResult:
        """Run the time loop (once per prepared run).

        Parameters
        ----------
        progress : callable(done, total), optional
            Called after each chunk with the number of steps done and the total.
        chunk : int
            Steps per compiled call (road heights are sampled per chunk: bounded memory).

        Returns
        -------
        SimulationResult
            With ``run_params`` and the ``params`` dict; ``result.interrupted`` is True
            when Ctrl-C stopped the run (the steps computed before it are kept).

        Raises
        ------
        ContactSolveError
            When the LCP fails; its ``.result`` holds the steps computed before the failure.
        RuntimeError
            When the run was executed already (its state holds the end of that run).
        """
        _check_chunk(chunk)
        if self._executed:
            raise RuntimeError(
                "this Run was executed already (its state arrays hold the end of that run): "
                "prepare a new one with prepare_run"
            )
        self._executed = True
        t_exec = time.perf_counter()
        p = self.params
        kernel = self.kernel
        args = self.kernel_args
        out = self.outputs
        grid, road, t, u_off = self.grid, self.road, self.t, self.u_offset
        V, xi0, dt = p.speed_m_s, p.xi0_m, p.dt_s
        legacy = p.legacy_params()

        def build(n_rows: int, interrupted: bool = False) -> SimulationResult:
            params = dict(legacy)
            params["runtime_s"] = self.setup_s + (time.perf_counter() - t_exec)
            params["interrupted"] = interrupted
            params["steps"] = n_rows - 1
            return SimulationResult.from_arrays(
                t=t[:n_rows],
                node_force=out.F[:n_rows],
                node_disp=out.U[:n_rows] + u_off,
                residual=out.RES[:n_rows],
                iterations=out.IT[:n_rows],
                node_xy=grid.xy,
                node_z=grid.z_static,
                node_area=grid.area,
                node_ids=grid.node_ids,
                f0=self.gap.f0,
                static_disp=self.u_static + u_off,
                params=params,
                run_params=p,
            )

        nt = t.size
        nsteps = nt - 1
        n = 1
        try:
            while n < nt:
                n1 = min(nt, n + chunk)
                heights = road_heights(road, grid, t[n:n1], V, xi0)
                status = kernel(n, n1, heights, *args)
                if status:
                    part = build(int(status))
                    raise ContactSolveError(
                        f"contact LCP ({p.lcp}) failed at step {status} (t = "
                        f"{status * dt:.6g} s): residual {out.RES[status]:.3e} m after "
                        f"{abs(int(out.IT[status]))} iterations (tol {p.lcp_tol:g} relative); "
                        f"the static start and the {status - 1} steps after it are in this "
                        "error's .result. Try lcp='bpp', a larger lcp_max_iter or a looser "
                        "lcp_tol",
                        step=int(status),
                        residual=float(out.RES[status]),
                        result=part,
                    )
                n = n1
                if progress is not None:
                    progress(n - 1, nsteps)
        except KeyboardInterrupt:
            done = int(out.progress[0])
            return build(done + 1 if done > 0 else 1, interrupted=True)
        return build(nt)


def prepare_run(
    tyre: RollingTyre | RollingModel | ModalBasis | ContactSystem | str,  # noqa: F821
    road: Road | str,  # noqa: F821
    *,
    speed_kmh: float | None = None,
    duration: float,
    dt: float = 1e-4,
    engine: str = "recursive",
    tread: str = "auto",
    tread_modulus: float = DEFAULT_TREAD_MODULUS,
    tread_thickness: float = DEFAULT_TREAD_THICKNESS,
    k_winkler: float | None = None,
    nu: float = 0.5,
    residual: np.ndarray | str | None = "auto",
    deflection: float | None = None,
    load: float | None = None,
    history: int | None = None,
    xi0: float | None = None,
    lcp: str = "auto",
    lcp_tol: float = 1e-12,
    lcp_max_iter: int | None = None,
    allow_coarse_dt: bool = False,
    steady_convective: bool = False,
    **tyre_kw,
) -> Run:
    """Validate the options and do all the set-up of a contact simulation.

    The parameters are those of :func:`contactsim.contact.simulate` (which is
    ``prepare_run(...).execute(progress=..., chunk=...)``), without ``progress`` and
    ``chunk``. Units: speed km/h, times s, lengths m, forces N, moduli Pa.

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
    """
    t_start = time.perf_counter()
    if engine not in ENGINES:
        raise ValueError(f"unknown engine {engine!r}: use one of {', '.join(ENGINES)}")
    for name, v in (("duration", duration), ("dt", dt)):
        if not (isinstance(v, int | float) and math.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be a finite positive time in s, got {v!r}")
    nsteps = int(round(duration / dt))
    if nsteps < 1:
        raise ValueError(f"duration {duration} s is shorter than one step dt = {dt} s")
    tyre_spec = tyre if isinstance(tyre, str) else ""
    road_spec = road if isinstance(road, str) else ""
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

    # ---- compliances (docs/residual.md): the structure's static compliance C_st and its
    # per-step compliance C_s both carry the residual flexibility C_res of the truncated
    # modes (quasi-static: node_disp includes it); the tread layer C_tread is in series.
    Cres = resolve_residual(residual, system)
    if tread == "auto" and k_winkler is not None:
        tread = "winkler"  # an explicit Winkler modulus asks for the layer
    tread, tread_thickness = resolve_tread(
        tread, tread_thickness, Cres is not None, system.tread_thickness_m
    )
    Ct = tread_compliance(
        grid,
        tread,
        modulus=tread_modulus,
        thickness=tread_thickness if tread_thickness > 0 else DEFAULT_TREAD_THICKNESS,
        k_winkler=k_winkler,
        nu=nu,
    )
    h0 = road_heights(road, grid, np.array([0.0]), V, xi0)[0]
    Cst = static_compliance(system)
    if Cres is not None:
        Cst = Cst + Cres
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
    Cs = 2.0 * np.real((L * c1) @ R)
    if Cres is not None:
        Cs = Cs + Cres
    Cs = np.ascontiguousarray(Cs)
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

    hist_len = nsteps if history is None else int(history)
    if engine != "recursive" and hist_len < 1:
        raise ValueError(f"history must be >= 1 step, got {history}")
    if engine == "table":
        need = 8 * (hist_len + 1) * nc * nc
        if need > TABLE_MEMORY_LIMIT:
            raise ValueError(
                f"the table engine would store {need / 1024**3:.1f} GiB "
                f"({hist_len + 1} lags x {nc}^2): pass history= (steps) or use the "
                "recursive engine"
            )

    nt = nsteps + 1
    outputs = Outputs(
        F=np.zeros((nt, nc)),
        U=np.zeros((nt, nc)),
        RES=np.zeros(nt),
        IT=np.zeros(nt, dtype=np.int64),
        progress=np.array([0], np.int64),
    )
    outputs.F[0], outputs.U[0] = f_s, u_s
    outputs.RES[0], outputs.IT[0] = sinfo["residual"], sinfo["iterations"]
    f = f_s.copy()
    lcp_state = LCPState(
        f=f,
        w=np.empty(nc),
        act=f > 0,
        cidx=np.zeros(nc, np.int64),
        cinv=np.zeros((nc, nc)),
        counters=new_counters(),
    )
    lcp_args = LCPArgs(
        C=C,
        cdiag=np.ascontiguousarray(np.diag(C)),
        method=code,
        tol=float(lcp_tol),
        max_iter=int(max_iter),
    )
    ctd = np.ascontiguousarray(np.diag(Ct))
    gap = Gap(
        b=np.ascontiguousarray(grid.z_static + u_off - road_z),
        Cf0=C @ f0,
        f0=f0,
        Cs=Cs,
        ctd=ctd,
        ct_diag=bool(np.count_nonzero(Ct - np.diag(ctd)) == 0),
    )
    state = _engine_state(engine, system, dt, E, c0, c1, df_s, u_s, Cs, hist_len)

    params = RunParams(
        tyre=system.name,
        tyre_provenance=system.provenance,
        road=str(getattr(road, "name", type(road).__name__)),
        speed_kmh=V / KMH,
        speed_m_s=V,
        spin_rad_s=system.spin,
        dt_s=float(dt),
        duration_s=float(duration),
        n_steps=nsteps,
        engine=engine,
        history_steps=int(hist_len) if engine != "recursive" else 0,
        tread=tread,
        tread_modulus_Pa=float(tread_modulus),
        tread_thickness_m=float(tread_thickness),
        k_winkler_N_m3=float(
            k_winkler
            if k_winkler is not None
            else (tread_modulus / tread_thickness if tread_thickness > 0 else 0.0)
        ),
        nu=float(nu),
        residual_flexibility=Cres is not None,
        deflection_m=None if deflection is None else float(deflection),
        load_N=None if load is None else float(load),
        road_z_m=float(road_z),
        xi0_m=float(xi0),
        lcp=method_name,
        lcp_tol=float(lcp_tol),
        lcp_max_iter=int(max_iter),
        n_modes=int(m),
        n_contact=int(nc),
        loaded_basis=bool(grid.is_loaded),
        allow_coarse_dt=bool(allow_coarse_dt),
        steady_convective=system.u_offset is not None,
        tyre_spec=tyre_spec,
        road_spec=road_spec,
    )
    return Run(
        params=params,
        system=system,
        road=road,
        C_tread=Ct,
        C_static=Cst,
        f_static=f_s,
        u_static=u_s,
        static_info=sinfo,
        t=np.arange(nt) * dt,
        state=state,
        gap=gap,
        lcp=lcp_args,
        lcp_state=lcp_state,
        outputs=outputs,
        setup_s=time.perf_counter() - t_start,
        C_residual=Cres,
    )


def _engine_state(engine, system, dt, E, c0, c1, df_s, u_s, Cs, hist_len):
    """The engine's argument group, its state at the static start."""
    L, R, poles = system.L, system.R, system.poles
    if engine == "table":
        return TableState(
            H=np.ascontiguousarray(impulse_table(L, R, poles, dt, hist_len)),
            hist=np.zeros((hist_len, system.grid.nc)),
            ubase=u_s - Cs @ df_s,
            dfs=df_s,
        )
    Lr, Li = np.ascontiguousarray(L.real), np.ascontiguousarray(L.imag)
    Rr, Ri = np.ascontiguousarray(R.real), np.ascontiguousarray(R.imag)
    if engine == "recursive":
        z0 = -(R @ df_s) / poles
        rdf = R @ df_s
        return RecursiveState(
            E=E,
            c0=c0,
            c1=c1,
            Lr=Lr,
            Li=Li,
            Rr=Rr,
            Ri=Ri,
            zr=np.ascontiguousarray(z0.real),
            zi=np.ascontiguousarray(z0.imag),
            rdr=np.ascontiguousarray(rdf.real),
            rdi=np.ascontiguousarray(rdf.imag),
        )
    return DirectState(
        poles=poles,
        bw=c0 + c1 * E,
        dt=float(dt),
        Lr=Lr,
        Li=Li,
        Rr=Rr,
        Ri=Ri,
        hist=np.zeros((hist_len, system.grid.nc)),
        ubase=u_s - Cs @ df_s,
        dfs=df_s,
    )
