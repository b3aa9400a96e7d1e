"""CalculiX as a real third-party solver: decks written here, run by ``ccx``, imported, and
compared with ccx's own ``.dat`` tables and ``.frd`` shapes (issue 11 item 4).

Skipped, with the reason, where ``ccx`` is not installed (``apt-get install calculix-ccx``).
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from contactsim.basis import BasisError
from contactsim.importers import (
    BasisImportWarning,
    from_calculix,
    from_matrices,
    import_info,
    node_ids,
    read_dat_eigenvalues,
    read_frd,
    read_inp_nodes,
    read_matrix_storage,
)

CCX = shutil.which("ccx")
needs_ccx = pytest.mark.skipif(
    CCX is None, reason="CalculiX (ccx) is not installed: apt-get install calculix-ccx"
)
ROOT = Path(__file__).resolve().parents[1]


def _decks():
    spec = importlib.util.spec_from_file_location(
        "ccx_decks", ROOT / "examples" / "calculix" / "decks.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules["ccx_decks"] = mod
    spec.loader.exec_module(mod)
    return mod


def run_ccx(deck: Path, timeout: float = 60.0) -> None:
    """Run ``ccx -i deck`` in its directory; fail with ccx's last lines on an error."""
    p = subprocess.run(
        [CCX, "-i", deck.stem],
        cwd=deck.parent,
        capture_output=True,
        text=True,
        timeout=timeout,
        env={"OMP_NUM_THREADS": "1", "PATH": "/usr/bin:/bin"},
    )
    if p.returncode != 0 or "*ERROR" in p.stdout:
        tail = "\n".join(p.stdout.splitlines()[-15:])
        raise AssertionError(f"ccx failed on {deck.name} (rc {p.returncode}):\n{tail}")


@pytest.fixture(scope="module")
def annulus(tmp_path_factory):
    if CCX is None:
        pytest.skip("CalculiX (ccx) is not installed: apt-get install calculix-ccx")
    d = tmp_path_factory.mktemp("ccx_annulus")
    decks = _decks()
    out = decks.annulus_decks(d, "annulus", n_modes=20)
    run_ccx(out["modal"])
    run_ccx(out["matrices"])
    return d, out


def _import(d: Path, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BasisImportWarning)
        return from_calculix(
            d / "annulus.frd", dat=d / "annulus.dat", mas=d / "annulus_mat.mas", **kw
        )


@needs_ccx
def test_frequencies_equal_the_dat_table(annulus):
    d, _ = annulus
    b = _import(d, units="m-kg-s")
    tab = read_dat_eigenvalues(d / "annulus.dat")
    assert b.n_modes == 20
    np.testing.assert_allclose(b.omega, tab["omega"], rtol=1e-6)
    # an annulus has degenerate pairs (n >= 1): the table shows them, so does the import
    assert np.sum(np.isclose(b.omega[1:], b.omega[:-1], rtol=1e-6)) >= 4


@needs_ccx
def test_shapes_equal_the_frd_to_its_digits(annulus):
    d, _ = annulus
    b = _import(d, units="m-kg-s")
    f = read_frd(d / "annulus.frd")
    modal = f.modal()
    assert np.array_equal(node_ids(b), np.sort(f.ids))
    rec = import_info(b)
    R = np.array(rec["rotation"])
    assert np.allclose(R, np.eye(3), atol=1e-9)  # the deck is in contactsim's frame already
    for k, blk in enumerate(modal):
        ref = np.zeros((f.ids.size, 3))
        ref[np.searchsorted(f.ids, blk.ids)] = blk.values[:, :3]
        scale = np.abs(ref).max()
        # 6 significant digits (E12.5) in the frd; the Loewdin repair moves them by ~1e-6
        assert np.max(np.abs(b.modes[:, :, k] - ref)) <= 1e-5 * scale, k


@needs_ccx
def test_mass_normalisation_checked_and_repaired(annulus):
    d, _ = annulus
    b = _import(d, units="m-kg-s")
    norm = import_info(b)["normalisation"]
    # as read, 1.0000 to the frd's digits; repaired to round-off
    assert 1e-9 < norm["raw_error"] < 1e-5
    assert norm["error"] < 1e-10
    assert b.normalisation_error() < 1e-10


@needs_ccx
def test_rolling_at_rest_gives_the_fe_frequencies(annulus):
    from contactsim.rolling import RollingTyre

    d, _ = annulus
    b = _import(d, units="m-kg-s")
    t = RollingTyre(b, 0.0, alpha=0.0, beta=0.0)
    np.testing.assert_allclose(t.eigenfrequencies()[: b.n_modes], b.frequencies_hz, rtol=1e-8)


@needs_ccx
def test_rim_axis_lines_and_tread_found(annulus):
    d, out = annulus
    b = _import(d, units="m-kg-s")
    rec = import_info(b)
    m = out["mesh"]
    assert rec["axis"] == "detected from the fixed rim nodes"
    np.testing.assert_allclose(rec["axis_file_frame"], [0, 1, 0], atol=1e-9)
    np.testing.assert_allclose(rec["centre_file_units"], 0.0, atol=1e-9)
    assert rec["n_fixed_nodes"] == m["rim"].size
    # 4 radii x 3 lateral positions = 12 circumferential lines of 48 nodes
    assert len(b.lines()) == 12 and all(ln.size == 48 for ln in b.lines())
    # tread: the outer surface within 15 deg of the bottom (3 lines x 5 angles)
    assert set(b.contact_nodes) <= set(m["tread"])
    assert b.contact_nodes.size == 15
    width, arc = 0.10, 0.30 * np.radians(7.5)
    # the frd keeps 6 digits of the coordinates
    np.testing.assert_allclose(b.contact_area.sum(), 5 * arc * width, rtol=1e-5)


@needs_ccx
def test_matrices_solved_here_agree_with_ccx(annulus):
    d, _ = annulus
    ms = read_matrix_storage(d / "annulus_mat.dof", d / "annulus_mat.sti", d / "annulus_mat.mas")
    ids, xyz = read_inp_nodes(d / "annulus.inp")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BasisImportWarning)
        b = from_matrices(xyz, ms["K"], ms["M"], ms["dofs"], 20, node_ids=ids)
    tab = read_dat_eigenvalues(d / "annulus.dat")
    np.testing.assert_allclose(b.omega, tab["omega"], rtol=1e-6)
    assert b.normalisation_error() < 1e-10


@needs_ccx
def test_units_and_axes_mapped(annulus, tmp_path):
    d, out = annulus
    b0 = _import(d, units="m-kg-s")
    # the same deck read as mm-t-s: lengths x 1e-3, masses x 1e3, same frequencies
    with pytest.warns(BasisImportWarning, match="outer radius"):
        b1 = from_calculix(
            d / "annulus.frd", dat=d / "annulus.dat", mas=d / "annulus_mat.mas", units="mm-t-s"
        )
    np.testing.assert_allclose(b1.nodes, 1e-3 * b0.nodes, atol=1e-15)
    np.testing.assert_allclose(b1.omega, b0.omega, rtol=1e-12)
    np.testing.assert_allclose(b1.modes, b0.modes / np.sqrt(1e3), rtol=1e-9, atol=1e-12)
    # rotated deck: the axle along file z, the road along file -y (x_f = -x, y_f = z, z_f = y)
    src = out["modal"].read_text()
    ids, xyz = read_inp_nodes(out["modal"])
    rot = np.column_stack([-xyz[:, 0], xyz[:, 2], xyz[:, 1]])
    head, rest = src.split("*ELEMENT", 1)
    node_txt = "\n".join(
        f"{i}, {x:.12e}, {y:.12e}, {z:.12e}" for i, (x, y, z) in zip(ids, rot, strict=True)
    )
    lines = head.splitlines()
    body = "\n".join(lines[:2]) + "\n" + node_txt + "\n*ELEMENT" + rest
    (tmp_path / "rot.inp").write_text(body)
    mat = out["matrices"].read_text().split("*ELEMENT", 1)[1]
    (tmp_path / "rot_mat.inp").write_text(
        "\n".join(lines[:2]) + "\n" + node_txt + "\n*ELEMENT" + mat
    )
    run_ccx(tmp_path / "rot.inp")
    run_ccx(tmp_path / "rot_mat.inp")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BasisImportWarning)
        b2 = from_calculix(tmp_path / "rot.frd", mas=tmp_path / "rot_mat.mas", units="m-kg-s")
    rec = import_info(b2)
    np.testing.assert_allclose(rec["axis_file_frame"], [0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(b2.nodes_ref, b0.nodes_ref, atol=2e-6)  # frd: 6 digits
    np.testing.assert_allclose(b2.omega, b0.omega, rtol=1e-5)


@needs_ccx
def test_loaded_state_from_the_static_step(tmp_path):
    decks = _decks()
    out = decks.annulus_decks(tmp_path, "loaded", n_modes=10, road_indent=0.004)
    run_ccx(out["modal"])
    run_ccx(out["matrices"])
    f = read_frd(tmp_path / "loaded.frd")
    rf = f.static("FORC")[-1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BasisImportWarning)
        b = from_calculix(
            tmp_path / "loaded.frd",
            dat=tmp_path / "loaded.dat",
            mas=tmp_path / "loaded_mat.mas",
            units="m-kg-s",
            loaded=True,
        )
    m = out["mesh"]
    tread = m["tread"]
    road = tread[np.abs(np.angle(np.exp(1j * m["theta"][tread]))) < 1e-9]
    assert b.is_loaded
    on = np.flatnonzero(b.static_force[:, 2] != 0)
    assert set(on) == set(road)  # the road's nodes only: no rim reactions, no round-off
    total = rf.values[np.isin(rf.ids, road + 1), 2].sum()
    assert total > 0
    np.testing.assert_allclose(b.load_N, total, rtol=1e-9)
    np.testing.assert_allclose(b.nodes[road, 2], m["xyz"][road, 2] + 0.004, atol=2e-6)
    np.testing.assert_allclose(b.road_z, -0.30 + 0.004, atol=2e-6)
    np.testing.assert_allclose(b.nodes_ref, m["xyz"], atol=2e-6)


@needs_ccx
def test_refusals_are_one_clear_line(annulus, tmp_path):
    d, out = annulus
    with pytest.raises(BasisError, match="no mass matrix.*MATRIXSTORAGE"):
        from_calculix(d / "annulus.frd")
    # a .dat of another run
    other = tmp_path / "other.dat"
    txt = (d / "annulus.dat").read_text().replace("0.5345900E+03", "0.5445900E+03", 1)
    other.write_text(txt)
    if txt != (d / "annulus.dat").read_text():
        with pytest.raises(BasisError, match="disagree"):
            from_calculix(d / "annulus.frd", dat=other, mas=d / "annulus_mat.mas")
    # C3D8I: ccx adds internal nodes that carry mass but have no results in the frd
    for name in ("modal", "matrices"):
        p = tmp_path / out[name].name.replace("annulus", "inc")
        p.write_text(out[name].read_text().replace("TYPE=C3D8,", "TYPE=C3D8I,"))
        run_ccx(p)
    with pytest.raises(BasisError, match="internal nodes"):
        from_calculix(tmp_path / "inc.frd", mas=tmp_path / "inc_mat.mas")
    # a truncated frd
    cut = tmp_path / "cut.frd"
    cut.write_text("\n".join((d / "annulus.frd").read_text().splitlines()[:300]))
    with pytest.raises(BasisError, match="cut.frd"):
        from_calculix(cut, mas=d / "annulus_mat.mas")
