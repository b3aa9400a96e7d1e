"""The FE tyre pipeline on FElupe: mesh, inflation, loading, linearisation, eigenpairs.

CONVENTIONS 7 and the paper's Sec. 4.2: a revolved hexahedral mesh of the 185/70 R14
section; one ``SolidBodyNearlyIncompressible`` per region (Neo-Hooke with smeared cords);
follower pressure on the cavity (``SolidBodyPressure``); the rim (both bead faces) fixed;
a rigid, flat, frictionless road (``ContactRigidPlane``) pushed up with secant force control
to the target load; then, without the contact, the tangent stiffness of the solids and the
pressure load stiffness, the consistent mass, rim DOFs removed, symmetrised, and the lowest
eigenpairs by shift-invert with one sparse factorisation (MKL Pardiso) as ``OPinv``. The
static contact forces (read from the converged residual) become the basis' dead loads
``static_force``.
"""

from __future__ import annotations

import json
import os
import sys
import time
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ...basis import node_angles
from ._analysis import patch_size
from ._cache import static_signature
from ._geometry import REGIONS, TyreMesh, TyreSection, revolve_angles, revolve_section, section_mesh
from ._materials import FibreNeoHooke, TyreMaterials

__all__ = ["build_fe3d", "FE3DConvergenceError", "FE3DBuild", "PAPER_NODE_ANGLES_DEG"]

#: Paper Fig. 5: node 1 contact centre, node 2 at 0.038 m axial offset, nodes 3/4 at
#: -10.4 / +10.4 deg (unloaded configuration); (theta_deg, y_m).
PAPER_NODE_ANGLES_DEG = {1: (0.0, 0.0), 2: (0.0, 0.038), 3: (-10.4, 0.0), 4: (10.4, 0.0)}


class FE3DConvergenceError(RuntimeError):
    """Newton's method failed in the static FE solve; the message names the step and a fix."""


@dataclass
class FE3DBuild:
    """Everything the static stage computes (input of the eigen stage and of the cache)."""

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


class _Assemble:
    def __init__(self, vector, matrix):
        self.vector = vector
        self.matrix = matrix
        self.multiplier = None


class RigidRoadPlane:
    """Frictionless rigid plane z = z_c + u_c (its centre point's height) under ``points``.

    Penalty force on point i, upward: ``f_i = k phi(p_i)`` with the penetration
    ``p_i = z_road - z_i`` and the C1 regularisation ``phi(p) = p^2 / (2 eps)`` for
    ``0 < p < eps``, ``p - eps/2`` beyond, 0 for ``p <= 0``. Smooth in the gap, so Newton
    does not chatter when points enter or leave the patch. Residual convention of felupe
    (internal minus external): the points get ``-f_i`` in z, the centre point ``+sum f_i``,
    which is the road reaction at convergence.

    Parameters
    ----------
    field : felupe.FieldContainer
        The global displacement field (m).
    points : (m,) array of int
        Candidate points.
    centre : int
        The road's centre point.
    stiffness : float
        Penalty stiffness per point, N/m.
    smoothing : float
        Regularisation length eps, m.
    """

    def __init__(self, field, points, centre: int, stiffness: float, smoothing: float):
        self.field = field
        self.points = np.asarray(points, dtype=np.int64)
        self.centre = int(centre)
        self.k = stiffness
        self.eps = smoothing
        self.X = field.region.mesh.points
        self.assemble = _Assemble(self._vector, self._matrix)

    def _state(self):
        u = self.field[0].values
        z = self.X[self.points, 2] + u[self.points, 2]
        zr = self.X[self.centre, 2] + u[self.centre, 2]
        p = zr - z
        e = self.eps
        phi = np.where(p <= 0, 0.0, np.where(p < e, p * p / (2 * e), p - e / 2))
        dphi = np.where(p <= 0, 0.0, np.where(p < e, p / e, 1.0))
        return self.k * phi, self.k * dphi

    def forces(self) -> np.ndarray:
        """Upward road force on each candidate point, N."""
        return self._state()[0]

    def _vector(self, field=None, **kw):
        if field is not None:
            self.field = field
        f, _ = self._state()
        n = self.field[0].values.size
        rows = np.concatenate([3 * self.points + 2, [3 * self.centre + 2]])
        data = np.concatenate([-f, [f.sum()]])
        return sp.csr_matrix((data, (rows, np.zeros_like(rows))), shape=(n, 1))

    def _matrix(self, field=None, **kw):
        if field is not None:
            self.field = field
        _, kt = self._state()
        n = self.field[0].values.size
        a = 3 * self.points + 2
        c = np.full_like(a, 3 * self.centre + 2)
        rows = np.concatenate([a, a, c, c])
        cols = np.concatenate([a, c, a, c])
        data = np.concatenate([kt, -kt, -kt, kt])
        return sp.csr_matrix((data, (rows, cols)), shape=(n, n))


class _Progress:
    """A tqdm bar through the stages (stderr), or nothing."""

    def __init__(self, enabled: bool, total: int):
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, desc="fe3d", file=sys.stderr, leave=True)

    def stage(self, text: str, advance: int = 1) -> None:
        if self.bar is not None:
            self.bar.set_description(f"fe3d: {text}")
            if advance:
                self.bar.update(advance)

    def note(self, **kw) -> None:
        if self.bar is not None:
            self.bar.set_postfix(kw, refresh=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _check_positive(name: str, value: float, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        req = "non-negative" if allow_zero else "positive"
        raise ValueError(f"{name} must be a finite {req} number, got {value!r}")
    return v


# ---------------------------------------------------------------------------- model set-up
class _Model:
    """The felupe objects of one tyre (global field, solids, pressure, optional contact)."""

    def __init__(self, tm: TyreMesh, materials: TyreMaterials, pressure_Pa: float):
        import felupe as fem

        self.fem = fem
        self.tm = tm
        n = tm.n_points
        self.n = n
        # one extra point: the road's centre point (no cells)
        pts = np.vstack([tm.points, [[0.0, 0.0, tm.points[:, 2].min() - 0.02]]])
        self.centre = n
        self.mesh = fem.Mesh(pts, tm.cells, "hexahedron")
        self.region = fem.RegionHexahedron(self.mesh)
        if np.any(self.region.dV <= 0):
            raise RuntimeError("the revolved mesh has inverted hexahedra (negative volume)")
        self.field = fem.FieldContainer([fem.Field(self.region, dim=3)])
        theta_c = self._cell_angles()
        self.solids = []
        self.density = {}
        for k, name in enumerate(REGIONS):
            sel = tm.region == k
            if not np.any(sel):
                continue
            mat = materials[name]
            sub = fem.Mesh(pts, tm.cells[sel], "hexahedron")
            reg = fem.RegionHexahedron(sub)
            fld = fem.FieldContainer([fem.Field(reg, dim=3)])
            directions = None
            if mat.fibre_modulus:
                th = theta_c[sel]
                if name == "belt":  # circumferential: d x / d theta
                    directions = np.vstack([-np.cos(th), np.zeros_like(th), np.sin(th)])
                else:  # meridional, in the section plane
                    t2 = tm.section.meridian_tangent[tm.cell_section[sel]]
                    directions = np.vstack(
                        [-t2[:, 1] * np.sin(th), t2[:, 0], -t2[:, 1] * np.cos(th)]
                    )
            umat = FibreNeoHooke(
                mat.mu, mat.fibre_modulus, directions, compression_ratio=mat.compression_ratio
            )
            solid = fem.SolidBodyNearlyIncompressible(umat, fld, bulk=mat.bulk, density=mat.density)
            self.solids.append(solid)
            self.density[name] = mat.density
        # follower pressure on the cavity faces
        cavity = np.zeros(n + 1, dtype=bool)
        cavity[:n] = tm.section.point_t[tm.section_point] == 0
        self.region_p = fem.RegionHexahedronBoundary(self.mesh, mask=cavity, only_surface=True)
        self.field_p = fem.FieldContainer([fem.Field(self.region_p, dim=3)])
        self.pressure = fem.SolidBodyPressure(self.field_p, pressure=pressure_Pa)
        self.pressure_Pa = pressure_Pa
        self.contact = None
        # rim: both bead faces (first and last meridian station), all components
        s = tm.section.point_s[tm.section_point]
        rim = np.flatnonzero((s == 0) | (s == tm.section.n_s))
        self.rim_nodes = rim
        dof = np.arange(3 * (n + 1)).reshape(-1, 3)
        self.fixed = np.sort(np.concatenate([dof[rim].ravel(), dof[self.centre]]))
        self.free = np.setdiff1d(np.arange(3 * (n + 1)), self.fixed)

    def _cell_angles(self) -> np.ndarray:
        p = self.tm.points[self.tm.cells]  # (nc, 8, 3)
        th = node_angles(p)
        return np.angle(np.mean(np.exp(1j * th), axis=1))

    def add_contact(
        self, points: np.ndarray, multiplier: float, smoothing: float | None = 1e-5
    ) -> None:
        """A rigid, flat, frictionless road under ``points``, carried by the centre point.

        ``smoothing`` (m) > 0 selects :class:`RigidRoadPlane` (C1-regularised penalty);
        None selects felupe's ``ContactRigidPlane`` (plain penalty, whose active-set
        chatter stalled Newton at the last load step on the 0.8 deg mesh).
        """
        if smoothing is None:
            self.contact = self.fem.ContactRigidPlane(
                self.field,
                points=np.asarray(points),
                centerpoint=self.centre,
                normal=np.array([0.0, 0.0, 1.0]),
                friction=0.0,
                multiplier=float(multiplier),
            )
        else:
            self.contact = RigidRoadPlane(
                self.field, points, self.centre, float(multiplier), float(smoothing)
            )

    @property
    def items(self):
        out = [*self.solids, self.pressure]
        if self.contact is not None:
            out.append(self.contact)
        return out

    def assemble(self, matrix: bool = True, items=None):
        """Residual (by item) and tangent of the current state (global DOF numbering)."""
        items = self.items if items is None else items
        shape = (3 * (self.n + 1),)
        parts = []
        for item in items:
            item.field.link(self.field)
            r = item.assemble.vector(field=item.field)
            if item.assemble.multiplier is not None:
                r = r * item.assemble.multiplier
            parts.append(np.asarray(r.toarray()).ravel()[: shape[0]])
        K = None
        if matrix:
            K = sp.csr_matrix((shape[0], shape[0]))
            for item in items:
                Ki = item.assemble.matrix()
                if item.assemble.multiplier is not None:
                    Ki = Ki * item.assemble.multiplier
                K = K + Ki.tocsr()[: shape[0], : shape[0]]
        return parts, K

    def mass(self) -> sp.csr_matrix:
        M = sp.csr_matrix((3 * (self.n + 1), 3 * (self.n + 1)))
        for solid in self.solids:
            solid.field.link(self.field)
            M = M + solid.assemble.mass().tocsr()
        return M

    @property
    def u(self) -> np.ndarray:
        return self.field[0].values


def _spsolve(A: sp.csr_matrix, b: np.ndarray) -> np.ndarray:
    try:
        import pypardiso

        return pypardiso.spsolve(A.tocsr(), b)
    except ImportError:  # pragma: no cover - pypardiso is x86-64 only
        import scipy.sparse.linalg as spla

        return spla.spsolve(A.tocsc(), b)


def _newton(model: _Model, stage: str, tol: float = 1e-8, maxiter: int = 30, prescribe=None):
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
        du0 = _spsolve(K[free][:, free].tocsr(), rhs)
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
        du = _spsolve(K[free][:, free].tocsr(), -r[free])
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


def _ramp(model: _Model, apply, total: float, steps: int, label: str, progress, max_cuts=4):
    """Apply ``apply(fraction)`` from 0 to 1 in ``steps`` increments with Newton, halving a
    failed increment up to ``max_cuts`` times (cutback)."""
    done = 0.0
    inc = 1.0 / steps
    cuts = 0
    k = 0
    while done < 1.0 - 1e-12:
        nxt = min(1.0, done + inc)
        apply(nxt)
        try:
            _newton(model, f"{label} at {nxt * total:.4g} of {total:.4g}")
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


# ---------------------------------------------------------------------------- static stage
def _contact_candidates(tm: TyreMesh, half_angle_deg: float) -> np.ndarray:
    """Outer tread-surface nodes inside the fine (potential contact) zone."""
    sm = tm.section
    tread_cells = np.flatnonzero(sm.region == REGIONS.index("tread"))
    tread_pts = np.unique(sm.cells[tread_cells])
    outer_tread = tread_pts[sm.point_t[tread_pts] == 3]
    theta = np.degrees(node_angles(tm.points))
    in_zone = np.abs(theta) <= half_angle_deg + 1e-6
    nodes = np.flatnonzero(np.isin(tm.section_point, outer_tread) & in_zone)
    return nodes


def _static(
    tm: TyreMesh,
    materials: TyreMaterials,
    load_N: float,
    pressure_Pa: float,
    half_angle_deg: float,
    load_steps: int,
    inflation_steps: int,
    force_rtol: float,
    progress: _Progress,
) -> tuple[FE3DBuild, _Model]:
    t0 = time.perf_counter()
    model = _Model(tm, materials, pressure_Pa)
    secs = {"setup": time.perf_counter() - t0}
    # ---- inflation by follower pressure, ramped
    t1 = time.perf_counter()
    n_done = _ramp(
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
    contact_nodes = _contact_candidates(tm, half_angle_deg)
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
                    parts, _ = _newton(
                        model, label, prescribe=(cdofs, np.array([0.0, 0.0, d0 + d]))
                    )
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


def _save_static(path: Path, build: FE3DBuild, model: _Model, signature: str) -> None:
    """Write the converged static state (atomically: a partial file is never left) with the
    :func:`~._cache.static_signature` of the parameters that produced it."""
    tmp = path.with_name(path.name + ".partial.npz")
    sf = build.static_force
    np.savez(
        tmp,
        u_full=model.u,
        u_inflated=build.u_inflated,
        static_force=np.zeros((0, 3)) if sf is None else sf,
        road_z=np.nan if build.road_z is None else build.road_z,
        deflection=build.deflection,
        load_curve=build.load_curve,
        contact_nodes=build.contact_nodes,
        n_points=build.mesh.n_points,
        seconds=json.dumps(build.seconds),
        params=signature,
    )
    tmp.replace(path)


def _restore_static(
    path: Path, tm: TyreMesh, materials: TyreMaterials, pressure_Pa: float, signature: str
):
    """The static state of a checkpoint on a fresh model, or None if it does not fit: a
    matching node count is not enough (another load or material has the same mesh), the
    stored parameter signature must equal ``signature``."""
    keys = ("u_full", "u_inflated", "static_force", "road_z", "deflection", "load_curve")
    keys += ("contact_nodes", "n_points", "seconds", "params")
    try:
        with np.load(path, allow_pickle=False) as z:
            d = {k: z[k] for k in keys}
    except (OSError, ValueError, KeyError, zipfile.BadZipFile):
        return None
    if str(d["params"]) != signature or int(d["n_points"]) != tm.n_points:
        return None
    model = _Model(tm, materials, pressure_Pa)
    model.u[:] = d["u_full"]
    # felupe's mixed (u, p, J) state updates J by a first-order step from its last state
    # (h, v and F of the previous evaluation): two evaluations make it exact at u_full
    model.assemble(matrix=False)
    model.assemble(matrix=False)
    sf = d["static_force"]
    road_z = float(d["road_z"])
    build = FE3DBuild(
        mesh=tm,
        u_inflated=d["u_inflated"],
        u_static=d["u_full"][: tm.n_points].copy(),
        static_force=None if sf.shape[0] == 0 else sf,
        road_z=None if np.isnan(road_z) else road_z,
        deflection=float(d["deflection"]),
        load_curve=d["load_curve"],
        n_dof=int(model.free.size),
        free_dofs=model.free,
        contact_nodes=d["contact_nodes"],
        seconds={**json.loads(str(d["seconds"])), "restored_from_checkpoint": 1.0},
    )
    return build, model


# ---------------------------------------------------------------------------- eigen stage
def _eigen(
    model: _Model,
    n_modes: int | None,
    max_frequency_hz: float,
    progress: _Progress,
):
    """Lowest eigenpairs of the linearised tyre about the current state, contact removed."""
    import scipy.sparse.linalg as spla

    n = model.n
    parts, K = model.assemble(matrix=True, items=[*model.solids, model.pressure])
    M_all = model.mass().tocsr()  # assembled once: the eigen problem and the basis' mass
    keep = model.free[model.free < 3 * n]  # the road's centre point is not part of the tyre
    K = K.tocsr()[keep][:, keep]
    M = M_all[keep][:, keep]
    asym = float(sp.linalg.norm(K - K.T) / sp.linalg.norm(K))
    K = ((K + K.T) * 0.5).tocsr()
    M = ((M + M.T) * 0.5).tocsr()
    progress.stage("assembly")
    sigma = -((2 * np.pi * 5.0) ** 2)
    A = (K - sigma * M).tocsr()
    A.sort_indices()
    solver = None
    try:
        import pypardiso

        solver = pypardiso.PyPardisoSolver()
        solver.factorize(A)

        def op(b):
            return solver.solve(A, np.asarray(b, dtype=float).reshape(-1))

    except ImportError:  # pragma: no cover - pypardiso is x86-64 only
        lu = spla.splu(A.tocsc())

        def op(b):
            return lu.solve(np.asarray(b, dtype=float).reshape(-1))

    count = [0]

    def matvec(b):
        count[0] += 1
        if count[0] % 50 == 0:
            progress.note(solves=count[0])
        return op(b)

    OPinv = spla.LinearOperator(A.shape, matvec=matvec, dtype=float)
    w_cut = (2 * np.pi * max_frequency_hz) ** 2
    k = int(n_modes) if n_modes is not None else 800
    while True:
        k = min(k, A.shape[0] - 2)
        vals, vecs = spla.eigsh(K, k=k, M=M, sigma=sigma, which="LM", OPinv=OPinv)
        order = np.argsort(vals)
        vals, vecs = vals[order], vecs[:, order]
        if n_modes is not None or vals[-1] >= w_cut or k >= A.shape[0] - 2:
            break
        k = int(k * 1.25) + 10
    if n_modes is None:
        sel = vals <= w_cut
        vals, vecs = vals[sel], vecs[:, sel]
    if np.any(vals <= 0):
        raise RuntimeError(
            f"the linearised tyre has {int(np.sum(vals <= 0))} non-positive eigenvalue(s): "
            "the loaded state is unstable or the rim is not fixed"
        )
    # mass-normalise exactly (ARPACK returns M-orthonormal vectors to its tolerance)
    nrm = np.sqrt(np.einsum("ij,ij->j", vecs, M @ vecs))
    vecs = vecs / nrm
    modes = np.zeros((3 * n, vecs.shape[1]))
    modes[keep] = vecs
    if solver is not None:
        solver.free_memory(everything=True)
    progress.stage("eigen solve")
    Mfull = M_all[: 3 * n, : 3 * n]
    return np.sqrt(vals), modes.reshape(n, 3, -1), Mfull, asym, count[0]


# ---------------------------------------------------------------------------- outputs
def _tributary_areas(tm: TyreMesh, xyz: np.ndarray) -> np.ndarray:
    """Area of the outer surface attributed to each node (1/4 of each adjacent quad), m^2."""
    sm = tm.section
    outer_cells2 = np.flatnonzero(sm.cell_t == 2)
    area = np.zeros(tm.n_points)
    sel = np.isin(tm.cell_section, outer_cells2)
    cells = tm.cells[sel]
    # keep the four nodes on the outer surface (point_t == 3)
    on_outer = sm.point_t[tm.section_point[cells]] == 3
    quads = np.array([c[m] for c, m in zip(cells, on_outer, strict=True)])
    p = xyz[quads]
    # order the quad's nodes around the face: split into two triangles by the diagonal
    # between the two nodes that share neither section point nor layer
    a = p[:, 0]
    for i in range(quads.shape[0]):
        q = quads[i]
        sp_ = tm.section_point[q]
        ly = tm.layer[q]
        opp = np.flatnonzero((sp_ != sp_[0]) & (ly != ly[0]))[0]
        others = [j for j in range(1, 4) if j != opp]
        b, c = p[i, others[0]], p[i, others[1]]
        d = p[i, opp]
        ar = 0.5 * np.linalg.norm(np.cross(b - a[i], d - a[i])) + 0.5 * np.linalg.norm(
            np.cross(d - a[i], c - a[i])
        )
        area[q] += ar / 4.0
    return area


def _paper_nodes(tm: TyreMesh, contact_nodes: np.ndarray, xyz_ref: np.ndarray) -> dict[int, int]:
    out = {}
    theta = np.degrees(node_angles(xyz_ref))
    for label, (th, y) in PAPER_NODE_ANGLES_DEG.items():
        cand = contact_nodes
        dy = np.abs(xyz_ref[cand, 1] - y)
        cand = cand[dy <= dy.min() + 1e-6]
        dth = np.abs(theta[cand] - th)
        out[label] = int(cand[np.argmin(dth)])
    return out


def _extra_nodes(tm: TyreMesh, xyz_ref: np.ndarray) -> dict[str, int]:
    """A few hub/sidewall nodes at theta = 0 and 180 deg (rim-side and mid-sidewall)."""
    sm = tm.section
    theta = np.degrees(node_angles(xyz_ref))
    out = {}
    near_rim = [p for p in range(sm.points.shape[0]) if sm.point_s[p] == 1 and sm.point_t[p] == 3]
    wide = np.flatnonzero(sm.point_t == 3)
    widest = int(wide[np.argmax(sm.points[wide, 0])])
    for name, sp_id in (("sidewall_max_width", widest), ("bead_outer", near_rim[-1])):
        for ang in (0.0, 180.0):
            ids = np.flatnonzero(tm.section_point == sp_id)
            d = np.abs(np.angle(np.exp(1j * np.radians(theta[ids] - ang))))
            out[f"{name}_{int(ang)}deg"] = int(ids[np.argmin(d)])
    return out


def _rolling_radius(tm: TyreMesh, xyz: np.ndarray, theta_ref: np.ndarray, loaded: bool) -> float:
    """Loaded: |dx/dTheta| of the static tread centre line at Theta = 0; unloaded: its radius."""
    sm = tm.section
    outer = np.flatnonzero(sm.point_t == 3)
    centre_sp = int(outer[np.argmin(np.abs(sm.points[outer, 0]))])
    ids = np.flatnonzero(tm.section_point == centre_sp)
    th = np.angle(np.exp(1j * theta_ref[ids]))
    order = np.argsort(th)
    ids, th = ids[order], th[order]
    if not loaded:
        return float(np.mean(np.hypot(xyz[ids, 0], xyz[ids, 2])))
    i0 = int(np.argmin(np.abs(th)))
    x = xyz[ids, 0]
    return float(abs((x[i0 + 1] - x[i0 - 1]) / (th[i0 + 1] - th[i0 - 1])))


def build_fe3d(
    load_N: float = 2750.0,
    pressure_Pa: float = 2.0e5,
    n_modes: int | None = None,
    contact_spacing_deg: float = 0.8,
    spacing_deg: float = 4.0,
    contact_half_angle_deg: float = 14.4,
    meridian_refinement: tuple[int, int] = (10, 5),
    max_frequency_hz: float = 800.0,
    load_steps: int = 4,
    inflation_steps: int = 3,
    force_rtol: float = 1e-5,
    section: TyreSection | None = None,
    materials: TyreMaterials | None = None,
    progress: bool = True,
    return_info: bool = False,
    checkpoint: str | os.PathLike | None = None,
):
    """Build the loaded (or unloaded) 3D FE tyre and return its modal basis.

    Parameters
    ----------
    load_N : float
        Vertical wheel load, N (0: the inflated, unloaded tyre).
    pressure_Pa : float
        Inflation pressure, Pa (follower load on the cavity).
    n_modes : int, optional
        Number of eigenpairs; default all up to ``max_frequency_hz`` (about 770 on the
        default mesh, where 600 modes reach 682 Hz; the paper used 600 modes).
    contact_spacing_deg, spacing_deg : float
        Circumferential element size in the potential contact zone / elsewhere, deg.
    contact_half_angle_deg : float
        Half-angle of the refined potential contact zone around the bottom, deg. Its tread
        surface nodes are the basis' ``contact_nodes``.
    meridian_refinement : (int, int)
        Elements across the crown and along each sidewall/shoulder.
    max_frequency_hz : float
        Cut-off when ``n_modes`` is None, Hz.
    load_steps, inflation_steps : int
        Load and pressure increments of the static solve.
    force_rtol : float
        Relative tolerance of the secant force control on the final load.
    section, materials : optional
        Geometry and materials (defaults: the 185/70 R14 tyre).
    progress : bool
        Show a tqdm bar on stderr through mesh, inflation, load steps, assembly, eigen solve.
    checkpoint : path, optional
        File (.npz) for the converged static state: written after the static solve and
        read instead of solving again when it exists (an interrupted eigen solve, or a new
        mode count on the same mesh and load, restarts from there). The caller keys it by
        the static parameters (:func:`cached_build_fe3d` does).
    return_info : bool
        Also return a dict of measurements (forces N, stiffness N/mm, patch mm, frequencies
        Hz, seconds, DOF count, paper node ids).

    Returns
    -------
    ModalBasis or (ModalBasis, dict)
        Loaded basis per CONVENTIONS 2 (nodes static m, nodes_ref inflated-only,
        theta_ref rad, section, sparse consistent mass kg, static_force N, contact_nodes,
        contact_area m^2, road_z m, load_N, pressure_Pa, rolling_radius_m, provenance).

    Raises
    ------
    FE3DConvergenceError
        If Newton's method fails; the message names the stage and load step reached.
    """
    from ... import __version__
    from ...basis import ModalBasis

    load_N = _check_positive("load_N", load_N, allow_zero=True)
    pressure_Pa = _check_positive("pressure_Pa", pressure_Pa)
    if n_modes is not None:
        if int(n_modes) != n_modes or n_modes < 1:
            raise ValueError(f"n_modes must be a positive integer or None, got {n_modes!r}")
        n_modes = int(n_modes)
    max_frequency_hz = _check_positive("max_frequency_hz", max_frequency_hz)
    load_steps = max(1, int(load_steps))
    inflation_steps = max(1, int(inflation_steps))
    section = section or TyreSection()
    materials = materials or TyreMaterials()
    signature = static_signature(
        dict(
            load_N=load_N,
            pressure_Pa=pressure_Pa,
            contact_spacing_deg=contact_spacing_deg,
            spacing_deg=spacing_deg,
            contact_half_angle_deg=contact_half_angle_deg,
            meridian_refinement=list(meridian_refinement),
            load_steps=load_steps,
            inflation_steps=inflation_steps,
            force_rtol=force_rtol,
            section=section,
            materials=materials,
        )
    )
    t_start = time.perf_counter()
    bar = _Progress(progress, total=1 + inflation_steps + load_steps + 2)
    try:
        sm = section_mesh(section, meridian_refinement)
        angles = revolve_angles(contact_spacing_deg, spacing_deg, contact_half_angle_deg)
        tm = revolve_section(sm, angles)
        bar.stage("mesh")
        bar.note(nodes=tm.n_points)
        restored = None
        if checkpoint is not None and Path(checkpoint).exists():
            restored = _restore_static(Path(checkpoint), tm, materials, pressure_Pa, signature)
        if restored is not None:
            build, model = restored
            bar.stage("static state from checkpoint", advance=inflation_steps + load_steps)
        else:
            build, model = _static(
                tm,
                materials,
                load_N,
                pressure_Pa,
                contact_half_angle_deg,
                load_steps,
                inflation_steps,
                force_rtol,
                bar,
            )
            if checkpoint is not None:
                _save_static(Path(checkpoint), build, model, signature)
        t_eig = time.perf_counter()
        omega, modes, M, asym, n_solves = _eigen(model, n_modes, max_frequency_hz, bar)
        build.seconds["eigen"] = time.perf_counter() - t_eig
    finally:
        bar.close()
    pts = tm.points
    nodes = pts + build.u_static
    if build.static_force is not None:
        # the penalty leaves the loaded nodes a few micrometres below the road: a
        # regularisation artefact, not physics. The basis is the linearisation about the
        # state with these nodes on the road (a flat road must give f = f0), so put them there
        nodes[build.static_force[:, 2] > 0, 2] = build.road_z
    nodes_ref = pts + build.u_inflated
    theta_ref = node_angles(nodes_ref)
    cn = build.contact_nodes
    area = _tributary_areas(tm, nodes)[cn]
    loaded = load_N > 0
    paper = _paper_nodes(tm, cn, nodes_ref)
    extra = _extra_nodes(tm, nodes_ref)
    r_roll = _rolling_radius(tm, nodes, theta_ref, loaded)
    params = dict(
        load_N=load_N,
        pressure_Pa=pressure_Pa,
        n_modes=n_modes,
        contact_spacing_deg=contact_spacing_deg,
        spacing_deg=spacing_deg,
        contact_half_angle_deg=contact_half_angle_deg,
        meridian_refinement=list(meridian_refinement),
        max_frequency_hz=max_frequency_hz,
        load_steps=load_steps,
        inflation_steps=inflation_steps,
        force_rtol=force_rtol,
    )
    import felupe

    prov = {
        "builder": "contactsim.tyres.fe3d.build_fe3d",
        "contactsim": __version__,
        "felupe": felupe.__version__,
        "parameters": params,
        "section": section.as_dict(),
        "materials": materials.as_dict(),
        "paper_nodes": {str(k): v for k, v in paper.items()},
        "extra_nodes": extra,
        "n_dof": build.n_dof,
        "procedure": "inflate (follower pressure), load on a rigid frictionless plane "
        "(secant force control), remove contact, static contact forces as dead loads, "
        "K_T (solids + pressure stiffness) and consistent M at the deformed state, rim "
        "fixed, symmetrised, eigsh shift-invert",
    }
    fz = None if build.static_force is None else build.static_force
    basis = ModalBasis(
        nodes=nodes,
        omega=omega,
        modes=modes,
        mass=M,
        section=tm.section_point,
        nodes_ref=nodes_ref,
        theta_ref=theta_ref,
        static_force=fz,
        contact_nodes=cn,
        contact_area=area,
        road_z=build.road_z,
        load_N=load_N,
        pressure_Pa=pressure_Pa,
        rolling_radius_m=r_roll,
        name=f"fe3d {load_N:g} N {pressure_Pa / 1e3:g} kPa",
        provenance=json.dumps(prov, sort_keys=True),
        mass_rtol=1e-8,
    )
    basis.paper_nodes = paper
    basis.extra_nodes = extra
    if not return_info:
        return basis
    info = _info(basis, build, asym, n_solves, time.perf_counter() - t_start)
    info["paper_nodes"] = paper
    info["extra_nodes"] = extra
    return basis, info


def _info(basis, build: FE3DBuild, asym: float, n_solves: int, seconds: float) -> dict:
    f = basis.frequencies_hz
    info = {
        "load_N": float(basis.load_N),
        "pressure_Pa": float(basis.pressure_Pa),
        "n_dof": int(build.n_dof),
        "n_nodes": int(basis.n_nodes),
        "n_modes": int(basis.n_modes),
        "frequencies_hz": [float(v) for v in f],
        "max_frequency_hz": float(f[-1]),
        "build_seconds": float(seconds),
        "stage_seconds": {k: float(v) for k, v in build.seconds.items()},
        "stiffness_asymmetry": asym,
        "eigen_solves": int(n_solves),
        "rolling_radius_m": float(basis.rolling_radius_m),
        "tyre_mass_kg": float(basis.mass_matrix().sum() / 3.0),
    }
    info["static_contact_force_N"] = 0.0
    info["vertical_stiffness_N_per_mm"] = None
    info["patch_length_mm"] = 0.0
    info["patch_width_mm"] = 0.0
    if build.static_force is not None:
        fz = build.static_force[:, 2]
        info["static_contact_force_N"] = float(fz.sum())
        info["deflection_mm"] = float(build.deflection * 1e3)
        info["vertical_stiffness_N_per_mm"] = float(fz.sum() / build.deflection / 1e3)
        c = build.load_curve
        if c.shape[0] >= 3:
            info["vertical_stiffness_tangent_N_per_mm"] = float(
                (c[-1, 1] - c[-2, 1]) / (c[-1, 0] - c[-2, 0]) / 1e3
            )
        length, width = patch_size(basis)
        info["patch_length_mm"] = length * 1e3
        info["patch_width_mm"] = width * 1e3
        info["n_contact_nodes_active"] = int(np.count_nonzero(fz > 1e-6 * basis.load_N))
        info["road_z_m"] = float(build.road_z)
        info["load_curve_mm_N"] = [[float(d * 1e3), float(F)] for d, F in build.load_curve]
    return info


def peak_rss_mb() -> float:
    """Peak resident memory of this process, MB (Linux ``ru_maxrss`` in kB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
