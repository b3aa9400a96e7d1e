"""The unloaded FE ring (build_ring) against the independent closed forms."""

import numpy as np
import pytest

from contactsim import ModalBasis
from contactsim.basis import node_angles
from contactsim.tyres.ring import (
    BUILTINS,
    RingParams,
    build_ring,
    harmonic_frequencies,
    ring_angles,
)
from contactsim.tyres.ring._corot import CorotRing


def _reference_sorted(p, nmax=80):
    h = harmonic_frequencies(np.arange(0, nmax), p)
    return np.sort(np.concatenate([h[:, 0].ravel(), h[1:, 0].ravel()]))


def test_basis_schema_and_geometry():
    p = RingParams()
    b = build_ring(p, n_elements=72)
    assert b.n_nodes == 72 and b.n_modes == 144
    assert b.normalisation_error() < 1e-10
    np.testing.assert_array_equal(b.modes[:, 1, :], 0.0)
    np.testing.assert_array_equal(b.section, 0)
    np.testing.assert_allclose(np.hypot(b.nodes[:, 0], b.nodes[:, 2]), p.radius, rtol=1e-14)
    np.testing.assert_allclose(node_angles(b.nodes), b.theta_ref, atol=1e-14)
    i0 = int(np.argmin(np.abs(b.theta_ref)))
    np.testing.assert_allclose(b.nodes[i0], [0, 0, -p.radius], atol=1e-15)
    th = b.theta_ref[b.contact_nodes]
    assert np.all(np.abs(th) <= np.radians(15) + 1e-12) and th.size == 7
    np.testing.assert_allclose(b.contact_area, 2 * np.pi * p.radius / 72 * p.width, rtol=1e-12)
    np.testing.assert_allclose(b.mass.sum(), 2 * np.pi * p.radius * p.rhoA, rtol=1e-12)
    assert b.rolling_radius_m == p.radius and b.pressure_Pa == p.pressure
    assert b.static_force is None and not b.is_loaded
    assert np.all(np.diff(b.omega) >= 0)
    assert callable(BUILTINS["builtin:ring"])


def test_inflated_reference_is_equilibrium():
    th = ring_angles(60, (np.radians(20), np.radians(1.0)))
    ring = CorotRing(th, RingParams())
    r = ring.residual(np.zeros(ring.ndof))
    assert np.abs(r).max() < 1e-9 * RingParams().T0, "inflated polygon is not in equilibrium"


def test_converges_to_harmonic_problem_order_two():
    """Lowest 30 frequencies vs the continuum 2x2 problem: O(h^2) (faceted ring, lumped
    mass); 0.8 % at 2 deg for n up to ~15 (measured 7.6e-3)."""
    p = RingParams()
    ref = _reference_sorted(p)
    ns = np.array([45, 90, 180])
    errs = []
    for ne in ns:
        b = build_ring(p, n_elements=int(ne))
        errs.append(np.max(np.abs(b.omega[:30] / ref[:30] - 1)))
    order = -np.polyfit(np.log(ns), np.log(errs), 1)[0]
    assert 1.9 < order < 2.1, f"convergence order {order:.2f}, errors {errs}"
    assert errs[-1] < 1e-2, f"2 deg ring off the continuum by {errs[-1]:.2e}"
    # the n = 1 pair (first radial) at 2 deg: 5e-7
    np.testing.assert_allclose(b.omega[1:3], ref[1:3], rtol=1e-6)


def test_contact_refined_grid():
    p = RingParams()
    b = build_ring(p, n_elements=90, contact_refine=(np.radians(15), np.radians(0.8)))
    th = b.theta_ref
    assert np.all(np.diff(th) > 0) and th.min() >= -np.pi and th.max() < np.pi
    sp_in = np.diff(th[np.abs(th) <= np.radians(15)])
    np.testing.assert_allclose(sp_in, np.radians(0.8), rtol=1e-9)
    assert b.contact_nodes.size == 37
    inner = np.abs(b.theta_ref[b.contact_nodes]) < np.radians(14.0)
    np.testing.assert_allclose(
        b.contact_area[inner],
        p.radius * p.width * np.radians(0.8),
        rtol=1e-9,
        err_msg="tributary arc x width",
    )
    np.testing.assert_allclose(b.mass.sum(), 2 * np.pi * p.radius * p.rhoA, rtol=1e-12)
    ref = _reference_sorted(p)
    np.testing.assert_allclose(
        b.omega[:16], ref[:16], rtol=1.5e-2, err_msg="refined 0.8/4 deg ring vs continuum"
    )
    assert b.normalisation_error() < 1e-10


def test_n_modes_and_roundtrip(tmp_path):
    b = build_ring(n_elements=48, n_modes=10)
    full = build_ring(n_elements=48)
    assert b.n_modes == 10
    np.testing.assert_allclose(b.omega, full.omega[:10], rtol=1e-10)
    b.save(tmp_path / "ring.npz")
    c = ModalBasis.load(tmp_path / "ring.npz")
    np.testing.assert_array_equal(c.omega, b.omega)
    np.testing.assert_array_equal(c.theta_ref, b.theta_ref)
    assert c.name == "builtin:ring"


def test_bad_input_messages():
    with pytest.raises(ValueError, match="n_elements"):
        build_ring(n_elements=4)
    with pytest.raises(ValueError, match="n_elements"):
        build_ring(n_elements="ninety")
    with pytest.raises(ValueError, match="contact_refine"):
        build_ring(n_elements=90, contact_refine=0.1)
    with pytest.raises(ValueError, match="coarser"):
        build_ring(n_elements=90, contact_refine=(0.2, 0.1))
    with pytest.raises(ValueError, match="n_modes"):
        build_ring(n_elements=20, n_modes=41)
    with pytest.raises(ValueError, match="contact_half_angle"):
        build_ring(n_elements=20, contact_half_angle=-1.0)
    with pytest.raises(TypeError, match="RingParams"):
        build_ring({"EI": 5.0})
