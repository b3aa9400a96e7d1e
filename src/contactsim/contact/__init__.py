"""Time-domain tyre/road contact: contact grid, tread compliance, LCP, engines, simulate().

``simulate(tyre, road, speed_kmh=..., duration=..., dt=...)`` rolls a tyre over a road in
the vehicle frame (docs/conventions.md section 5): the Green's functions of the contact nodes as
modal factors ``g(t) = 2 Re(L diag(exp(s t)) R)``, a static contact solve on the actual
road at t = 0, then per step a predictor, the non-penetration LCP with
``C = C_s + C_tread`` and the engine update. Engines: ``recursive`` (exact first-order-hold
recursion of the modal states, the default), ``direct`` (Eq. 26 evaluated on demand and
convolved with the force history) and ``table`` (precomputed Green's function table); with
the full history the three agree to round-off. SI units throughout (m, s, N).

``simulate`` is ``prepare_run(tyre, road, speed_kmh, options).execute()``:
:func:`prepare_run` resolves the :class:`~contactsim.options.RunOptions` (or simulate's flat
keywords), does all the set-up and returns a :class:`Run` (its :class:`RunParams`, step
count and memory estimate are known before the work); :meth:`Run.execute` runs the time
loop. The contact grid is one option: the FE contact nodes (:class:`NodeRun`) or a regular
grid (``grid_mm=``, :class:`RegularRun`); both return a :class:`SimulationResult`.
"""

from ..results import RunParams
from ._convective import steady_convective_displacement
from ._fine_grid import contact_nodes_span_area
from ._foh import check_poles, foh_coefficients, impulse_table, lag_weights
from ._grid import ContactGrid, road_heights
from ._lcp import LCPError, LCPResult, load_lcp_kernel, solve_lcp
from ._prepare import TABLE_MEMORY_LIMIT, prepare_run
from ._regular import RegularRun
from ._run import ENGINES, ContactSolveError, NodeRun, Run
from ._simulate import simulate
from ._stability import UnstableTimeStepError
from ._static import static_compliance, static_contact
from ._synthetic import synthetic_system
from ._system import ContactSystem, contact_system
from ._timestep import auto_dt, grid_auto_dt, resolve_dt
from ._tread import (
    halfspace_compliance,
    layer_compliance,
    rectangle_displacement,
    tread_compliance,
    winkler_compliance,
)

__all__ = [
    "ENGINES",
    "TABLE_MEMORY_LIMIT",
    "ContactGrid",
    "ContactSolveError",
    "ContactSystem",
    "LCPError",
    "LCPResult",
    "NodeRun",
    "RegularRun",
    "Run",
    "RunParams",
    "UnstableTimeStepError",
    "auto_dt",
    "grid_auto_dt",
    "check_poles",
    "contact_system",
    "foh_coefficients",
    "halfspace_compliance",
    "impulse_table",
    "lag_weights",
    "layer_compliance",
    "prepare_run",
    "rectangle_displacement",
    "resolve_dt",
    "road_heights",
    "simulate",
    "solve_lcp",
    "load_lcp_kernel",
    "static_compliance",
    "static_contact",
    "steady_convective_displacement",
    "synthetic_system",
    "tread_compliance",
    "winkler_compliance",
    "contact_nodes_span_area",
]
