"""The FE tyre pipeline on a coarse mesh: static equilibrium, contact, mass, modes, and the
basis going through the core's Green's functions.

Coarse mesh (4 deg / 12 deg, 6 + 2x3 meridian elements, ~4k DOF) so the module runs in
seconds; the physics numbers of the default mesh are in benchmarks/validate_fe3d.py.
"""

import json

import numpy as np
import pytest

from contactsim.tyres.fe3d import (
    REGIONS,
    TyreMaterials,
    build_fe3d,
    patch_size,
    section_mesh,
)

COARSE = dict(
    contact_spacing_deg=4.0,
    spacing_deg=12.0,
    contact_half_angle_deg=16.0,
    meridian_refinement=(6, 3),
    n_modes=24,
    progress=False,
    return_info=True,
)


@pytest.fixture(scope="module")
def checkpoint(tmp_path_factory):
    return tmp_path_factory.mktemp("fe3d") / "static.npz"


@pytest.fixture(scope="module")
def loaded(checkpoint):
    return build_fe3d(load_N=2750.0, checkpoint=checkpoint, **COARSE)


@pytest.fixture(scope="module")
def unloaded():
    return build_fe3d(load_N=0.0, **COARSE)


def test_static_contact_force_equals_load(loaded):
    basis, info = loaded
    fz = basis.static_force[:, 2]
    np.testing.assert_allclose(fz.sum(), 2750.0, rtol=2e-5, err_msg="sum of contact forces")
    # the reported deflection is the road's travel beyond the first touch of the inflated tyre
    z_touch = basis.nodes_ref[basis.contact_nodes, 2].min()
    np.testing.assert_allclose(
        info["deflection_mm"] * 1e-3, basis.road_z - z_touch, rtol=1e-9, err_msg="deflection"
    )
    assert np.all(fz >= -1e-9 * 2750), "the road can only push"
    off = np.setdiff1d(np.arange(basis.n_nodes), basis.contact_nodes)
    assert np.all(basis.static_force[off] == 0.0), "force off the potential contact zone"
    assert np.all(basis.static_force[:, :2] == 0.0), "a frictionless road gives no tangential force"
    # the loaded nodes sit on the road plane (the penalty's penetration is removed)
    act = basis.contact_nodes[fz[basis.contact_nodes] > 0]
    assert act.size >= 6
    np.testing.assert_allclose(
        basis.nodes[act, 2], basis.road_z, rtol=0, atol=1e-9, err_msg="contact nodes on the road"
    )
    assert np.all(basis.nodes[:, 2] >= basis.road_z - 5e-5), "no node below the road"


def test_vertical_stiffness_and_patch_plausible(loaded):
    basis, info = loaded
    k = info["vertical_stiffness_N_per_mm"]
    assert 100.0 < k < 300.0, f"vertical stiffness {k:.1f} N/mm outside the passenger-car range"
    # an inflated tyre stiffens progressively: the tangent at the load (last two points of
    # the load curve) is above the secant F/d, but not by much (1.13 on this mesh)
    kt = info["vertical_stiffness_tangent_N_per_mm"]
    assert 1.0 < kt / k < 1.5, f"tangent {kt:.1f} vs secant {k:.1f} N/mm"
    length, width = patch_size(basis)
    assert 0.06 < length < 0.16, f"patch length {length * 1e3:.1f} mm"
    assert 0.06 < width < 0.14, f"patch width {width * 1e3:.1f} mm"
    # the patch is shorter than the chord a rigid circle would cut at this deflection
    # (the tread flattens and the sidewalls bulge): 0.61 of it on this mesh
    radius = -basis.nodes_ref[basis.contact_nodes, 2].min()
    chord = 2.0 * np.sqrt(2.0 * radius * info["deflection_mm"] * 1e-3)
    assert 0.4 < length / chord < 1.0, f"patch {length * 1e3:.1f} mm, chord {chord * 1e3:.1f} mm"


def test_mass_matches_pappus_volume(unloaded):
    """Total mass from the consistent mass matrix vs rho 2 pi int r dA of the section."""
    basis, info = unloaded
    sm = section_mesh(meridian_refinement=COARSE["meridian_refinement"])
    mats = TyreMaterials()
    expect = 0.0
    for c, reg in zip(sm.cells, sm.region, strict=True):
        y, r = sm.points[c, 0], sm.points[c, 1]
        a = 0.5 * np.sum(y * np.roll(r, -1) - np.roll(y, -1) * r)
        rc = np.sum((r + np.roll(r, -1)) * (y * np.roll(r, -1) - np.roll(y, -1) * r)) / (6 * a)
        expect += mats[REGIONS[reg]].density * 2 * np.pi * rc * abs(a)
    # the revolved polygon of 12 deg chords holds sin(h)/h less volume: < 1 %
    np.testing.assert_allclose(
        info["tyre_mass_kg"], expect, rtol=1e-2, err_msg="FE mass vs Pappus on the section"
    )
    assert 6.0 < info["tyre_mass_kg"] < 9.5


def test_unloaded_modes_come_in_axisymmetric_pairs(unloaded):
    basis, _ = unloaded
    f = basis.frequencies_hz
    assert np.all(np.diff(f) >= 0) and f[0] > 10.0
    # every mode with n >= 1 has a twin: the nearest other frequency within 0.2 %
    from contactsim.tyres.fe3d import mode_table

    table = mode_table(basis)
    for j, row in enumerate(table[:16]):
        if row["n"] >= 1 and row["share"] > 0.8:
            others = np.delete(f, j)
            rel = np.min(np.abs(others - f[j])) / f[j]
            assert rel < 2e-3, f"mode {j} ({f[j]:.2f} Hz, n={row['n']}) has no twin ({rel:.2e})"


def test_loaded_softer_than_unloaded(loaded, unloaded):
    fl = loaded[0].frequencies_hz[:20]
    fu = unloaded[0].frequencies_hz[:20]
    assert np.median(fl / fu) < 1.0, "loading must lower the eigenfrequencies (paper Fig. 3)"
    assert np.all(np.abs(fl / fu - 1.0) < 0.25), "loaded and unloaded spectra differ too much"
    # the loaded tyre's rolling radius lies between the road height and the free radius
    bl, bu = loaded[0], unloaded[0]
    assert -bl.road_z < bl.rolling_radius_m < bu.rolling_radius_m
    assert bu.static_force is None and bu.road_z is None


def test_basis_schema_and_paper_nodes(loaded):
    basis, info = loaded
    basis.validate(stencil=7)
    assert basis.is_loaded and basis.n_modes == 24
    assert basis.contact_area.shape == basis.contact_nodes.shape
    pn = basis.paper_nodes
    # tributary area of the patch centre node: its four quarter faces lie flat on the road,
    # so it is (half the distance to the neighbours along x) x (along y)
    c = pn[1]
    k = int(np.flatnonzero(basis.contact_nodes == c)[0])
    line = basis.lines()[list(np.unique(basis.section)).index(basis.section[c])]
    j = int(np.flatnonzero(line == c)[0])
    dx = 0.5 * abs(basis.nodes[line[j + 1], 0] - basis.nodes[line[j - 1], 0])
    same = np.flatnonzero(np.abs(basis.theta_ref - basis.theta_ref[c]) < 1e-9)
    same = same[np.isin(same, basis.contact_nodes)]
    ys = np.sort(basis.nodes[same, 1])
    i = int(np.argmin(np.abs(ys - basis.nodes[c, 1])))
    dy = 0.5 * (ys[i + 1] - ys[i - 1])
    np.testing.assert_allclose(
        basis.contact_area[k], dx * dy, rtol=2e-2, err_msg="tributary area at the centre, m^2"
    )
    assert set(pn) == {1, 2, 3, 4}
    ref = basis.nodes_ref
    th = np.degrees(basis.theta_ref)
    assert abs(th[pn[1]]) < 1e-9 and abs(ref[pn[1], 1]) < 1e-9
    assert abs(ref[pn[2], 1] - 0.038) < 0.012, "node 2 near 38 mm axial offset"
    assert th[pn[3]] < 0 < th[pn[4]], "node 3 leads (theta < 0), node 4 trails"
    assert all(int(v) in set(basis.contact_nodes) for v in pn.values())


def test_goes_through_the_core_greens_functions(loaded):
    from contactsim.rolling import RollingModel, RollingTyre

    basis, _ = loaded
    model = RollingModel.from_basis(basis, nodes="contact")
    tyre = RollingTyre(model, spin=0.0)
    c = basis.paper_nodes[1]
    dof = [(c, "z")]
    g = tyre.green(dof, dof)
    t = np.array([0.0, 1e-3])
    out = g(t)
    assert out.shape == (2, 1, 1) and np.all(np.isfinite(out))
    np.testing.assert_allclose(out[0, 0, 0], 0.0, atol=1e-12, err_msg="g(0) = 0")
    # static compliance = modal sum of phi^2 / omega^2 at zero speed
    phi = basis.modes[c, 2]
    stat = tyre.static_compliance(dof, dof)[0, 0]
    np.testing.assert_allclose(
        stat, np.sum(phi**2 / basis.omega**2), rtol=1e-8, err_msg="static compliance, m/N"
    )


def test_static_checkpoint_restores_the_same_tyre(checkpoint, loaded):
    """A build from the saved static state gives the eigenpairs of the full build."""
    assert checkpoint.exists()
    again, info = build_fe3d(load_N=2750.0, checkpoint=checkpoint, **dict(COARSE, n_modes=8))
    assert "restored_from_checkpoint" in info["stage_seconds"]
    np.testing.assert_allclose(
        again.frequencies_hz,
        loaded[0].frequencies_hz[:8],
        rtol=1e-7,
        err_msg="eigenvalues from the restored static state",
    )
    np.testing.assert_array_equal(again.static_force, loaded[0].static_force)
    np.testing.assert_array_equal(again.nodes, loaded[0].nodes)


def test_static_checkpoint_rejects_other_parameters(checkpoint, loaded, tmp_path):
    """A checkpoint of another load (same mesh, same node count) or a damaged file is not
    restored."""
    from contactsim.tyres.fe3d._checkpoint import restore_static
    from contactsim.tyres.fe3d._keys import static_signature

    sm = section_mesh(meridian_refinement=COARSE["meridian_refinement"])
    with np.load(checkpoint) as z:
        sig = str(z["params"])
    stored = json.loads(sig)
    assert stored["load_N"] == 2750.0 and stored["meridian_refinement"] == [6, 3]
    other = static_signature(dict(stored, load_N=3000.0))
    assert other != sig
    assert restore_static(checkpoint, sm, TyreMaterials(), 2e5, other) is None
    partial = tmp_path / "partial.npz"
    np.savez(partial, n_points=np.int64(1))
    assert restore_static(partial, sm, TyreMaterials(), 2e5, sig) is None
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"PK\x03\x04 not a zip archive")
    assert restore_static(broken, sm, TyreMaterials(), 2e5, sig) is None


def test_cache_key_normalises_numbers():
    from contactsim.tyres.fe3d._cache import cache_key

    assert cache_key("fe3d", {"load_N": 2750}) == cache_key("fe3d", {"load_N": 2750.0})
    assert cache_key("fe3d", {"n": True}) != cache_key("fe3d", {"n": 1})
    cache_key("fe3d", {"load_N": float("nan"), "p": float("inf")})  # no crash


def test_bad_input_messages():
    with pytest.raises(ValueError, match="load_N"):
        build_fe3d(load_N=-1.0, progress=False)
    with pytest.raises(ValueError, match="pressure_Pa"):
        build_fe3d(pressure_Pa=float("inf"), progress=False)
    with pytest.raises(ValueError, match="n_modes"):
        build_fe3d(n_modes=0, progress=False)
