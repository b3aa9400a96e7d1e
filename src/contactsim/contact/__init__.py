"""Time-domain tyre/road contact: contact grid, tread compliance, LCP, engines, simulate()."""

from ._foh import foh_coefficients, impulse_table, lag_weights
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
    "tread_compliance",
    "winkler_compliance",
]
