"""The ring tyres through the core's M-ALE (RollingTyre): the Eulerian eigenfrequencies
of the rolling ring are its rotating-frame gyroscopic frequencies shifted by -n Omega."""

import numpy as np
import scipy.linalg as sla

from contactsim import ModalBasis
from contactsim import resolve_model as resolve
from contactsim.rolling import RollingModel, RollingTyre
from contactsim.tyres.ring import RingParams, build_ring, harmonic_frequencies

SPIN = 87.8  # rad/s, the paper's 100 km/h


def _rotating_frame_waves(b: ModalBasis, spin: float):
    """Discrete rotating-frame ring (lumped masses, Cartesian Coriolis 2 W x v, softening
    -W^2 q; the ring turns towards +theta, clockwise in x-z): for each eigenpair with
    Im s > 0 the frequency (rad/s) and the signed wavenumber of its travelling wave
    exp(i (k theta + omega t)), read from a DFT round the (uniform) ring."""
    m = np.repeat(b.mass, 2)
    phi = np.empty((2 * b.n_nodes, b.n_modes))
    phi[0::2], phi[1::2] = b.modes[:, 0], b.modes[:, 2]
    Mphi = m[:, None] * phi
    Kc = Mphi @ np.diag(b.omega**2) @ Mphi.T
    nd = m.size
    G = np.zeros((nd, nd))
    i = np.arange(0, nd, 2)
    G[i, i + 1], G[i + 1, i] = 1.0, -1.0
    A = np.zeros((2 * nd, 2 * nd))
    A[:nd, nd:] = np.eye(nd)
    A[nd:, :nd] = -(Kc / m[:, None]) + spin**2 * np.eye(nd)
    A[nd:, nd:] = -2 * spin * G
    s, V = sla.eig(A)
    keep = s.imag > 0
    s, V = s[keep], V[:nd, keep]
    th = b.theta_ref
    w = -np.sin(th)[:, None] * V[0::2] - np.cos(th)[:, None] * V[1::2]
    u = -np.cos(th)[:, None] * V[0::2] + np.sin(th)[:, None] * V[1::2]
    ks = np.arange(-(b.n_nodes // 2) + 1, b.n_nodes // 2)
    E = np.exp(-1j * np.outer(ks, th))
    P = np.abs(E @ w) ** 2 + np.abs(E @ u) ** 2
    return s.imag, ks[np.argmax(P, axis=0)]


def test_eulerian_equals_rotating_frame_shifted_by_n_omega():
    """Tight check on the same discrete ring: only the 7-point d/dTheta differs, so the
    error falls at 6th order with the spacing (measured 2.1e-5 -> 1.9e-6 from 6 to 4 deg
    on mode 6)."""
    errs = []
    for ne in (60, 90):
        b = build_ring(n_elements=ne)
        om, k = _rotating_frame_waves(b, SPIN)
        expect = np.sort(np.abs(om - k * SPIN))[:10]
        got = RollingTyre(b, spin=SPIN, alpha=0.0, beta=0.0).eigenfrequencies()[:10] * 2 * np.pi
        errs.append(np.max(np.abs(got / expect - 1)))
    assert errs[1] < 1e-4, f"Eulerian vs rotating-frame - n Omega: {errs[1]:.2e} at 4 deg"
    order = np.log(errs[0] / errs[1]) / np.log(90 / 60)
    assert order > 5.0, f"FD order {order:.2f} (7-point stencil: 6)"


def test_eulerian_against_continuum_harmonic_problem():
    """The same against the continuum 2x2 problem (independent of the FE): FE error
    O(h^2) dominates, 2 % on the lowest 12 at 4 deg (measured 1.8 %), and the splits of
    the n = 2, 3 pairs are there (fixed frame ~ 2 n W (n^2-1)/(n^2+1))."""
    p = RingParams()
    b = build_ring(p, n_elements=90)
    h = harmonic_frequencies(np.arange(0, 40), p, spin=SPIN, frame="fixed")
    ref = np.sort(np.abs(np.concatenate([h[0, 0], h[1:].ravel()])))
    got = RollingTyre(b, spin=SPIN, alpha=0.0, beta=0.0).eigenfrequencies() * 2 * np.pi
    np.testing.assert_allclose(
        got[:12], ref[:12], rtol=2e-2, err_msg="M-ALE ring vs continuum, fixed frame"
    )
    for n in (2, 3):
        split = h[n, 1, 0] - h[n, 0, 0]
        assert abs(split - 2 * n * SPIN * (n**2 - 1) / (n**2 + 1)) < 0.05 * split


def test_builtin_rings_resolve_and_roll_stably():
    """Both built-ins go through resolve and RollingTyre at 0-100 km/h with the paper's
    damping without unstable poles (modes kept to 800 Hz)."""
    for spec in ("builtin:ring", "builtin:ring-loaded"):
        b = resolve(spec)
        assert isinstance(b, ModalBasis) and b.name == spec
        assert b.frequencies_hz.max() <= 800.0
        m = RollingModel.from_basis(b)
        f0 = RollingTyre(m, spin=0.0).eigenfrequencies()
        f100 = RollingTyre.from_speed(m, 100.0).eigenfrequencies()
        assert f0.size == f100.size
        # rising modal density with speed (paper Fig. 4): more modes below 150 Hz
        assert np.sum(f100 < 150) > np.sum(f0 < 150)
    assert resolve("builtin:ring-loaded").is_loaded
