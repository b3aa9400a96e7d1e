"""ModalBasis schema, I/O and every validation error (issue 2 item 2)."""

import numpy as np
import pytest
import scipy.sparse as sp

from contactsim.basis import BasisError, ModalBasis

from _fixtures import spring_ring


@pytest.fixture(scope="module")
def basis():
    return spring_ring(24, n_modes=12, loaded=True)


def _kw(b, **over):
    kw = dict(
        nodes=b.nodes,
        omega=b.omega,
        modes=b.modes,
        mass=b.mass,
        section=b.section,
        nodes_ref=b.nodes_ref,
        static_force=b.static_force,
        contact_nodes=b.contact_nodes,
        contact_area=b.contact_area,
    )
    kw.update(over)
    return kw


@pytest.mark.parametrize("suffix", [".h5", ".npz"])
def test_roundtrip(basis, tmp_path, suffix):
    p = basis.save(tmp_path / f"b{suffix}")
    b2 = ModalBasis.load(p)
    for k in (
        "nodes",
        "omega",
        "modes",
        "mass",
        "section",
        "nodes_ref",
        "theta_ref",
        "static_force",
        "contact_nodes",
        "contact_area",
    ):
        np.testing.assert_array_equal(getattr(basis, k), getattr(b2, k), err_msg=k)
    assert b2.road_z == basis.road_z and b2.load_N == 2750.0 and b2.name == "spring-ring"
    assert b2.is_loaded and not b2.theta_ref_given


def test_sparse_mass_roundtrip(basis, tmp_path):
    M = sp.diags(np.repeat(basis.mass, 3)).tocsr()
    b = ModalBasis(**_kw(basis, mass=M))
    assert b.normalisation_error() < 1e-10
    for suffix in (".h5", ".npz"):
        b2 = ModalBasis.load(b.save(tmp_path / f"s{suffix}"))
        assert sp.issparse(b2.mass)
        assert abs(b2.mass - M).max() == 0


def test_lookup(basis):
    assert basis.nearest_node([0, 0, -0.3]) == basis.node_at_angle(0.0)
    assert basis.node(3).shape == (3,)
    k = basis.node_at_angle(np.radians(30))
    assert np.degrees(basis.theta_ref[k]) == pytest.approx(30, abs=7.5 + 1e-9)
    assert basis.nearest_node([0, 0, -0.3], among=basis.contact_nodes) in basis.contact_nodes
    lines = basis.lines()
    assert len(lines) == 1 and np.all(np.diff(basis.theta_ref[lines[0]]) > 0)
    with pytest.raises(BasisError, match="out of range"):
        basis.node(10_000)
    with pytest.raises(BasisError, match="direction must be"):
        ModalBasis.direction_index("r")


@pytest.mark.parametrize(
    "over,match",
    [
        (lambda b: {"nodes": b.nodes[:, :2]}, r"nodes must have shape \(n, 3\)"),
        (lambda b: {"modes": b.modes.reshape(-1, b.n_modes)}, "modes must have shape"),
        (lambda b: {"omega": b.omega[::-1]}, "omega must be ascending"),
        (lambda b: {"omega": np.r_[-1.0, b.omega[1:]]}, "is not positive"),
        (lambda b: {"omega": np.r_[np.nan, b.omega[1:]]}, "NaN/Inf"),
        (lambda b: {"modes": np.where(np.arange(b.n_modes) == 2, np.inf, b.modes)}, "NaN/Inf"),
        (lambda b: {"modes": b.modes * 1.01}, "not mass-normalised"),
        (lambda b: {"mass": b.mass[:-1]}, "lumped mass must have shape"),
        (lambda b: {"mass": -b.mass}, "negative"),
        (lambda b: {"section": b.section[:-1]}, "section must have shape"),
        (lambda b: {"static_force": np.zeros((3, 3))}, "static_force must have shape"),
        (
            lambda b: {
                "contact_nodes": np.r_[b.contact_nodes, b.contact_nodes[0]],
                "contact_area": None,
            },
            "duplicated node ids",
        ),
        (lambda b: {"contact_area": b.contact_area[:-1]}, "one area per contact node"),
        (lambda b: {"contact_nodes": None}, "contact_area given without contact_nodes"),
        (lambda b: {"nodes_ref": np.r_[b.nodes_ref[:1], b.nodes_ref[:-1]]}, "duplicated angles"),
    ],
)
def test_validation_errors(basis, over, match):
    with pytest.raises(BasisError, match=match):
        ModalBasis(**_kw(basis, **over(basis)))


def test_line_too_short_for_stencil(basis):
    with pytest.raises(BasisError, match="fewer than the 31-point stencil"):
        basis.validate(stencil=31)


def test_unreadable_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        ModalBasis.load(tmp_path / "nope.h5")
    bad = tmp_path / "bad.h5"
    bad.write_bytes(b"not hdf5")
    with pytest.raises(BasisError, match="cannot read basis file"):
        ModalBasis.load(bad)
    np.savez(tmp_path / "partial.npz", nodes=np.zeros((3, 3)))
    with pytest.raises(BasisError, match="has no 'omega'"):
        ModalBasis.load(tmp_path / "partial.npz")


@pytest.mark.parametrize("suffix", [".h5", ".npz"])
def test_truncated_empty_and_garbage_basis_files(basis, tmp_path, suffix):
    """Every unreadable file is one BasisError line naming the file (no h5py/numpy
    traceback, no numpy advice to allow pickles)."""
    whole = basis.save(tmp_path / f"whole{suffix}").read_bytes()
    cases = {
        "empty": b"",
        "garbage": bytes(range(256)) * 8,
        "half": whole[: len(whole) // 2],
        "tail cut": whole[:-40],
        "pickle": b"\x80\x04\x95" + b"\x00" * 64,
    }
    for what, data in cases.items():
        f = tmp_path / f"{what.replace(' ', '_')}{suffix}"
        f.write_bytes(data)
        with pytest.raises(BasisError) as exc:
            ModalBasis.load(f)
        msg = str(exc.value)
        assert str(f) in msg and "\n" not in msg and "allow_pickle" not in msg, (what, msg)


def test_rolling_model_load_of_bad_files(basis, tmp_path):
    from contactsim.rolling import RollingModel

    f = tmp_path / "m.h5"
    for data in (b"", b"junk" * 100):
        f.write_bytes(data)
        with pytest.raises(BasisError, match=r"cannot read rolling model .*m\.h5"):
            RollingModel.load(f)
    basis.save(f)
    with pytest.raises(BasisError, match=r"m\.h5 holds a ModalBasis, not a RollingModel"):
        RollingModel.load(f)
