"""``simulate()``: a tyre rolling over a road, step by step, in the vehicle frame.

The pipeline (CONVENTIONS section 5): Green's functions of the contact nodes as modal
factors ``(s, L, R)`` with ``g(t) = 2 Re(L diag(exp(s t)) R)``; a static contact solve on
the actual road at t = 0; then per step a predictor (everything but the unknown force),
the non-penetration LCP with ``C = C_s + C_tread``, and the update of the engine's state.
``simulate`` is ``prepare_run(...).execute(...)`` (:mod:`._run`).

The names this module defined before the set-up moved to :mod:`._system`, :mod:`._static`
and :mod:`._run` are still importable from it.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .._config import DEFAULT_TREAD_MODULUS, DEFAULT_TREAD_THICKNESS
from ._run import ENGINES, TABLE_MEMORY_LIMIT, ContactSolveError, _check_chunk, prepare_run
from ._static import static_compliance, static_contact
from ._system import ContactSystem, contact_system
from ._timestep import resolve_dt

__all__ = [
    "ContactSystem",
    "ContactSolveError",
    "ENGINES",
    "TABLE_MEMORY_LIMIT",
    "prepare_fine_grid",
    "simulate",
    "contact_system",
    "static_compliance",
    "static_contact",
]


def simulate(
    tyre: RollingTyre | RollingModel | ModalBasis | ContactSystem | str,  # noqa: F821
    road: Road | str,  # noqa: F821
    *,
    speed_kmh: float | None = None,
    duration: float,
    dt: float | str = "auto",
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
    chunk: int = 500,
    progress: Callable[[int, int], None] | None = None,
    steady_convective: bool = False,
    start: str = "rolling",
    run_in: float | None = None,
    allow_unstable_dt: bool = False,
    axle: str | None = None,
    unsprung_mass: float = 35.0,
    suspension_stiffness: float = 25.0e3,
    suspension_damping: float = 1.5e3,
    precision: str = "double",
    grid_mm: float | None = None,
    **tyre_kw,
) -> SimulationResult:  # noqa: F821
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
    dt : float or "auto"
        Time step, s. ``"auto"`` (default): ``min(1e-4 s, 1.1 mm / V)``, the step at which
        the convergence study puts the band levels within 1 dB up to 1 kHz on texture
        (5e-5 s at 80 km/h; :mod:`contactsim.contact._timestep`, docs/convergence). Must
        satisfy ``V dt <= contact grid spacing`` unless ``allow_coarse_dt``.
    engine : {"recursive", "direct", "table"}
        ``recursive`` (default): exact FOH recursion of the modal states. ``direct``:
        convolution of the force history with Eq. (26) evaluated on demand. ``table``:
        convolution with a precomputed Green's function table. With the full history the
        three agree to round-off.
    tread : {"auto", "winkler", "halfspace", "layer", "none"}
        Local tread compliance (:mod:`contactsim.contact._tread`). ``"auto"`` (default):
        a Winkler layer, of only the tread thickness the model does not mesh when a
        residual flexibility is applied (none for the FE tyres, whose 10 mm tread is
        meshed: no rubber counted twice; docs/residual.md).
    tread_modulus, tread_thickness : float
        Tread rubber modulus (Pa, default 5 MPa) and thickness (m, default 8 mm).
    k_winkler : float, optional
        Winkler modulus (N/m^3), default ``tread_modulus / tread_thickness`` = 6.25e8.
    nu : float
        Poisson's ratio of the half-space / layer tread.
    residual : "auto", "off", None or (nc, nc) array
        Residual static flexibility of the truncated modes on the contact nodes, m/N,
        added to the structure's compliance. ``"auto"`` (default): the model's own
        (the shipped FE and the ring tyres carry one; none otherwise); ``"off"``/None:
        none (the behaviour before 0.2); an array: that one.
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
    start : {"rolling", "static", "ramp"}
        Initial state (:mod:`contactsim.contact._start`, docs/start.md). "rolling"
        (default): the end of a run-in of ``run_in`` s over the road upstream of ``xi0``
        from a static start, so the run starts as if it had been rolling for that long (on
        the main job's texture its start-up error against a run started 0.2 s upstream is
        below a tenth of the static start's; on a smooth sine below 1e-3 of the
        peak-to-peak). "static": static equilibrium on the road at t = 0 (the default up to
        0.2). "ramp": the road's height and rate under every node (0.2's "rolling"; worse
        than "static" on texture; fixed axle only).
    run_in : float, optional
        Run-in of the rolling start, s; default the time in which the patch's
        impulse-response envelope decays to 1 % (0.16 s for ``builtin:fe3d`` at 80 km/h
        with a fixed axle, 0.20 s suspended); 0 gives the static start.
    allow_unstable_dt : bool
        Run a dt above the stability limit of the discretised contact system (the spectral
        radius of its step map exceeds 1, :mod:`contactsim.contact._stability`); refused
        by default with the largest safe dt named.
    axle : {None, "suspension", "fixed"}
        ``"suspension"``: the rim moves vertically on a suspension carrying the prescribed
        ``load`` (docs/axle.md); ``"fixed"``: the rim is held at its static height (0.1.0's
        behaviour). None (default): suspension when the model carries its rim participation
        (the shipped and built-in tyres do), else fixed.
    unsprung_mass, suspension_stiffness, suspension_damping : float
        The suspension of a compact car's corner: rim, hub and brake mass besides the tyre
        (kg, default 35), spring rate at the wheel (N/m, 25e3), damper rate (N s/m, 1.5e3).
    precision : {"double", "single"}
        Storage of the recursive engine's factors L and R: float64 (default) or float32
        (the modal state, the LCP and the outputs stay float64; on the main job the total
        force differs by 7.8e-7 of its peak-to-peak).
    grid_mm : float, optional
        Solve the contact on a regular grid of this spacing (mm) over the static patch
        instead of the FE contact nodes (issue 16, docs/fine-grid.md): matrix-free, with
        a sub-node tread layer, fixed axle, recursive engine; returns a
        :class:`~contactsim.contact._fine_run.FineResult` (total force, active count,
        iterations per step); its LCP tolerance is ``max(lcp_tol, 1e-10)`` (the FFT
        products' round-off). None (default): the FE-node grid.
    **tyre_kw
        Options for building a ``RollingTyre`` (alpha 1/s, beta s, damping_form, ...).

    Returns
    -------
    SimulationResult
        ``result.interrupted`` is True when Ctrl-C stopped the run (the steps computed
        before it are kept); ``result.run_params`` holds the typed :class:`RunParams`.

    Raises
    ------
    ContactSolveError
        When the LCP fails; its ``.result`` holds the steps computed before the failure.
    """
    _check_chunk(chunk)
    if grid_mm is not None:
        return _simulate_fine_grid(
            tyre,
            road,
            grid_mm,
            speed_kmh=speed_kmh,
            duration=duration,
            dt=dt,
            engine=engine,
            tread=tread,
            tread_modulus=tread_modulus,
            nu=nu,
            residual=residual,
            load=load,
            deflection=deflection,
            xi0=xi0,
            lcp_tol=lcp_tol,
            lcp_max_iter=lcp_max_iter,
            start=start,
            axle=axle,
            allow_coarse_dt=allow_coarse_dt,
            allow_unstable_dt=allow_unstable_dt,
            progress=progress,
            **tyre_kw,
        )
    run = prepare_run(
        tyre,
        road,
        speed_kmh=speed_kmh,
        duration=duration,
        dt=dt,
        engine=engine,
        tread=tread,
        tread_modulus=tread_modulus,
        tread_thickness=tread_thickness,
        k_winkler=k_winkler,
        nu=nu,
        residual=residual,
        deflection=deflection,
        load=load,
        history=history,
        xi0=xi0,
        lcp=lcp,
        lcp_tol=lcp_tol,
        lcp_max_iter=lcp_max_iter,
        allow_coarse_dt=allow_coarse_dt,
        steady_convective=steady_convective,
        start=start,
        run_in=run_in,
        allow_unstable_dt=allow_unstable_dt,
        axle=axle,
        unsprung_mass=unsprung_mass,
        suspension_stiffness=suspension_stiffness,
        suspension_damping=suspension_damping,
        precision=precision,
        **tyre_kw,
    )
    return run.execute(progress=progress, chunk=chunk)


def _simulate_fine_grid(tyre, road, grid_mm, *, progress=None, **kw):
    """``simulate(grid_mm=...)``: :func:`prepare_fine_grid` then its time loop."""
    return prepare_fine_grid(tyre, road, grid_mm, **kw).execute(progress=progress)


def prepare_fine_grid(
    tyre: RollingTyre | RollingModel | ModalBasis | ContactSystem | str,  # noqa: F821
    road: Road | str,  # noqa: F821
    grid_mm: float,
    *,
    engine: str = "recursive",
    tread: str = "auto",
    deflection: float | None = None,
    start: str = "static",
    axle: str | None = "fixed",
    allow_coarse_dt: bool = False,
    lcp_tol: float = 1e-8,
    dt: float | str = "auto",
    **kw,
) -> FineRun:  # noqa: F821
    """Set up a fine-grid run as ``simulate(grid_mm=...)`` would (the same refusals and
    time-step guard), without stepping it: a :class:`~contactsim.contact._fine_run.FineRun`
    whose ``execute(progress)`` runs the loop (the CLI sets up, then steps with a progress
    bar and keeps what was done on an interrupt).

    Parameters
    ----------
    tyre, road, grid_mm, **kw
        As :func:`simulate` with ``grid_mm`` (speed km/h, times s, grid spacing mm).
    engine, tread, deflection, start, axle
        Accepted only at the values the fine grid implements (``ValueError`` otherwise).
    dt : float or "auto"
        Time step, s; ``"auto"``: ``min(1e-4 s, 1.1 mm / V, grid_mm / V)`` (simulate's
        default, and no more than one grid spacing of road per step).
    allow_coarse_dt : bool
        Allow a step that moves the road more than one grid spacing.
    lcp_tol : float
        Relative LCP tolerance (floored at 1e-10).
    """
    from ._fine_run import prepare_fine

    refused = {
        "engine": (engine, "recursive"),
        "tread": (tread, "auto"),
        "start": (start, "static"),
    }
    for name, (value, only) in refused.items():
        if value != only:
            raise ValueError(f"grid_mm runs {name}={only!r} only (pass it), got {value!r}")
    if axle not in (None, "fixed"):
        raise ValueError(f"grid_mm runs a fixed axle only (axle='fixed'), got {axle!r}")
    if deflection is not None:
        raise ValueError("grid_mm presses a basis by load= (N), not deflection=")
    from ._fine_grid import check_grid_mm

    check_grid_mm(grid_mm)  # before dt auto divides by it
    speed = kw["speed_kmh"] / 3.6 if kw.get("speed_kmh") is not None else getattr(tyre, "speed", 0)
    auto = isinstance(dt, str) and dt == "auto"
    dt = resolve_dt(dt, float(speed))
    if auto and speed > 0:
        # "auto" on a fine grid: also no more than one grid spacing of road per step
        dt = min(dt, float(grid_mm) * 1e-3 / float(speed))
    if not allow_coarse_dt and speed * dt > float(grid_mm) * 1e-3 * (1 + 1e-9):
        raise ValueError(
            f"dt = {dt:.4g} s moves the road {speed * dt * 1e3:.3g} mm per step, "
            f"more than the {grid_mm:g} mm grid: use dt <= {float(grid_mm) * 1e-3 / speed:.3g} s "
            "or pass allow_coarse_dt=True (--allow-coarse-dt)"
        )
    return prepare_fine(
        tyre, road, grid_mm=float(grid_mm), dt=dt, lcp_tol=max(float(lcp_tol), 1e-10), **kw
    )
