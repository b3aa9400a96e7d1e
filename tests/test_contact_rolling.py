"""The contact loop on the built-in ring tyres through the core's RollingTyre."""

import numpy as np
import pytest

from contactsim.contact import contact_system, foh_coefficients, simulate, tread_compliance
from contactsim.roads import flat, sinusoid

pytestmark = pytest.mark.usefixtures("contact_kernels")


@pytest.fixture(scope="module")
def ring_loaded():
    from contactsim.tyres import resolve

    return resolve("builtin:ring-loaded")


@pytest.fixture(scope="module")
def ring():
    from contactsim.tyres import resolve

    return resolve("builtin:ring")


@pytest.mark.parametrize("speed_kmh", [0.0, 60.0, 100.0])
def test_loaded_ring_flat_road_keeps_static_force(ring_loaded, speed_kmh):
    r = simulate(ring_loaded, flat(), speed_kmh=speed_kmh, duration=0.01, dt=1e-4)
    f0 = r.f0
    assert f0.sum() == pytest.approx(ring_loaded.load_N, rel=1e-9)
    np.testing.assert_allclose(
        r.node_force,
        np.broadcast_to(f0, r.node_force.shape),
        rtol=0,
        atol=1e-9 * f0.max(),
        err_msg=f"f = f0 at {speed_kmh} km/h",
    )
    np.testing.assert_allclose(r.total_force, ring_loaded.load_N, rtol=1e-10)


def test_unloaded_ring_pressed_to_load(ring):
    r = simulate(ring, flat(), speed_kmh=80.0, duration=0.005, dt=1e-4, load=2750.0)
    np.testing.assert_allclose(
        r.total_force,
        2750.0,
        rtol=1e-9,
        err_msg="static load solve and no transient on a flat road",
    )
    assert r.contact_area[0] > 0 and np.all(r.node_force[0][r.node_force[0] > 0] > 0)


def test_loaded_ring_sinusoid_matches_receptance(ring_loaded):
    """Small sinusoid, contact set fixed: steady force vs the loop's discrete transfer
    function (tight) and vs the core's continuous receptance (within (w dt)^2)."""
    speed_kmh, dt, f_exc, amp = 60.0, 1e-4, 120.0, 1e-7
    system = contact_system(ring_loaded, speed_kmh, alpha=300.0)
    lam = system.speed / f_exc
    r = simulate(system, sinusoid(amp, lam), duration=0.25, dt=dt)
    g = system.grid
    A = np.flatnonzero(g.f0 > 0)
    assert np.all(r.node_force[:, A] > 0), "test premise: no loss of contact"
    assert np.all(r.node_force[:, g.f0 == 0] == 0), "test premise: no new contact"
    w = 2 * np.pi * f_exc
    # the roads' sinusoid: amp sin(2 pi xi / wl) = Im(amp exp(i k xi))
    hhat = -1j * amp * np.exp(1j * 2 * np.pi * (g.xy[A, 0] + r.params["xi0"]) / lam)
    Ct = tread_compliance(g)[np.ix_(A, A)]
    s, L, R = system.poles, system.L, system.R
    E, c0, c1 = foh_coefficients(s, dt)
    b = c0 + c1 * E
    z = np.exp(-1j * w * dt)
    Hd = (
        2 * np.real((L * c1) @ R)
        + (L * (b * z / (1 - E * z))) @ R
        + (L.conj() * (b.conj() * z / (1 - E.conj() * z))) @ R.conj()
    )[np.ix_(A, A)]
    dfd = np.linalg.solve(Hd + Ct, hhat)
    t = r.t[-300:]
    pred = np.real(dfd[None, :] * np.exp(1j * w * t[:, None]))
    meas = r.node_force[-300:][:, A] - g.f0[A]
    np.testing.assert_allclose(
        meas,
        pred,
        rtol=0,
        atol=1e-6 * np.abs(pred).max(),
        err_msg="steady state vs discrete transfer function",
    )
    from contactsim.rolling import RollingTyre

    tyre = RollingTyre.from_speed(ring_loaded, speed_kmh, alpha=300.0)
    dofs = [(int(n), "z") for n in g.node_ids[A]]
    Hc = tyre.receptance([f_exc], dofs, dofs)[0]
    dfc = np.linalg.solve(Hc + Ct, hhat)
    err = np.max(np.abs(dfc - dfd)) / np.max(np.abs(dfd))
    assert err < (w * dt) ** 2, f"vs continuous receptance {err:.3e} >= (w dt)^2"
