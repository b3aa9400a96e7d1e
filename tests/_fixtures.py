"""Small, independent bases for the core tests: a lumped mass-spring ring (in-plane chain
of masses on a circle, axial springs between neighbours, radial/tangential springs to the
hub, a lateral spring), built with NumPy only."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from contactsim.basis import ModalBasis


def spring_ring(
    n: int = 48,
    *,
    radius: float = 0.3,
    mass: float = 0.08,
    k_axial: float = 4e6,
    k_radial: float = 1.5e6,
    k_tangential: float = 6e5,
    k_lateral: float = 8e5,
    k_bend: float = 3e5,
    k_shear_y: float = 2e6,
    theta=None,
    n_modes: int | None = None,
    contact_half_angle: float = 0.3,
    loaded: bool = False,
) -> ModalBasis:
    """A mass-normalised basis of a spring ring with 3 DOF per node (x, y, z).

    ``theta`` (rad) places the nodes (default uniform); the masses are the tributary arc
    fractions of ``mass * n`` so that unequal spacing gives unequal masses. With
    ``loaded=True`` the bottom nodes are flattened onto z = -0.98 radius and carry a
    static force (a geometric stand-in for a loaded basis: the physics is not the point).
    """
    if theta is None:
        theta = np.linspace(-np.pi, np.pi, n, endpoint=False)
    theta = np.asarray(theta, float)
    n = theta.size
    pos = np.c_[-radius * np.sin(theta), np.zeros(n), -radius * np.cos(theta)]
    gaps = np.diff(np.r_[theta, theta[0] + 2 * np.pi])
    trib = 0.5 * (gaps + np.roll(gaps, 1))
    m = mass * n * trib / (2 * np.pi)
    K = np.zeros((3 * n, 3 * n))

    def spring(i, j, k, e):
        blk = k * np.outer(e, e)
        for a, b, sgn in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
            K[3 * a : 3 * a + 3, 3 * b : 3 * b + 3] += sgn * blk

    for i in range(n):
        j = (i + 1) % n
        e = pos[j] - pos[i]
        L = np.linalg.norm(e)
        spring(i, j, k_axial * 0.1 / L, e / L)
        spring(i, j, k_shear_y * 0.1 / L, np.array([0.0, 1.0, 0.0]))
        er = np.array([-np.sin(theta[i]), 0, -np.cos(theta[i])])
        et = np.array([-np.cos(theta[i]), 0, np.sin(theta[i])])
        w = trib[i] / (2 * np.pi / n)
        K[3 * i : 3 * i + 3, 3 * i : 3 * i + 3] += w * (
            k_radial * np.outer(er, er)
            + k_tangential * np.outer(et, et)
            + k_lateral * np.outer([0, 1, 0], [0, 1, 0])
        )
    # bending-like stiffness: second differences of the radial displacement
    for i in range(n):
        im, ip = (i - 1) % n, (i + 1) % n
        er = [np.array([-np.sin(theta[q]), 0, -np.cos(theta[q])]) for q in (im, i, ip)]
        B = np.zeros(3 * n)
        for q, c, e in zip((im, i, ip), (1.0, -2.0, 1.0), er, strict=True):
            B[3 * q : 3 * q + 3] += c * e
        K += k_bend * np.outer(B, B)
    Mdiag = np.repeat(m, 3)
    w2, V = sla.eigh(K, np.diag(Mdiag))
    V = V / np.sqrt(np.einsum("ij,i,ij->j", V, Mdiag, V))
    if n_modes:
        w2, V = w2[:n_modes], V[:, :n_modes]
    modes = V.reshape(n, 3, -1)
    cn = np.flatnonzero(np.abs(theta) <= contact_half_angle)
    area = trib[cn] * radius * 0.15
    kw = {}
    nodes = pos.copy()
    if loaded:
        zc = -0.98 * radius
        flat = nodes[:, 2] < zc
        nodes[flat, 2] = zc
        sf = np.zeros((n, 3))
        sf[flat, 2] = 1.0 + np.cos(theta[flat])
        sf *= 2750.0 / sf[:, 2].sum()
        kw = {"static_force": sf, "road_z": zc, "load_N": 2750.0}
    return ModalBasis(
        nodes=nodes,
        omega=np.sqrt(w2),
        modes=modes,
        mass=m,
        section=np.zeros(n, int),
        nodes_ref=pos,
        contact_nodes=cn,
        contact_area=area,
        rolling_radius_m=radius,
        name="spring-ring",
        **kw,
    )
