"""Section mesh, angle grid and revolve of the FE tyre; the fibre material's derivatives."""

import numpy as np
import pytest

from contactsim.tyres.fe3d import (
    REGIONS,
    FibreNeoHooke,
    TyreSection,
    revolve_angles,
    revolve_section,
    section_mesh,
)


def test_angle_grid_spacing_and_paper_nodes():
    a = revolve_angles(0.8, 4.0, 14.4)
    assert a[0] == 0.0 and a[-1] == 360.0
    d = np.diff(a)
    fine = (a[:-1] < 14.4 - 1e-9) | (a[:-1] >= 360 - 14.4 - 1e-9)
    np.testing.assert_allclose(d[fine], 0.8, atol=1e-9, err_msg="fine spacing in the zone")
    assert np.all(d[~fine] <= 4.0 + 1e-9) and np.all(d[~fine] >= 3.5)
    # the paper's nodes 3/4 at -/+10.4 deg lie exactly on the fine grid
    for th in (10.4, 360 - 10.4):
        assert np.min(np.abs(a - th)) < 1e-9, f"no layer at {th} deg"


@pytest.mark.parametrize(
    "kw",
    [
        dict(contact_spacing_deg=0.0),
        dict(spacing_deg=-1.0),
        dict(contact_half_angle_deg=95.0),
        dict(contact_spacing_deg=float("nan")),
    ],
)
def test_angle_grid_rejects_bad_input(kw):
    with pytest.raises(ValueError, match="deg"):
        revolve_angles(**kw)


def test_section_geometry_185_70_r14():
    sm = section_mesh()
    p = sm.points
    # 185/70 R14: outer radius 177.8 + 0.7 * 185 = 307.3 mm; width about 185 mm
    np.testing.assert_allclose(p[:, 1].max(), 0.307, atol=2e-3, err_msg="outer radius")
    np.testing.assert_allclose(np.ptp(p[:, 0]), 0.185, atol=6e-3, err_msg="section width")
    assert p[:, 1].min() > 0.1778, "the bead must sit above the 14 inch rim radius"
    names = {REGIONS[k] for k in np.unique(sm.region)}
    assert names == {"carcass", "belt", "tread", "sidewall"}
    # the belt lies under the tread, the carcass on the cavity side everywhere
    assert np.all(sm.region[sm.cell_t == 0] == REGIONS.index("carcass"))
    belt_y = p[sm.cells[sm.region == REGIONS.index("belt")]][..., 0]
    assert np.abs(belt_y).max() < 0.07
    # symmetric about y = 0
    np.testing.assert_allclose(np.sort(p[:, 0]), np.sort(-p[:, 0]), atol=1e-12)


def test_section_rejects_bad_refinement():
    with pytest.raises(ValueError, match="meridian_refinement"):
        section_mesh(meridian_refinement=(1, 5))
    with pytest.raises(ValueError, match="bead_half_width"):
        section_mesh(TyreSection(bead_half_width=0.2))


def test_revolve_has_no_seam_duplicate_and_theta_matches_layers():
    sm = section_mesh(meridian_refinement=(4, 2))
    a = revolve_angles(4.0, 12.0, 8.0)
    tm = revolve_section(sm, a)
    assert tm.n_points == sm.points.shape[0] * (a.size - 1)
    theta = np.degrees(np.arctan2(-tm.points[:, 0], -tm.points[:, 2]))
    expect = np.mod(tm.angles_deg[tm.layer] + 180.0, 360.0) - 180.0
    np.testing.assert_allclose(theta, expect, atol=1e-9, err_msg="theta = revolve angle")
    r = np.hypot(tm.points[:, 0], tm.points[:, 2])
    np.testing.assert_allclose(r, sm.points[tm.section_point, 1], rtol=1e-12)
    np.testing.assert_allclose(tm.points[:, 1], sm.points[tm.section_point, 0], atol=1e-15)
    # no two nodes coincide (a duplicated seam layer would)
    key = np.round(tm.points / 1e-7).astype(np.int64)
    assert np.unique(key, axis=0).shape[0] == tm.n_points


def _fd_check(umat, F, h=1e-6):
    P = umat.gradient([F, np.zeros(0)])[0]
    A = umat.hessian([F, np.zeros(0)])[0]
    A_fd = np.zeros_like(A)
    for k in range(3):
        for L in range(3):
            dF = np.zeros_like(F)
            dF[k, L] = h
            Pp = umat.gradient([F + dF, np.zeros(0)])[0]
            Pm = umat.gradient([F - dF, np.zeros(0)])[0]
            A_fd[:, :, k, L] = (Pp - Pm) / (2 * h)
    return P, A, A_fd


@pytest.mark.parametrize("kappa", [1.0, 0.05])
def test_fibre_material_derivatives_and_uniaxial_modulus(kappa):
    rng = np.random.default_rng(3)
    nqp, nc = 2, 6
    F = np.eye(3)[:, :, None, None] + 0.1 * rng.standard_normal((3, 3, nqp, nc))
    a = rng.standard_normal((3, nc))
    a /= np.linalg.norm(a, axis=0)
    umat = FibreNeoHooke(mu=1.0e6, fibre_modulus=5.0e8, directions=a, compression_ratio=kappa)
    i4 = np.einsum("iqc,iqc->qc", *(2 * [np.einsum("iJqc,Jc->iqc", F, a)]))
    assert np.any(i4 < 1) and np.any(i4 > 1), "test both stretched and shortened cords"
    P, A, A_fd = _fd_check(umat, F)
    np.testing.assert_allclose(
        A, A_fd, rtol=1e-5, atol=1e-6 * np.abs(A).max(), err_msg="hessian vs FD of gradient"
    )
    # energy gradient: P = dW/dF with W = Ef/8 (a.C.a - 1)^2 (fibre part alone, mu ~ 0)
    fib = FibreNeoHooke(mu=1e-12, fibre_modulus=2.0, directions=a)

    def W(Fm):
        f = np.einsum("iJqc,Jc->iqc", Fm, a)
        return 2.0 / 8.0 * (np.einsum("iqc,iqc->qc", f, f) - 1.0) ** 2

    Pf = fib.gradient([F, np.zeros(0)])[0]
    dF = np.zeros_like(F)
    dF[0, 1] = 1e-7
    np.testing.assert_allclose(
        (W(F + dF) - W(F - dF)) / 2e-7, Pf[0, 1], rtol=1e-5, err_msg="P = dW/dF (fibre)"
    )
    # small-strain stiffness along the cords is Ef (the rubber part is switched off)
    e = np.array([1.0, 0.0, 0.0])
    one = FibreNeoHooke(mu=1e-12, fibre_modulus=7.0, directions=e[:, None])
    A1 = one.hessian([np.eye(3)[:, :, None, None], np.zeros(0)])[0]
    np.testing.assert_allclose(A1[0, 0, 0, 0, 0, 0], 7.0, rtol=1e-9, err_msg="Ef along cords")
    np.testing.assert_allclose(A1[1, 1, 1, 1, 0, 0], 0.0, atol=1e-9, err_msg="none across")


def test_fibre_material_compression_and_bad_input():
    e = np.array([[1.0], [0.0], [0.0]])
    m = FibreNeoHooke(mu=1e-12, fibre_modulus=10.0, directions=e, compression_ratio=0.05)
    F = np.diag([0.99, 1.0, 1.0])[:, :, None, None]
    A = m.hessian([F, np.zeros(0)])[0][0, 0, 0, 0, 0, 0]
    P = m.gradient([F, np.zeros(0)])[0][0, 0, 0, 0]
    # shortened cords: 5 % of the stiffness, W = 0.05 Ef/8 (l^2 - 1)^2
    np.testing.assert_allclose(P, 0.05 * 10.0 / 2 * (0.99**2 - 1) * 0.99, rtol=1e-9)
    np.testing.assert_allclose(A, 0.05 * 10.0 / 2 * (3 * 0.99**2 - 1), rtol=1e-9)
    with pytest.raises(ValueError, match="directions"):
        FibreNeoHooke(mu=1e6, fibre_modulus=1e9)
    with pytest.raises(ValueError, match="compression_ratio"):
        FibreNeoHooke(mu=1e6, fibre_modulus=1e9, directions=e, compression_ratio=2.0)
