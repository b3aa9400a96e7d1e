"""The rigid, flat, frictionless road of the static solve: a C1-regularised penalty plane
carried by one extra point, in felupe's item interface (``assemble.vector/matrix``).

Forces in N, lengths in m, penalty stiffness in N/m.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["RigidRoadPlane"]


class _Assemble:
    """felupe's ``item.assemble`` interface: residual and tangent callables, no multiplier."""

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
