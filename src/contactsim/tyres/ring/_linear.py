"""The unloaded (inflated) ring tyre as a :class:`~contactsim.ModalBasis`."""

from __future__ import annotations

import json

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ...basis import ModalBasis
from ._corot import CorotRing
from ._params import RingParams

__all__ = [
    "condensed_stiffness",
    "ring_residual",
    "ring_angles",
    "build_ring",
    "condensed_modes",
    "DEFAULT_CONTACT_HALF_ANGLE",
]

#: Half-angle of the potential contact zone about the bottom, rad (+-15 deg).
DEFAULT_CONTACT_HALF_ANGLE = float(np.radians(15.0))


def ring_angles(n_elements: int, contact_refine: tuple[float, float] | None = None) -> np.ndarray:
    """Node angles of the ring, rad, ascending in [-pi, pi), with a node at theta = 0.

    Parameters
    ----------
    n_elements : int
        Number of elements of the uniform grid (spacing 2 pi / n_elements). With
        ``contact_refine`` it sets the coarse spacing outside the refined zone.
    contact_refine : (half_angle_rad, spacing_rad), optional
        Refine |theta| <= half_angle with the given spacing (rad); the rest of the
        circumference is uniform with about 2 pi / n_elements (the paper: 0.8 deg in the
        contact zone, 4 deg elsewhere).
    """
    try:
        ok = not isinstance(n_elements, bool) and int(n_elements) == n_elements
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok or n_elements < 8:
        raise ValueError(f"n_elements must be an integer >= 8, got {n_elements!r}")
    n_elements = int(n_elements)
    if contact_refine is None:
        k = np.arange(n_elements) - n_elements // 2
        return 2 * np.pi * k / n_elements
    try:
        half, h = (float(v) for v in contact_refine)
    except (TypeError, ValueError):
        raise ValueError(
            "contact_refine must be a pair (half_angle_rad, spacing_rad), e.g. "
            f"(np.radians(15), np.radians(0.8)); got {contact_refine!r}"
        ) from None
    coarse = 2 * np.pi / n_elements
    if not (np.isfinite(half) and np.isfinite(h)) or h <= 0 or half <= 0:
        raise ValueError(f"contact_refine values must be positive and finite, got {contact_refine}")
    if half >= np.pi / 2:
        raise ValueError(f"contact_refine half-angle {half:g} rad must be below pi/2")
    if h > coarse:
        raise ValueError(
            f"contact_refine spacing {h:g} rad is coarser than the grid (2 pi / n_elements = "
            f"{coarse:g} rad): refine with a smaller spacing or use fewer elements"
        )
    kf = int(np.floor(half / h + 1e-9))
    fine = h * np.arange(-kf, kf + 1)
    edge = kf * h
    m = max(2, int(round((2 * np.pi - 2 * edge) / coarse)))
    rest = edge + (2 * np.pi - 2 * edge) * np.arange(1, m) / m
    th = np.concatenate([fine, rest])
    return np.sort(np.mod(th + np.pi, 2 * np.pi) - np.pi)


def condensed_stiffness(K: sp.spmatrix, n: int) -> np.ndarray:
    """Rotations condensed out of a ring stiffness: the (2n, 2n) translational stiffness
    (x, z node-major), N/m, symmetrised.

    Parameters
    ----------
    K : (3n, 3n) sparse
        Stiffness, node-major (x, z, psi).
    n : int
        Number of nodes.
    """
    K = sp.csr_matrix(K)
    t = np.sort(np.concatenate([3 * np.arange(n), 3 * np.arange(n) + 1]))
    rot = 3 * np.arange(n) + 2
    Ktt = K[t][:, t].toarray()
    Ktr = K[t][:, rot]
    Krr = sp.csc_matrix(K[rot][:, rot])
    X = spla.splu(Krr).solve(Ktr.T.toarray())
    Kc = Ktt - Ktr @ X
    return 0.5 * (Kc + Kc.T)


def ring_residual(
    K: sp.spmatrix, n: int, contact_nodes: np.ndarray, omega: np.ndarray, phi: np.ndarray
) -> np.ndarray:
    """Residual flexibility of the kept ring modes at the contact nodes, vertical, m/N.

    ``Kc^-1[c, c] - Phi_c diag(1/omega^2) Phi_c^T`` with ``Kc`` the condensed stiffness the
    modes come from (:func:`condensed_stiffness`); zero to round-off when every mode is
    kept (docs/residual.md).

    Parameters
    ----------
    K : (3n, 3n) sparse
        Stiffness the modes were computed from, node-major (x, z, psi), N/m.
    n : int
        Number of nodes.
    contact_nodes : (nc,) int array
        Contact node ids.
    omega : (N,) array
        Kept angular eigenfrequencies, rad/s.
    phi : (2n, N) array
        Kept mass-normalised modes (x, z node-major), kg^-1/2.
    """
    from .._residual import residual_flexibility

    cz = 2 * np.asarray(contact_nodes, dtype=np.int64) + 1
    Kc = condensed_stiffness(K, n)
    S = np.linalg.solve(Kc, np.eye(2 * n)[:, cz])[cz]
    return residual_flexibility(0.5 * (S + S.T), phi[cz], omega)


def condensed_modes(
    K: sp.spmatrix,
    mass: np.ndarray,
    n_modes: int | None = None,
    max_frequency_hz: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Condense the rotations out of K, solve ``K_c phi = omega^2 M phi`` with lumped M.

    Parameters
    ----------
    K : (3n, 3n) sparse
        Stiffness, node-major (x, z, psi).
    mass : (n,) array
        Lumped translational mass per node, kg (on x and z).
    n_modes : int, optional
        Keep the lowest ``n_modes``; default all 2n.
    max_frequency_hz : float, optional
        Keep only modes up to this frequency, Hz (combined with ``n_modes``).

    Returns
    -------
    omega : (N,) rad/s, ascending; phi : (2n, N) mass-normalised (x, z node-major).
    """
    n = mass.size
    Kc = condensed_stiffness(K, n)
    dinv = 1.0 / np.sqrt(np.repeat(mass, 2))
    A = dinv[:, None] * Kc * dinv[None, :]
    nd = 2 * n
    if n_modes is None:
        n_modes = nd
    if isinstance(n_modes, bool) or int(n_modes) != n_modes or not 1 <= n_modes <= nd:
        raise ValueError(f"n_modes must be an integer in [1, {nd}] (2 per node), got {n_modes!r}")
    if n_modes == nd:
        lam, V = sla.eigh(A, driver="evd")
    else:
        lam, V = sla.eigh(A, subset_by_index=[0, int(n_modes) - 1], driver="evr")
    if max_frequency_hz is not None:
        fmax = float(max_frequency_hz)
        if not np.isfinite(fmax) or fmax <= 0:
            raise ValueError(f"max_frequency_hz must be a positive frequency (Hz), got {fmax!r}")
        keep = lam <= (2 * np.pi * fmax) ** 2
        if not np.any(keep):
            raise ValueError(
                f"no mode below max_frequency_hz = {fmax:g} Hz (lowest "
                f"{np.sqrt(max(lam[0], 0)) / 2 / np.pi:.1f} Hz); raise the limit"
            )
        lam, V = lam[keep], V[:, keep]
    if lam[0] <= 0:
        raise ValueError(
            f"the ring's stiffness is not positive definite (lowest eigenvalue {lam[0]:.3e} "
            "1/s^2): check the foundation stiffnesses kr, kt (> 0) and the load"
        )
    phi = dinv[:, None] * V
    # deterministic signs: the largest component of each mode positive
    j = np.argmax(np.abs(phi), axis=0)
    phi *= np.sign(phi[j, np.arange(phi.shape[1])])[None, :]
    return np.sqrt(lam), phi


def _contact_selection(theta: np.ndarray, half_angle: float) -> np.ndarray:
    half = float(half_angle)
    if not np.isfinite(half) or half <= 0 or half >= np.pi:
        raise ValueError(f"contact_half_angle must be in (0, pi) rad, got {half_angle!r}")
    return np.flatnonzero(np.abs(np.mod(theta + np.pi, 2 * np.pi) - np.pi) <= half + 1e-12)


def _modes3(phi: np.ndarray, n: int) -> np.ndarray:
    modes = np.zeros((n, 3, phi.shape[1]))
    modes[:, 0, :] = phi[0::2]
    modes[:, 2, :] = phi[1::2]
    return modes


def _provenance(kind: str, params: RingParams, theta: np.ndarray, extra: dict) -> str:
    gaps = np.degrees(np.diff(np.append(theta, theta[0] + 2 * np.pi)))
    d = {
        "builder": f"contactsim.tyres.ring.{kind}",
        "model": "in-plane co-rotational Euler-Bernoulli ring, follower pressure, polar "
        "foundation; rotations condensed, lumped mass",
        "params_SI": params.as_dict(),
        "n_nodes": int(theta.size),
        "min_spacing_deg": float(gaps.min()),
        "max_spacing_deg": float(gaps.max()),
    }
    d.update(extra)
    return json.dumps(d, sort_keys=True)


def build_ring(
    params: RingParams | None = None,
    *,
    n_elements: int = 180,
    contact_refine: tuple[float, float] | None = None,
    contact_half_angle: float = DEFAULT_CONTACT_HALF_ANGLE,
    n_modes: int | None = None,
    max_frequency_hz: float | None = None,
    name: str = "builtin:ring",
) -> ModalBasis:
    """Unloaded, inflated in-plane ring tyre as a modal basis (rim fixed).

    The ring lies in the x-z plane, wheel centre at the origin, node i at
    ``(-a sin theta_i, 0, -a cos theta_i)`` (``theta = atan2(-x, -z)``, 0 at the bottom).
    Finite elements: co-rotational beams (bending EI, extension EA, pre-tension
    T0 = p b a in equilibrium with the follower pressure, whose load stiffness is
    included) on radial and tangential springs kr, kt; the stiffness is the exact Hessian
    at the inflated state. Rotations are condensed statically; the mass (rhoA x tributary
    arc length) is lumped on the translations, so the condensation is exact.

    Parameters
    ----------
    params : RingParams, optional
        Ring parameters, SI (default: 185/70 R14 class, :class:`RingParams`).
    n_elements : int
        Elements round the circumference (uniform spacing 2 pi / n_elements), or the coarse
        spacing when ``contact_refine`` is given. Default 180 (2 deg).
    contact_refine : (half_angle_rad, spacing_rad), optional
        Refine the grid near the bottom (see :func:`ring_angles`).
    contact_half_angle : float
        Nodes with |theta| <= this (rad) are the ``contact_nodes`` (default 15 deg).
    n_modes : int, optional
        Keep the lowest ``n_modes`` (default: all, two per node).
    max_frequency_hz : float, optional
        Keep only the modes up to this frequency, Hz. For M-ALE keep the modes whose
        wavenumber the grid resolves (n h <~ 1.5); ``BUILTINS`` uses 800 Hz as the paper.
    name : str
        Basis name.

    Returns
    -------
    ModalBasis
        ``omega`` rad/s, ``modes`` (n, 3, N) mass-normalised with the lumped ``mass``
        (kg per node), ``section`` zeros (one line), ``contact_nodes``, ``contact_area``
        (tributary arc length x tread width, m^2), ``rolling_radius_m`` = a,
        ``pressure_Pa``, ``load_N`` = 0, ``road_z`` = -a (touching),
        ``residual_flexibility`` of the dropped modes at the contact nodes (m/N).
    """
    p = RingParams() if params is None else params
    if not isinstance(p, RingParams):
        raise TypeError(f"params must be a RingParams, got {type(p).__name__}")
    theta = ring_angles(n_elements, contact_refine)
    ring = CorotRing(theta, p)
    q0 = np.zeros(ring.ndof)
    K0 = ring.tangent(q0)
    omega, phi = condensed_modes(K0, ring.mass, n_modes, max_frequency_hz)
    n = theta.size
    nodes = np.column_stack([ring.X[:, 0], np.zeros(n), ring.X[:, 1]])
    cn = _contact_selection(theta, contact_half_angle)
    residual = ring_residual(K0, n, cn, omega, phi)
    return ModalBasis(
        nodes=nodes,
        omega=omega,
        modes=_modes3(phi, n),
        mass=ring.mass.copy(),
        section=np.zeros(n, dtype=np.int64),
        nodes_ref=nodes.copy(),
        theta_ref=theta.copy(),
        static_force=None,
        contact_nodes=cn,
        contact_area=ring.ell[cn] * p.width,
        road_z=-p.radius,
        load_N=0.0,
        pressure_Pa=p.pressure,
        rolling_radius_m=p.radius,
        residual_flexibility=residual,
        name=name,
        provenance=_provenance(
            "build_ring",
            p,
            theta,
            {
                "max_frequency_hz": max_frequency_hz,
                "contact_refine": None
                if contact_refine is None
                else list(map(float, contact_refine)),
                "n_elements": int(n_elements),
            },
        ),
        mass_rtol=1e-10,
    )
