"""Newton's method on the free DOFs of a :class:`~._model.TyreModel`, and load ramps with
cutback.

Residuals in N, displacements in m; the convergence test is relative to the pressure
load's norm plus 1 N.
"""

from __future__ import annotations

import numpy as np

from ._linalg import spsolve
from ._model import TyreModel

__all__ = ["FE3DConvergenceError", "newton", "ramp"]


class FE3DConvergenceError(RuntimeError):
    """Newton's method failed in the static FE solve; the message names the step and a fix."""


def newton(
    model: TyreModel, stage: str, tol: float = 1e-8, maxiter: int = 30, prescribe=None
) -> tuple[list[np.ndarray], int]:
    """Newton's method on the free DOFs; the prescribed values are already in the field.

    Convergence: ``||r_free|| <= tol * (||f_pressure|| + 1 N)``. A backtracking step
    (halving, up to 6 times) guards against NaN (inverted elements) and residual blow-up.
    On failure the field is restored to its state on entry. Returns the per-item residual
    vectors at the converged state and the iteration count.

    ``prescribe = (dofs, values)`` moves prescribed DOFs with a linear predictor: the free
    DOFs follow through the tangent of the entry state (``K11 du = -r1 - K1p dp``), so a
    road step does not start from a deep penalty penetration (or an opened contact).
    """
    u = model.u.reshape(-1)
    u_entry = u.copy()
    free = model.free
    if prescribe is not None:
        idx, val = prescribe
        parts, K = model.assemble(matrix=True)
        r = np.sum(parts, axis=0)
        dp = np.asarray(val, dtype=float) - u[idx]
        rhs = -(r[free] + K[free][:, idx] @ dp)
        du0 = spsolve(K[free][:, free].tocsr(), rhs)
        u[idx] = val
        if np.all(np.isfinite(du0)):
            u[free] += du0
    rn_prev = np.inf
    du = None
    rn = np.nan
    ref = 1.0
    it = 0
    for it in range(maxiter + 1):
        for _ in range(7):
            parts, K = model.assemble(matrix=True)
            r = np.sum(parts, axis=0)
            ref = np.linalg.norm(parts[len(model.solids)]) + 1.0
            rn = np.linalg.norm(r[free])
            if du is None or (np.isfinite(rn) and rn <= 10.0 * rn_prev):
                break
            du *= 0.5
            u[free] -= du
        if not np.isfinite(rn):
            break
        if rn <= tol * ref:
            return parts, it
        if it == maxiter:
            break
        du = spsolve(K[free][:, free].tocsr(), -r[free])
        if not np.all(np.isfinite(du)):
            break
        rn_prev = rn
        u[free] += du
    u[:] = u_entry
    raise FE3DConvergenceError(
        f"Newton's method did not converge in {stage} (residual {rn:.3e} N after {it} "
        f"iterations, tolerance {tol * ref:.3e} N); try more load steps (load_steps=), a "
        "smaller load or pressure, or a finer meridian mesh (meridian_refinement=)"
    )


def ramp(
    model: TyreModel, apply, total: float, steps: int, label: str, progress, max_cuts: int = 4
) -> int:
    """Apply ``apply(fraction)`` from 0 to 1 in ``steps`` increments with Newton, halving a
    failed increment up to ``max_cuts`` times (cutback).

    ``total`` (in the load's unit, e.g. Pa) and ``label`` only name the step in messages.
    Returns the number of converged increments (more than ``steps`` after a cutback).
    Raises :class:`FE3DConvergenceError` after ``max_cuts`` failed halvings, with the
    load restored to the last converged fraction.
    """
    done = 0.0
    inc = 1.0 / steps
    cuts = 0
    k = 0
    while done < 1.0 - 1e-12:
        nxt = min(1.0, done + inc)
        apply(nxt)
        try:
            newton(model, f"{label} at {nxt * total:.4g} of {total:.4g}")
        except FE3DConvergenceError:
            cuts += 1
            if cuts > max_cuts:
                apply(done)
                raise
            inc *= 0.5
            continue
        done = nxt
        k += 1
        progress.stage(f"{label} {min(k, steps)}/{steps}", advance=1 if k <= steps else 0)
    return k
