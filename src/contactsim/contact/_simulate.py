"""``simulate()``: a tyre rolling over a road, step by step, in the vehicle frame.

The pipeline (docs/conventions.md section 5): Green's functions of the contact nodes as modal
factors ``(s, L, R)`` with ``g(t) = 2 Re(L diag(exp(s t)) R)``; a static contact solve on
the actual road at t = 0; then per step a predictor (everything but the unknown force),
the non-penetration LCP with ``C = C_s + C_tread``, and the update of the engine's state.
``simulate`` is ``prepare_run(...).execute(...)`` (:mod:`._prepare`, :mod:`._run`), on the
FE contact nodes or on a regular grid (``grid_mm=``, :mod:`._regular`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..options import RunOptions
from ._prepare import prepare_run

__all__ = ["simulate"]


def simulate(
    tyre: RollingTyre | RollingModel | ModalBasis | ContactSystem | str,  # noqa: F821
    road: Road | str,  # noqa: F821
    *,
    speed_kmh: float | None = None,
    options: RunOptions | None = None,
    progress: Callable[[int, int], None] | None = None,
    **keywords: Any,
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
        (5e-5 s at 80 km/h; :mod:`contactsim.contact._timestep`, docs/convergence); on a
        regular grid ``min(1e-4 s, 2 mm / V, 2 grid_mm / V)`` (9e-5 s at 1 mm, 80 km/h).
        Must satisfy ``V dt <=`` the FE nodes' spacing (on a regular grid two cells, at most
        2 mm) unless ``allow_coarse_dt``.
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
        LCP relative tolerance (default None: 1e-12 on the FE nodes, 1e-6 on a regular
        grid, :meth:`contactsim.options.LCPOptions.tol_for`) and iteration cap.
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
        instead of the FE contact nodes (docs/fine-grid.md): matrix-free, with a sub-node
        tread layer (``layer_thickness``, m), the same axle, start and result as on the FE
        nodes; its LCP tolerance is ``max(lcp_tol, 1e-10)`` (the FFT products' round-off),
        1e-6 by default (docs/convergence/lcp-tolerance.md).
        None (default): the FE-node grid.
    alpha, beta, damping_form, rolling_radius, cache
        How the rolling tyre is built: Rayleigh coefficients (1/s, s), damping form,
        rolling radius (m), the eigen cache.
    options : RunOptions, optional
        The whole request as typed groups (:mod:`contactsim.options`) instead of the
        keywords above; :meth:`RunOptions.from_keywords` maps each keyword to its field.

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
    return prepare_run(tyre, road, speed_kmh, options, **keywords).execute(progress=progress)
