"""Tread compliance: Love's rectangle against quadrature, the layer against Winkler."""

import numpy as np
import pytest
from scipy.integrate import dblquad

from contactsim.contact import (
    ContactGrid,
    halfspace_compliance,
    layer_compliance,
    rectangle_displacement,
    tread_compliance,
)


def test_love_square_centre_closed_form():
    a, E, nu = 2e-3, 5e6, 0.5
    w = rectangle_displacement(0.0, 0.0, a, a, E, nu)
    ref = (1 - nu**2) / (np.pi * E) * 8 * a * np.log(1 + np.sqrt(2))
    np.testing.assert_allclose(w, ref, rtol=1e-13, err_msg="Love: centre of a square")


@pytest.mark.parametrize(
    "depth, point",
    [(0.0, (5e-3, 1e-3)), (1.5e-3, (5e-3, 1e-3)), (1.5e-3, (1e-3, 0.5e-3)), (8e-3, (1e-3, 0.5e-3))],
)
def test_rectangle_displacement_against_boussinesq_quadrature(depth, point):
    """(the surface point inside the loaded cell is the Love closed form of the test above)"""
    a, b, E, nu = 2e-3, 3e-3, 5e6, 0.3
    x, y = point

    def kernel(yp, xp):
        R = np.sqrt((x - xp) ** 2 + (y - yp) ** 2 + depth**2)
        return (1 + nu) / (2 * np.pi * E) * (2 * (1 - nu) / R + depth**2 / R**3)

    ref = dblquad(kernel, -a, a, -b, b, epsabs=0, epsrel=1e-11)[0]
    w = rectangle_displacement(x, y, a, b, E, nu, depth)
    np.testing.assert_allclose(w, ref, rtol=1e-9, err_msg=f"Boussinesq at depth {depth}")


def _grid(n, d, dy=None):
    x = (np.arange(n) - (n - 1) / 2) * d
    y = (np.arange(n) - (n - 1) / 2) * (d if dy is None else dy)
    X, Y = np.meshgrid(x, y)
    xy = np.column_stack([X.ravel(), Y.ravel()])
    return ContactGrid(xy=xy, z_static=np.zeros(len(xy)))


def test_layer_tends_to_winkler_for_nu_zero():
    """nu = 0, patch much wider than the layer: uniform pressure compresses it by p h / E."""
    E, h, d = 5e6, 2e-3, 2e-3
    g = _grid(25, d)
    C = layer_compliance(g, E, h, nu=0.0)
    p = 1e5
    u = C @ (p * g.area)
    centre = np.argmin(np.hypot(*g.xy.T))
    np.testing.assert_allclose(
        u[centre], p * h / E, rtol=0.01, err_msg="layer (Steinbrenner, nu = 0) vs Winkler h/E"
    )
    # and a half-space is much softer than the layer under the same patch
    Ch = halfspace_compliance(g, E, nu=0.0)
    assert (Ch @ (p * g.area))[centre] > 5 * u[centre]


def test_influence_symmetry_and_winkler_values():
    g = _grid(5, 2e-3)
    C = halfspace_compliance(g, 5e6, 0.5)
    np.testing.assert_allclose(C, C.T, rtol=1e-12, err_msg="equal cells: symmetric")
    assert np.all(np.linalg.eigvalsh(0.5 * (C + C.T)) > 0), "positive definite"
    g2 = ContactGrid(
        xy=np.array([[0.0, 0.0], [3e-3, 0.0], [4e-3, 0.0]]),
        z_static=np.zeros(3),
        area=np.array([1e-5, 2e-5, 3e-5]),
    )
    C2 = halfspace_compliance(g2, 5e6, 0.5)
    assert abs(C2[0, 1] - C2[1, 0]) > 1e-3 * abs(C2[0, 1]), "unequal cells: not symmetric"
    W = tread_compliance(g2)
    np.testing.assert_allclose(
        np.diag(W), 1 / (6.25e8 * g2.area), rtol=1e-14, err_msg="Winkler default k_w = 5 MPa / 8 mm"
    )
    R = np.full((3, 3), 1e-7)
    np.testing.assert_allclose(tread_compliance(g2, "none", residual=R), R)
    with pytest.raises(ValueError, match="unknown tread"):
        tread_compliance(g2, "foam")
    with pytest.raises(ValueError, match="residual"):
        tread_compliance(g2, residual=np.eye(2))
    with pytest.raises(ValueError, match="Poisson"):
        halfspace_compliance(g2, 5e6, 0.7)
    with pytest.raises(ValueError, match="single lateral line"):
        ContactGrid(xy=np.array([[0.0, 0.0], [1e-3, 0.0]]), z_static=np.zeros(2))


def test_grid_lines_follow_the_model_section():
    """from_model groups lines by the model's section, not by y gaps > 0.1 mm: a tread
    line whose y wanders by 0.3 mm is still one line."""
    from types import SimpleNamespace

    x = np.arange(6) * 2e-3
    y0 = np.array([0.0, 3e-4, 0.0, 3e-4, 0.0, 3e-4])
    pos = np.zeros((13, 3))
    pos[:6, 0], pos[:6, 1] = x, y0
    pos[6:12, 0], pos[6:12, 1] = x, 5e-3
    model = SimpleNamespace(
        name="jitter",
        contact_nodes=np.arange(12) + 100,
        contact_index=np.arange(12),
        positions=pos,
        section=np.r_[np.zeros(6, int), np.ones(6, int), 7],
    )
    g = ContactGrid.from_model(model)
    assert g.n_lines == 2
    assert g.spacing == pytest.approx(2e-3)
    np.testing.assert_allclose(g.cell_dx, 2e-3, rtol=1e-12)
    np.testing.assert_allclose(g.cell_dy, 5e-3 - 1.5e-4, rtol=1e-12)
    # without sections the y-gap rule is the fallback
    assert ContactGrid(xy=pos[:12, :2], z_static=np.zeros(12)).n_lines == 3
