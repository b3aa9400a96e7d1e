"""Closed forms of the ring (contactsim.tyres.ring._reference) against each other and
against an independent rotating-frame finite-element model."""

import numpy as np
import pytest
import scipy.linalg as sla

from contactsim.tyres.ring import (
    RingParams,
    build_ring,
    harmonic_frequencies,
    harmonic_stiffness,
    inextensible_frequency,
)
from contactsim.tyres.ring._corot import CorotRing
from contactsim.tyres.ring._linear import condensed_modes, ring_angles

N = np.arange(0, 16)


def test_default_first_radial_mode_near_80_hz():
    f = inextensible_frequency([0, 1, 2], RingParams()) / (2 * np.pi)
    assert 75 < f[1] < 85, f"n=1 (first radial) mode at {f[1]:.1f} Hz, issue asks ~80 Hz"
    assert f[0] < f[1] < f[2]


def test_harmonic_stiffness_hermitian():
    for n in (0, 1, 3, 10):
        H = harmonic_stiffness(n)
        np.testing.assert_allclose(H, H.conj().T, rtol=0, atol=1e-9 * abs(H).max())


def test_inextensible_limit_converges_as_one_over_EA():
    dev = {}
    for ea in (1e8, 1e10):
        p = RingParams(EA=ea)
        h = harmonic_frequencies(N, p)[:, 0, 0]
        dev[ea] = np.abs(h / inextensible_frequency(N, p) - 1)
    assert dev[1e10].max() < 1e-6, f"inextensible limit off by {dev[1e10].max():.2e}"
    ratio = dev[1e8][1:] / dev[1e10][1:]
    np.testing.assert_allclose(ratio, 100.0, rtol=2e-2, err_msg="deviation is not O(1/EA)")
    # the default ring is stiff enough for the closed form within 0.15 %
    p = RingParams()
    h = harmonic_frequencies(N, p)[:, 0, 0]
    np.testing.assert_allclose(h, inextensible_frequency(N, p), rtol=1.5e-3)


def test_spin_zero_plus_minus_equal():
    h = harmonic_frequencies(N, spin=0.0)
    np.testing.assert_allclose(h[:, 0], h[:, 1], rtol=1e-12)


@pytest.mark.parametrize("n", [1, 2, 3, 6])
def test_coriolis_split_bryan_factor(n):
    """Inextensible, small spin: rotating split 4 n W/(n^2+1), fixed 2 n W (n^2-1)/(n^2+1)."""
    p = RingParams(EA=1e10)
    W = 5.0
    r = harmonic_frequencies(n, p, spin=W)
    f = harmonic_frequencies(n, p, spin=W, frame="fixed")
    np.testing.assert_allclose(
        r[0, 0] - r[1, 0], 4 * n * W / (n**2 + 1), rtol=1e-4, err_msg="rotating-frame split"
    )
    np.testing.assert_allclose(
        f[1, 0] - f[0, 0],
        2 * n * W * (n**2 - 1) / (n**2 + 1),
        rtol=1e-4,
        atol=1e-6,
        err_msg="fixed-frame split",
    )
    np.testing.assert_allclose(f[0], r[0] - n * W, rtol=1e-14)
    np.testing.assert_allclose(f[1], r[1] + n * W, rtol=1e-14)


def test_spin_softening_n0():
    """n = 0 rigid rotation on kt: omega_r^2 = kt/rhoA - W^2 (Coriolis couples only to w,
    which is extensional and much stiffer): checked to first order."""
    p = RingParams()
    W = 30.0
    r = harmonic_frequencies(0, p, spin=W)[0, 0]
    np.testing.assert_allclose(r**2, p.kt / p.rhoA - W**2, rtol=2e-3)


def _fe_rotating_frequencies(n_elements, spin, p):
    """Rotating-frame FE ring: lumped Cartesian masses with Coriolis 2 W x v and spin
    softening -W^2 q; the ring turns towards +theta (clockwise in the x-z plane)."""
    theta = ring_angles(n_elements)
    ring = CorotRing(theta, p)
    # condensed K via eigenpairs of the full set (exact: rotations carry no mass)
    omega, phi = condensed_modes(ring.tangent(np.zeros(ring.ndof)), ring.mass)
    m = np.repeat(ring.mass, 2)
    Kc = (m[:, None] * phi) @ np.diag(omega**2) @ (m[:, None] * phi).T
    nd = m.size
    G = np.zeros((nd, nd))
    idx = np.arange(0, nd, 2)
    G[idx, idx + 1] = 1.0  # x-row gets + v_z
    G[idx + 1, idx] = -1.0  # z-row gets - v_x
    Minv = 1.0 / m
    A = np.zeros((2 * nd, 2 * nd))
    A[:nd, nd:] = np.eye(nd)
    A[nd:, :nd] = -(Minv[:, None] * Kc) + spin**2 * np.eye(nd)
    A[nd:, nd:] = -2 * spin * G
    s = sla.eigvals(A)
    w = np.sort(s.imag[s.imag > 0])
    return w


def test_rotating_frame_against_fe_gyroscopic_model():
    """The continuum 2x2 per-harmonic problem vs an independent discrete rotating-frame
    model (Cartesian Coriolis of lumped masses) at 100 km/h. The FE discretisation error
    (O(h^2), ~1.2 % at mode 16, n = 8, on 4 deg) is the same at every spin, so the spin-induced
    shifts are compared (0.5 % of the shift for n <= 4, 5 % up to n = 8: O(h^2), measured
    3.6 % -> 0.9 % from 4 to 2 deg), the frequencies to 1.5 %."""
    p = RingParams()
    spin = 87.8
    ns = np.arange(0, 30)

    def ref(w):
        h = harmonic_frequencies(ns, p, spin=w)
        return np.sort(np.concatenate([h[0, 0], h[1:, 0].ravel(), h[1:, 1].ravel()]))

    k = 16
    fe = _fe_rotating_frequencies(90, spin, p)[:k]
    fe0 = _fe_rotating_frequencies(90, 0.0, p)[:k]
    r, r0 = ref(spin)[:k], ref(0.0)[:k]
    np.testing.assert_allclose(fe, r, rtol=1.5e-2, err_msg="rotating-frame FE vs 2x2 problem")
    shift_fe, shift_ref = fe - fe0, r - r0
    assert np.max(np.abs(shift_ref)) > 40.0, "spin effect too small to test anything"
    np.testing.assert_allclose(
        shift_fe[:8],
        shift_ref[:8],
        rtol=5e-3,
        atol=5e-2,
        err_msg="spin-induced shifts (Coriolis + softening), n <= 4",
    )
    np.testing.assert_allclose(
        shift_fe,
        shift_ref,
        rtol=5e-2,
        atol=5e-2,
        err_msg="spin-induced shifts (Coriolis + softening), n <= 10",
    )


def test_bad_input_messages():
    with pytest.raises(ValueError, match="integers"):
        harmonic_frequencies(1.5)
    with pytest.raises(ValueError, match="n >= 0"):
        harmonic_frequencies(-1)
    with pytest.raises(ValueError, match="frame"):
        harmonic_frequencies(1, frame="inertial")
    with pytest.raises(ValueError, match="unstable"):
        harmonic_frequencies(0, spin=600.0)
    with pytest.raises(TypeError, match="RingParams"):
        inextensible_frequency(1, {"EI": 1})
    with pytest.raises(ValueError, match="positive"):
        RingParams(EI=-1.0)
    with pytest.raises(ValueError, match="finite"):
        RingParams(kr=float("nan"))
    assert build_ring  # imported for the package's public API
