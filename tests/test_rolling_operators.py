"""FD weights, M-ALE operators, RollingModel I/O (issue 2 items 4, 8)."""

import numpy as np
import pytest

from contactsim.basis import ModalBasis
from contactsim.numerics import fornberg_weights, periodic_derivative_matrices
from contactsim.rolling import RollingModel, RollingTyre, rolling_operators

from _fixtures import spring_ring


def _grid(p, seed=3):
    """Non-uniform periodic grid: a fixed smooth stretching (mimics 0.8/4 deg refinement)."""
    u = np.linspace(-np.pi, np.pi, p, endpoint=False)
    return u - 0.35 * np.sin(u)  # denser near 0


def test_fornberg_reproduces_polynomials():
    x = np.array([-0.3, -0.1, 0.0, 0.05, 0.2, 0.4, 0.7])
    w = fornberg_weights(0.02, x, 2)
    for k in range(7):
        f = x**k
        d1 = k * 0.02 ** (k - 1) if k >= 1 else 0.0
        d2 = k * (k - 1) * 0.02 ** (k - 2) if k >= 2 else 0.0
        assert w[1] @ f == pytest.approx(d1, abs=1e-10)
        assert w[2] @ f == pytest.approx(d2, abs=1e-8)


@pytest.mark.parametrize("stencil,o1,o2", [(7, 6, 5), (5, 4, 3)])
def test_convergence_order_nonuniform(stencil, o1, o2):
    ps = [64, 128, 256]
    e1, e2, hs = [], [], []
    for p in ps:
        th = _grid(p)
        D1, D2 = periodic_derivative_matrices(th, stencil)
        f = np.sin(3 * th) + 0.5 * np.cos(5 * th + 0.3)
        d1 = 3 * np.cos(3 * th) - 2.5 * np.sin(5 * th + 0.3)
        d2 = -9 * np.sin(3 * th) - 12.5 * np.cos(5 * th + 0.3)
        e1.append(np.abs(D1 @ f - d1).max())
        e2.append(np.abs(D2 @ f - d2).max())
        hs.append(np.diff(np.r_[th, th[0] + 2 * np.pi]).max())
    s1 = np.polyfit(np.log(hs), np.log(e1), 1)[0]
    s2 = np.polyfit(np.log(hs), np.log(e2), 1)[0]
    assert s1 > o1 - 0.4, f"d/dtheta order {s1:.2f}, expected {o1}"
    assert s2 > o2 - 0.4, f"d2/dtheta2 order {s2:.2f}, expected {o2}"


def _smooth_basis(p, n_fields=10):
    """Mass-normalised smooth fields on a non-uniform closed line (radius 0.3 m)."""
    th = _grid(p)
    pos = np.c_[-0.3 * np.sin(th), np.zeros(p), -0.3 * np.cos(th)]
    gaps = np.diff(np.r_[th, th[0] + 2 * np.pi])
    m = 0.5 * (gaps + np.roll(gaps, 1)) * 1.5
    fields = []
    for k in range(n_fields):
        n = k // 2 + 1
        f = np.zeros((p, 3))
        ph = 0.0 if k % 2 == 0 else np.pi / 2
        f[:, 0] = np.cos(n * th + ph)
        f[:, 2] = np.sin((n + 1) * th - ph) * 0.7
        f[:, 1] = 0.2 * np.cos(n * th)
        fields.append(f.ravel())
    F = np.array(fields).T
    Mh = np.sqrt(np.repeat(m, 3))
    Q, _ = np.linalg.qr(Mh[:, None] * F)
    modes = (Q / Mh[:, None]).reshape(p, 3, n_fields)
    return ModalBasis(
        nodes=pos,
        omega=np.arange(1, n_fields + 1) * 100.0,
        modes=modes,
        mass=m,
        section=np.zeros(p, int),
    )


def test_cartesian_and_cylindrical_routes_agree():
    diffs = []
    for p in (90, 180):
        b = _smooth_basis(p)
        a = rolling_operators(b, route="cartesian", skew_symmetrize=False)
        c = rolling_operators(b, route="cylindrical", skew_symmetrize=False)
        dG = np.abs(a["G1"] - c["G1"]).max() / np.abs(a["G1"]).max()
        dS = np.abs(a["S2"] - c["S2"]).max() / np.abs(a["S2"]).max()
        diffs.append(max(dG, dS))
    assert diffs[1] < 1e-5, f"routes differ by {diffs[1]:.2e} on the fine grid"
    assert diffs[0] / diffs[1] > 2**5, "route difference must vanish with the FD truncation"
    # and the Green's functions agree through the whole pipeline
    b = spring_ring(60, n_modes=30, theta=_grid(60))
    ma = RollingModel.from_basis(b, route="cartesian")
    mc = RollingModel.from_basis(b, route="cylindrical")
    dofs = [(0, "z"), (30, "x")]
    t = np.linspace(0, 0.02, 41)
    ga = RollingTyre(ma, spin=80.0).green(dofs, dofs)(t)
    gc = RollingTyre(mc, spin=80.0).green(dofs, dofs)(t)
    assert np.abs(ga - gc).max() < 2e-2 * np.abs(ga).max()


def test_operator_structure_and_diagnostics():
    b = spring_ring(48, n_modes=30, theta=_grid(48))
    raw = rolling_operators(b, skew_symmetrize=False)
    proj = rolling_operators(b)
    d = raw["diagnostics"]
    assert 0 < d["sym_G1_rel"] < 0.5 and 0 <= d["skew_S2_rel"] < 0.5
    np.testing.assert_allclose(proj["G1"], -proj["G1"].T, atol=1e-14)
    np.testing.assert_allclose(proj["S2"], proj["S2"].T, atol=1e-12)
    np.testing.assert_allclose(
        proj["E"],
        -proj["E"].T,
        atol=1e-12,
        err_msg="E = Phi^T M [e_y x] Phi must be skew for lumped mass",
    )
    assert d["n_resolved_modes"] <= 30
    assert not d["theta_ref_given"]


def test_rolling_model_roundtrip(tmp_path):
    b = spring_ring(40, n_modes=20, loaded=True)
    m = RollingModel.from_basis(b, nodes=[5, 7, 7, 1])
    assert list(m.node_ids[: b.contact_nodes.size]) == list(b.contact_nodes)
    assert m.node_ids.size == np.unique(m.node_ids).size
    m.save(tmp_path / "m.h5")
    m2 = RollingModel.load(tmp_path / "m.h5")
    for k in ("omega", "G1", "S2", "E", "phi", "node_ids", "static_force", "contact_area"):
        np.testing.assert_array_equal(getattr(m, k), getattr(m2, k), err_msg=k)
    assert m2.road_z == m.road_z and m2.load_N == 2750.0
    assert m2.diagnostics["stencil"] == 7
    t = np.linspace(0, 0.01, 5)
    dofs = [(int(m.contact_nodes[0]), "z")]
    np.testing.assert_array_equal(
        RollingTyre(m, spin=30.0).green(dofs, dofs)(t),
        RollingTyre(m2, spin=30.0).green(dofs, dofs)(t),
    )
    with pytest.raises(ValueError, match="not kept in this rolling model"):
        m.row(int(np.setdiff1d(np.arange(40), m.node_ids)[0]))
    with pytest.raises(ValueError, match="not a RollingModel"):
        b.save(tmp_path / "b.h5")
        RollingModel.load(tmp_path / "b.h5")


def test_loaded_rolling_radius_from_static_line():
    b = spring_ring(72, n_modes=10, loaded=True)
    b.rolling_radius_m = None
    m = RollingModel.from_basis(b)
    # the flattened bottom line is straight: |dx/dTheta| at Theta = 0 is 0.98 R by construction
    # of the spring ring's flattening (z clipped, x kept): dx/dTheta = R cos(0) = R
    assert m.rolling_radius == pytest.approx(0.3, rel=2e-3)
