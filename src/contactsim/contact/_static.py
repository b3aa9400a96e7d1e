"""The static start of a run: steady-rolling static compliance and the static contact
solve on the road under the nodes at t = 0 (pressed by a deflection or a load when the
basis is unloaded)."""

from __future__ import annotations

import math

import numpy as np

from ._lcp import solve_lcp
from ._system import ContactSystem

__all__ = ["static_compliance", "static_contact"]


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

    a = first_touch
    fa = excess(a)
    if fa == 0.0:
        return float(a)
    if fa > 0.0:
        # a loaded basis already carries load at first touch (f0 > 0 there, and the load
        # asked may be the static load itself, hit to round-off): bracket from below, where
        # the road drops away and the force goes to 0
        d = 1e-6
        for _ in range(60):
            if excess(first_touch - d) < 0:
                break
            d *= 2.0
        else:  # pragma: no cover - the force vanishes once the road has dropped away
            raise ValueError(f"cannot bracket a load of {load} N below first touch")
        return float(brentq(excess, first_touch - d, first_touch, xtol=1e-15, rtol=1e-14))
    d = 1e-4
    for _ in range(60):
        if excess(first_touch + d) > 0:
            break
        d *= 2.0
    else:
        raise ValueError(f"cannot reach a load of {load} N: the contact grid is too small")
    return float(brentq(excess, first_touch, first_touch + d, xtol=1e-15, rtol=1e-14))
