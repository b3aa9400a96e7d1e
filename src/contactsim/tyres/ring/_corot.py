"""Geometrically non-linear finite-element ring: co-rotational beams, follower pressure,
polar foundation. Shared by the unloaded ring (its Hessian at the inflated state) and the
loaded ring (Newton iterations and the tangent at the deformed state).

Why co-rotational straight Euler-Bernoulli beams: the element is exact for rigid motions
of any size, its tangent is the exact Hessian of a closed-form energy (so the loaded
tangent is symmetric and checkable by finite differences), straight elements do not lock
in membrane action (a curved cubic/linear element does, with EA / (EI / a^2) ~ 2e5 here),
and the faceted ring converges to the curved one at O(h^2), like the lumped mass.

Degrees of freedom, node-major: (x, z, psi) per node, displacements from the inflated
reference (a circle, node i at (-a sin theta_i, -a cos theta_i)) in the x-z plane, and the
rotation psi of the node (positive from +x towards +z). Energy::

    Pi = sum_e [N0_e (l - L) + EA (l - L)^2 / (2 L) + 2 EI / L (t1^2 + t1 t2 + t2^2)]
         - p b A(x)                                      (follower pressure, exact)
         + sum_i ell_i / 2 [kr (r_i - a)^2 + kt a^2 (phi_i - theta_i)^2]  (foundation)

with t1, t2 the end rotations relative to the chord, A the area enclosed by the polygon of
nodes, r_i, phi_i = atan2(-x, -z) the polar coordinates of node i (springs anchored to the
rim; non-linear in the Cartesian unknowns) and ell_i its tributary reference arc length.
The pre-tension N0_e = p b a cos(h_e / 2) (h_e: the angle the element subtends) puts the
reference polygon in exact equilibrium with the pressure on any angular grid (it tends
to T0 = p b a).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._params import RingParams

__all__ = ["CorotRing"]


def _wrap(a: np.ndarray) -> np.ndarray:
    return np.mod(a + np.pi, 2 * np.pi) - np.pi


class CorotRing:
    """Energy, residual and tangent of the in-plane ring on a given angular grid.

    Parameters
    ----------
    theta : (n,) array
        Reference (material) angles of the nodes, rad, strictly ascending over one turn.
    params : RingParams
        Ring parameters (SI).
    """

    def __init__(self, theta: np.ndarray, params: RingParams):
        self.params = params
        self.theta = np.asarray(theta, dtype=float)
        n = self.theta.size
        self.n = n
        a = params.radius
        self.X = np.column_stack([-a * np.sin(self.theta), -a * np.cos(self.theta)])
        self.ei = np.arange(n)
        self.ej = np.roll(self.ei, -1)
        dth = np.mod(self.theta[self.ej] - self.theta[self.ei], 2 * np.pi)
        self.dtheta = dth
        d0 = self.X[self.ej] - self.X[self.ei]
        self.L = np.hypot(d0[:, 0], d0[:, 1])
        self.beta0 = np.arctan2(d0[:, 1], d0[:, 0])
        self.N0 = params.pressure * params.width * a * np.cos(dth / 2)
        #: tributary reference arc length of each node, m
        self.ell = 0.5 * a * (dth + np.roll(dth, 1))
        #: lumped mass of each node, kg
        self.mass = params.rhoA * self.ell
        # element dof map (6 per element)
        self.edofs = np.column_stack(
            [
                3 * self.ei,
                3 * self.ei + 1,
                3 * self.ei + 2,
                3 * self.ej,
                3 * self.ej + 1,
                3 * self.ej + 2,
            ]
        )
        self._kp = self._pressure_hessian()

    @property
    def ndof(self) -> int:
        """Number of unknowns (3 per node)."""
        return 3 * self.n

    # ------------------------------------------------------------------ pieces
    def positions(self, q: np.ndarray) -> np.ndarray:
        """Current node positions (n, 2) = (x, z), m."""
        return self.X + q.reshape(self.n, 3)[:, :2]

    def _elements(self, q: np.ndarray):
        p = self.params
        Q = q.reshape(self.n, 3)
        x = self.X + Q[:, :2]
        psi = Q[:, 2]
        d = x[self.ej] - x[self.ei]
        l = np.hypot(d[:, 0], d[:, 1])
        c, s = d[:, 0] / l, d[:, 1] / l
        alpha = _wrap(np.arctan2(d[:, 1], d[:, 0]) - self.beta0)
        t1 = psi[self.ei] - alpha
        t2 = psi[self.ej] - alpha
        N = self.N0 + p.EA * (l - self.L) / self.L
        M1 = p.EI / self.L * (4 * t1 + 2 * t2)
        M2 = p.EI / self.L * (2 * t1 + 4 * t2)
        zeros = np.zeros_like(c)
        r = np.column_stack([-c, -s, zeros, c, s, zeros])
        zv = np.column_stack([s, -c, zeros, -s, c, zeros])
        return l, t1, t2, N, M1, M2, r, zv

    def polygon_area(self, q: np.ndarray) -> float:
        """Area enclosed by the node polygon, m^2 (positive for the ring's orientation)."""
        x = self.positions(q)
        xn = np.roll(x, -1, axis=0)
        return 0.5 * float(np.sum(xn[:, 0] * x[:, 1] - x[:, 0] * xn[:, 1]))

    def _pressure_hessian(self) -> sp.csr_matrix:
        # A = 1/2 sum_k (x_{k+1} z_k - x_k z_{k+1}) is bilinear: constant Hessian
        k = self.ei
        kn = self.ej
        rows = np.concatenate([3 * kn, 3 * k + 1, 3 * k, 3 * kn + 1])
        cols = np.concatenate([3 * k + 1, 3 * kn, 3 * kn + 1, 3 * k])
        vals = np.concatenate([np.full(self.n, 0.5)] * 2 + [np.full(self.n, -0.5)] * 2)
        HA = sp.coo_matrix((vals, (rows, cols)), shape=(self.ndof, self.ndof)).tocsr()
        return -(self.params.pressure * self.params.width) * HA

    def _foundation(self, q: np.ndarray):
        p = self.params
        x = self.positions(q)
        X, Z = x[:, 0], x[:, 1]
        r2 = X**2 + Z**2
        r = np.sqrt(r2)
        phi = np.arctan2(-X, -Z)
        dphi = _wrap(phi - self.theta)
        dr = r - p.radius
        er = np.column_stack([X / r, Z / r])
        gphi = np.column_stack([Z / r2, -X / r2])
        return r, dr, dphi, er, gphi, r2, X, Z

    # ------------------------------------------------------------------ energy
    def energy(self, q: np.ndarray) -> float:
        """Total potential energy (without contact and dead loads), J."""
        p = self.params
        l, t1, t2, *_ = self._elements(q)
        ue = l - self.L
        e_el = np.sum(
            self.N0 * ue
            + p.EA * ue**2 / (2 * self.L)
            + 2 * p.EI / self.L * (t1**2 + t1 * t2 + t2**2)
        )
        _, dr, dphi, *_ = self._foundation(q)
        e_f = 0.5 * np.sum(self.ell * (p.kr * dr**2 + p.kt * p.radius**2 * dphi**2))
        return float(e_el + e_f - p.pressure * p.width * self.polygon_area(q))

    def residual(self, q: np.ndarray) -> np.ndarray:
        """Gradient of the energy (internal minus pressure forces), N and N m, (3n,)."""
        p = self.params
        l, t1, t2, N, M1, M2, r, zv = self._elements(q)
        fe = N[:, None] * r
        fe[:, 2] += M1
        fe[:, 5] += M2
        fe -= ((M1 + M2) / l)[:, None] * zv
        g = np.zeros(self.ndof)
        np.add.at(g, self.edofs.ravel(), fe.ravel())
        g += self._kp @ (q + self._x_ref_vec())
        _, dr, dphi, er, gphi, *_ = self._foundation(q)
        ff = (self.ell * p.kr * dr)[:, None] * er + (self.ell * p.kt * p.radius**2 * dphi)[
            :, None
        ] * gphi
        g[0::3] += ff[:, 0]
        g[1::3] += ff[:, 1]
        return g

    def _x_ref_vec(self) -> np.ndarray:
        v = np.zeros(self.ndof)
        v[0::3] = self.X[:, 0]
        v[1::3] = self.X[:, 1]
        return v

    def tangent(self, q: np.ndarray) -> sp.csr_matrix:
        """Exact Hessian of the energy: material + geometric + pressure load stiffness +
        foundation, (3n, 3n) sparse, SI units (N/m, N, N m)."""
        p = self.params
        l, t1, t2, N, M1, M2, r, zv = self._elements(q)
        ne = self.n
        e3 = np.zeros((ne, 6))
        e3[:, 2] = 1.0
        e6 = np.zeros((ne, 6))
        e6[:, 5] = 1.0
        b1 = e3 - zv / l[:, None]
        b2 = e6 - zv / l[:, None]
        kA = p.EA / self.L
        kb = p.EI / self.L
        Ke = (
            kA[:, None, None] * r[:, :, None] * r[:, None, :]
            + (4 * kb)[:, None, None] * b1[:, :, None] * b1[:, None, :]
            + (2 * kb)[:, None, None]
            * (b1[:, :, None] * b2[:, None, :] + b2[:, :, None] * b1[:, None, :])
            + (4 * kb)[:, None, None] * b2[:, :, None] * b2[:, None, :]
            + (N / l)[:, None, None] * zv[:, :, None] * zv[:, None, :]
            + ((M1 + M2) / l**2)[:, None, None]
            * (r[:, :, None] * zv[:, None, :] + zv[:, :, None] * r[:, None, :])
        )
        rows = np.repeat(self.edofs, 6, axis=1).ravel()
        cols = np.tile(self.edofs, (1, 6)).ravel()
        K = sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(self.ndof, self.ndof))
        # foundation, 2x2 per node
        rr, dr, dphi, er, gphi, r2, X, Z = self._foundation(q)
        kr_i = self.ell * p.kr
        kt_i = self.ell * p.kt * p.radius**2
        P = np.eye(2)[None] - er[:, :, None] * er[:, None, :]
        Hphi = np.empty((self.n, 2, 2))
        Hphi[:, 0, 0] = -2 * X * Z / r2**2
        Hphi[:, 1, 1] = 2 * X * Z / r2**2
        Hphi[:, 0, 1] = Hphi[:, 1, 0] = (X**2 - Z**2) / r2**2
        Kf = kr_i[:, None, None] * (
            er[:, :, None] * er[:, None, :] + (dr / rr)[:, None, None] * P
        ) + kt_i[:, None, None] * (gphi[:, :, None] * gphi[:, None, :] + dphi[:, None, None] * Hphi)
        nd = np.column_stack([3 * self.ei, 3 * self.ei + 1])
        frows = np.repeat(nd, 2, axis=1).ravel()
        fcols = np.tile(nd, (1, 2)).ravel()
        Kf = sp.coo_matrix((Kf.ravel(), (frows, fcols)), shape=(self.ndof, self.ndof))
        return (K.tocsr() + Kf.tocsr() + self._kp).tocsr()
