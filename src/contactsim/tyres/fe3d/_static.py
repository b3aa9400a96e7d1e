"""The static stage: inflation by follower pressure, then the road pushed up with secant
force control to the target load, the static contact forces read from the converged
residual.

Loads in N, pressure in Pa, displacements and road height in m.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ._geometry import TyreMesh, contact_candidates
from ._materials import TyreMaterials
from ._model import TyreModel
from ._newton import FE3DConvergenceError, newton, ramp
from ._progress import Progress

__all__ = ["FE3DBuild", "static_solve"]


@dataclass
class FE3DBuild:
    """Everything the static stage computes (input of the eigen stage and of the cache).

    Displacements ``u_inflated`` (inflated only) and ``u_static`` (loaded) are
    (n_points, 3) m; ``static_force`` (n_points, 3) N, upward road force (None unloaded);
    ``road_z`` the road height, m; ``deflection`` the road travel beyond the first touch, m;
    ``load_curve`` rows (road travel m, force N); ``seconds`` stage wall times, s.
    """

    mesh: TyreMesh
    u_inflated: np.ndarray
    u_static: np.ndarray
    static_force: np.ndarray | None
    road_z: float | None
    deflection: float
    load_curve: np.ndarray
    n_dof: int
    free_dofs: np.ndarray
    contact_nodes: np.ndarray
    seconds: dict


def static_solve(
    tm: TyreMesh,
    materials: TyreMaterials,
    load_N: float,
    pressure_Pa: float,
    half_angle_deg: float,
    load_steps: int,
    inflation_steps: int,
    force_rtol: float,
    progress: Progress,
) -> tuple[FE3DBuild, TyreModel]:
    """Inflate the tyre and, for ``load_N > 0``, load it on the rigid road.

    Parameters
    ----------
    tm : TyreMesh
        The revolved mesh.
    materials : TyreMaterials
        Region materials.
    load_N : float
        Vertical load, N (0: inflate only).
    pressure_Pa : float
        Inflation pressure, Pa.
    half_angle_deg : float
        Half-angle of the potential contact zone, deg (its tread nodes meet the road).
    load_steps, inflation_steps : int
        Load and pressure increments.
    force_rtol : float
        Relative tolerance of the secant force control on the final load.
    progress : Progress
        Stage reporting.

    Returns
    -------
    (FE3DBuild, TyreModel)
        The static state and the model in it (road still attached when loaded).

    Raises
    ------
    FE3DConvergenceError
        If Newton's method or the secant force control fails.
    """
    t0 = time.perf_counter()
    model = TyreModel(tm, materials, pressure_Pa)
    secs = {"setup": time.perf_counter() - t0}
    # ---- inflation by follower pressure, ramped
    t1 = time.perf_counter()
    n_done = ramp(
        model,
        lambda frac: model.pressure.update(pressure_Pa * frac),
        pressure_Pa,
        inflation_steps,
        "inflation (Pa)",
        progress,
    )
    if n_done < inflation_steps:
        progress.stage("inflation", advance=inflation_steps - n_done)
    u_infl = model.u[: tm.n_points].copy()
    secs["inflation"] = time.perf_counter() - t1
    contact_nodes = contact_candidates(tm, half_angle_deg)
    static_force = None
    road_z = None
    deflection = 0.0
    curve = [(0.0, 0.0)]
    if load_N > 0:
        t2 = time.perf_counter()
        _, K = model.assemble(matrix=True, items=model.solids)
        kz = K.diagonal()[3 * contact_nodes + 2]
        model.add_contact(contact_nodes, multiplier=20.0 * float(np.mean(kz)))
        z_c = model.mesh.points[model.centre, 2]
        z_low = float(np.min(tm.points[contact_nodes, 2] + u_infl[contact_nodes, 2]))
        d0 = z_low - z_c  # plane touches the lowest tread node
        cdofs = 3 * model.centre + np.arange(3)
        k_guess = 1.5e5  # N/m, a first guess of the vertical stiffness
        d_prev, f_prev = 0.0, 0.0
        parts = None
        for step in range(1, load_steps + 1):
            target = load_N * step / load_steps
            last = step == load_steps
            rtol = force_rtol if last else 0.02
            # secant on the road displacement: predict from the last two converged states
            d = d_prev + (target - f_prev) / k_guess
            history = []
            for _sec in range(30):
                label = (
                    f"load step {step}/{load_steps} (target {target:.1f} N, road +{d * 1e3:.3f} mm)"
                )
                try:
                    parts, _ = newton(model, label, prescribe=(cdofs, np.array([0.0, 0.0, d0 + d])))
                except FE3DConvergenceError as exc:
                    raise FE3DConvergenceError(
                        f"{exc}; the last converged load was {f_prev:.1f} N of {load_N:.1f} N"
                    ) from None
                f = float(parts[-1][3 * model.centre + 2])
                history.append((d, f))
                if abs(f - target) <= rtol * load_N:
                    break
                if len(history) >= 2:
                    (da, fa), (db, fb) = history[-2], history[-1]
                    slope = (fb - fa) / (db - da) if db != da else k_guess
                else:
                    slope = (f - f_prev) / (d - d_prev) if d != d_prev else k_guess
                if not np.isfinite(slope) or slope <= 0:
                    slope = k_guess
                d = d + (target - f) / slope
            else:
                raise FE3DConvergenceError(
                    f"secant force control did not reach {target:.1f} N in load step "
                    f"{step}/{load_steps} (last {f:.1f} N); try more load steps"
                )
            if d > d_prev and f > f_prev:
                k_guess = (f - f_prev) / (d - d_prev)
            d_prev, f_prev = d, f
            curve.append((d, f))
            progress.stage(f"load {step}/{load_steps}")
            progress.note(force_N=f"{f:.1f}")
        secs["loading"] = time.perf_counter() - t2
        # road force on each node from the converged residual of the contact item
        rc = parts[-1][: 3 * tm.n_points].reshape(-1, 3)
        static_force = -rc
        static_force[:, :2] = 0.0  # frictionless plane: normal (z) forces only
        road_z = float(z_c + model.u[model.centre, 2])
        deflection = d_prev
    else:
        for _ in range(load_steps):
            progress.stage("unloaded", 1)
    build = FE3DBuild(
        mesh=tm,
        u_inflated=u_infl,
        u_static=model.u[: tm.n_points].copy(),
        static_force=static_force,
        road_z=road_z,
        deflection=deflection,
        load_curve=np.array(curve),
        n_dof=int(model.free.size),
        free_dofs=model.free,
        contact_nodes=contact_nodes,
        seconds=secs,
    )
    return build, model
