"""Time-domain tyre/road contact: contact grid, tread compliance, LCP, engines, simulate().

``simulate(tyre, road, speed_kmh=..., duration=..., dt=...)`` rolls a tyre over a road in
the vehicle frame (CONVENTIONS section 5): the Green's functions of the contact nodes as
modal factors ``g(t) = 2 Re(L diag(exp(s t)) R)``, a static contact solve on the actual
road at t = 0, then per step a predictor, the non-penetration LCP with
``C = C_s + C_tread`` and the engine update. Engines: ``recursive`` (exact first-order-hold
recursion of the modal states, the default), ``direct`` (Eq. 26 evaluated on demand and
convolved with the force history) and ``table`` (precomputed Green's function table); with
the full history the three agree to round-off. SI units throughout (m, s, N).
"""

from ._convective import steady_convective_displacement
from ._foh import check_poles, foh_coefficients, impulse_table, lag_weights
from ._grid import ContactGrid, road_heights
from ._lcp import LCPError, LCPResult, solve_lcp
from ._simulate import (
    ENGINES,
    ContactSolveError,
    ContactSystem,
    contact_system,
    simulate,
    static_compliance,
    static_contact,
)
from ._synthetic import synthetic_system
from ._tread import (
    halfspace_compliance,
    layer_compliance,
    rectangle_displacement,
    tread_compliance,
    winkler_compliance,
)

__all__ = [
    "ENGINES",
    "ContactGrid",
    "ContactSolveError",
    "ContactSystem",
    "LCPError",
    "LCPResult",
    "check_poles",
    "contact_system",
    "foh_coefficients",
    "halfspace_compliance",
    "impulse_table",
    "lag_weights",
    "layer_compliance",
    "rectangle_displacement",
    "road_heights",
    "simulate",
    "solve_lcp",
    "static_compliance",
    "static_contact",
    "steady_convective_displacement",
    "synthetic_system",
    "tread_compliance",
    "winkler_compliance",
]
