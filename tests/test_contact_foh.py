"""FOH coefficients and the convolution weights against quadrature and matrix exponentials."""

import numpy as np
import pytest
from scipy.integrate import quad

from contact_helpers import foh_response
from contactsim.contact import foh_coefficients, impulse_table
from contactsim.contact._synthetic import synthetic_system


def _quad_complex(fun, a, b):
    re = quad(lambda x: fun(x).real, a, b, epsabs=0, epsrel=1e-13, limit=200)[0]
    im = quad(lambda x: fun(x).imag, a, b, epsabs=0, epsrel=1e-13, limit=200)[0]
    return re + 1j * im


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize("sdt", [1e-6, 1e-4, 0.05, 0.099, 0.101, 0.7, 3.0])
def test_foh_coefficients_against_quadrature(sdt):
    dt = 1e-4
    s = sdt / dt * np.exp(1j * 2.0)  # a damped pole with |s dt| = sdt
    E, c0, c1 = foh_coefficients(np.array([s]), dt)
    c1_ref = _quad_complex(lambda tau: np.exp(s * (dt - tau)) * tau / dt, 0, dt)
    c0_ref = _quad_complex(lambda tau: np.exp(s * (dt - tau)) * (1 - tau / dt), 0, dt)
    np.testing.assert_allclose(c1[0], c1_ref, rtol=1e-12, err_msg=f"c1 at |s dt| = {sdt}")
    np.testing.assert_allclose(c0[0], c0_ref, rtol=1e-12, err_msg=f"c0 at |s dt| = {sdt}")
    np.testing.assert_allclose(E[0], np.exp(s * dt), rtol=1e-15)


def test_convolution_weights_equal_matrix_exponential():
    """u_n = sum_k H_k df_{n-k} with FOH weights equals the exact integration of the modal
    ODE for a force linear within each step (independent of the eigen-factorisation)."""
    system, modal = synthetic_system(nx=4, ny=2, n_modes=8, spin=40.0, return_modal=True)
    dt, nt = 1e-4, 120
    rng = np.random.default_rng(1)
    df = rng.normal(size=(nt, system.grid.nc))
    df[0] = 0.0
    H = impulse_table(system.L, system.R, system.poles, dt, nt - 1)
    u = np.array([sum(H[k] @ df[n - k] for k in range(n + 1)) for n in range(nt)])
    u_ref = foh_response(modal, df, dt)
    np.testing.assert_allclose(
        u,
        u_ref,
        rtol=0,
        atol=1e-9 * np.max(np.abs(u_ref)),
        err_msg="FOH convolution vs matrix exponential",
    )
    # instantaneous compliance: C_s = int_0^dt g(dt - tau) tau / dt dtau with g(0) = 0,
    # g'(0) = Phi Phi^T, g''(0) = -Phi D~ Phi^T: dt^2/6 g'(0) + dt^3/24 g''(0) + O(dt^4 w^2)
    taylor = dt**2 / 6 * modal.phi @ modal.phi.T - dt**3 / 24 * modal.phi @ modal.Dt @ modal.phi.T
    np.testing.assert_allclose(
        H[0],
        taylor,
        rtol=0,
        atol=0.02 * np.max(np.abs(H[0])),
        err_msg="C_s vs its Taylor expansion (stated 2 % tolerance)",
    )


def test_impulse_table_equals_complex_product():
    """The per-lag real products equal 2 Re(L diag(w_k) R) of the complex form."""
    from contactsim.contact import lag_weights

    system = synthetic_system(nx=4, ny=2, n_modes=8, spin=40.0)
    dt, K = 1e-4, 50
    H = impulse_table(system.L, system.R, system.poles, dt, K)
    w = lag_weights(system.poles, dt, K)
    ref = 2.0 * np.real(np.einsum("im,km,mj->kij", system.L, w, system.R))
    assert H.dtype == np.float64 and H.shape == ref.shape
    np.testing.assert_allclose(H, ref, rtol=0, atol=2e-15 * np.max(np.abs(ref)))
