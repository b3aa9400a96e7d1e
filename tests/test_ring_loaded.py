"""The loaded ring: static contact solve and linearisation about the deformed state."""

import numpy as np
import pytest

from contactsim import ModalBasis
from contactsim.tyres.ring import (
    BUILTINS,
    DEFAULT_LOADED_REFINE,
    RingLoadError,
    RingParams,
    build_loaded_ring,
    build_ring,
    ring_angles,
)
from contactsim.tyres.ring._loaded import _static_solution

LOAD = 2750.0


@pytest.fixture(scope="module")
def loaded():
    return build_loaded_ring(load=LOAD, return_info=True)


@pytest.fixture(scope="module")
def unloaded():
    return build_ring(n_elements=90, contact_refine=DEFAULT_LOADED_REFINE)


def test_static_force_and_geometry(loaded):
    b, info = loaded
    f = b.static_force
    assert isinstance(b, ModalBasis) and b.is_loaded
    np.testing.assert_allclose(f[:, 2].sum(), LOAD, rtol=1e-12, err_msg="sum of contact forces")
    np.testing.assert_array_equal(f[:, :2], 0.0)
    assert np.all(f[:, 2] >= 0)
    on = np.flatnonzero(f[:, 2] > 0)
    assert set(on) <= set(b.contact_nodes), "contact force outside the potential zone"
    assert on.size == info["n_contact"] >= 5
    np.testing.assert_allclose(b.nodes[on, 2], b.road_z, atol=1e-9, err_msg="patch on road")
    off = np.setdiff1d(np.arange(b.n_nodes), on)
    assert np.all(b.nodes[off, 2] >= b.road_z - 1e-9), "penetration off the patch"
    assert info["static_contact_force_N"] == pytest.approx(LOAD, rel=1e-12)
    assert b.load_N == LOAD and b.pressure_Pa == RingParams().pressure
    np.testing.assert_allclose(b.road_z, -RingParams().radius + info["deflection_mm"] / 1e3)
    # nodes_ref is the inflated circle, theta_ref its angles
    np.testing.assert_allclose(np.hypot(b.nodes_ref[:, 0], b.nodes_ref[:, 2]), 0.30, rtol=1e-14)
    np.testing.assert_allclose(b.theta_ref, ring_angles(90, DEFAULT_LOADED_REFINE))
    assert b.normalisation_error() < 1e-10
    # plausibility (issue 3): passenger-car vertical stiffness, patch of a few cm
    assert 150 < info["vertical_stiffness_N_per_mm"] < 300
    assert 30 < info["patch_length_mm"] < 120
    for key in (
        "n_dof",
        "n_modes",
        "frequencies_hz",
        "build_seconds",
        "patch_width_mm",
        "newton_iterations",
    ):
        assert key in info
    assert set(BUILTINS) == {"builtin:ring", "builtin:ring-loaded"}


def test_patch_interior_carries_pressure_plus_foundation(loaded):
    """Inside the flat patch the ring is straight: the road carries p b + kr w per metre
    (beam theory puts concentrated forces at the patch edges)."""
    b, info = loaded
    p = RingParams()
    on = np.flatnonzero(b.static_force[:, 2] > 0)
    inner = on[2:-2]
    w = np.hypot(b.nodes[inner, 0], b.nodes[inner, 2]) - p.radius
    ell = np.abs(np.gradient(b.nodes[on, 0]))[2:-2]
    q = b.static_force[inner, 2] / ell
    np.testing.assert_allclose(
        q,
        p.pressure * p.width - p.kr * w,
        rtol=2e-2,
        err_msg="contact line load in the flat patch, N/m",
    )


def test_zero_load_reproduces_linear_ring(unloaded):
    b0, info = build_loaded_ring(load=0.0, return_info=True)
    np.testing.assert_allclose(b0.omega, unloaded.omega, rtol=1e-10)
    np.testing.assert_allclose(b0.nodes, unloaded.nodes, atol=1e-15)
    np.testing.assert_array_equal(b0.static_force, 0.0)
    assert b0.rolling_radius_m == pytest.approx(0.30, rel=1e-7)
    assert info["newton_iterations"] == 0


def test_loaded_frequencies_vs_unloaded(loaded, unloaded):
    """What the ring shows: the n = 0 and n >= 2 families drop by 0.3-2 % under 2750 N
    and a bit more under 4350 N; the n = 1 pair (rigid translation on the sidewalls,
    no ring deformation) stays within 0.1 %."""
    b, _ = loaded
    fl, fu = b.frequencies_hz[:12], unloaded.frequencies_hz[:12]
    n1 = [1, 2]
    others = [0, 3, 4, 5, 6, 7, 8, 9, 10, 11]
    np.testing.assert_allclose(fl[n1], fu[n1], rtol=1e-3, err_msg="n=1 pair")
    drop = 1 - fl[others] / fu[others]
    assert np.all(drop > 1e-3) and np.all(drop < 5e-2), f"relative drops {drop}"
    f4 = build_loaded_ring(load=4350.0).frequencies_hz[:12]
    assert np.all(f4[others] < fl[others]), "4350 N not below 2750 N"


def test_tangent_is_derivative_of_residual():
    """Linearised stiffness at the loaded state vs central differences of the non-linear
    residual (self-consistency 1e-6)."""
    theta = ring_angles(36, (np.radians(15), np.radians(2.0)))
    ring, solver, *_ = _static_solution(RingParams(), LOAD, theta, 4, 25, 1e-9)
    q = solver.q
    K = ring.tangent(q).toarray()
    np.testing.assert_allclose(K, K.T, rtol=0, atol=1e-9 * np.abs(K).max())
    h = 1e-7
    cols = []
    for j in range(ring.ndof):
        e = np.zeros(ring.ndof)
        e[j] = h
        cols.append((ring.residual(q + e) - ring.residual(q - e)) / (2 * h))
    Kfd = np.column_stack(cols)
    err = np.abs(K - Kfd).max() / np.abs(K).max()
    assert err < 1e-6, f"tangent vs finite differences: {err:.2e}"


def test_newton_converges_quadratically(loaded):
    """e_{k+1} <= 50 e_k^2 from the second iterate of each solve on (the first one after an
    active-set change mixes a tiny penetration with the force residual of the new set)."""
    _, info = loaded
    hists = info["newton_histories"]
    pairs = 0
    for h in hists:
        for e0, e1 in zip(h[1:-1], h[2:], strict=False):
            if e1 > 1e-8:  # above the round-off floor
                assert e1 <= 50 * e0**2, f"not quadratic: {e0:.2e} -> {e1:.2e} in {h}"
                pairs += 1
    assert pairs >= 5
    assert hists[-1][-1] <= 1e-9


def test_vertical_stiffness_matches_load_deflection():
    d = {}
    for F in (LOAD - 25.0, LOAD + 25.0):
        d[F] = build_loaded_ring(load=F, n_modes=1, return_info=True)[1]["deflection_mm"]
    _, info = build_loaded_ring(load=LOAD, n_modes=1, return_info=True)
    k_fd = 50.0 / (d[LOAD + 25.0] - d[LOAD - 25.0])
    assert info["vertical_stiffness_N_per_mm"] == pytest.approx(k_fd, rel=2e-2)


def test_failure_names_step_and_remedy():
    with pytest.raises(RingLoadError, match=r"load step 1/4 .*steps=8"):
        build_loaded_ring(load=LOAD, steps=4, max_iter=1)
    with pytest.raises(ValueError, match="load"):
        build_loaded_ring(load=-1.0)
    with pytest.raises(ValueError, match="steps"):
        build_loaded_ring(steps=0)
    with pytest.raises(RingLoadError, match="beyond the potential contact zone"):
        build_loaded_ring(load=8000.0, contact_half_angle=np.radians(10), n_modes=1)


def test_rolling_radius_stencil_is_fornbergs():
    """_rolling_radius uses contactsim.numerics.fornberg_weights: same as the Vandermonde solve."""
    from contactsim.tyres.ring._loaded import _rolling_radius

    rng = np.random.default_rng(3)
    theta = np.sort(np.angle(np.exp(1j * (np.linspace(-np.pi, np.pi, 41)[:-1] + 0.003))))
    theta[18:23] += rng.uniform(-0.01, 0.01, 5)
    xz = np.column_stack([0.3 * np.sin(theta) + 0.01 * theta**3, -0.29 * np.cos(theta)])
    i0 = int(np.argmin(np.abs(theta)))
    idx = (i0 + np.arange(-2, 3)) % theta.size
    h = np.unwrap(theta[idx]) - theta[i0]
    rhs = np.zeros(5)
    rhs[1] = 1.0
    w = np.linalg.solve(np.vander(h, 5, increasing=True).T, rhs)
    ref = float(np.linalg.norm(w @ xz[idx]))
    np.testing.assert_allclose(_rolling_radius(theta, xz), ref, rtol=1e-12, atol=0)
