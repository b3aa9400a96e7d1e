"""The built-in FE tyre's own mesh and materials exported to CalculiX, inflated with NLGEOM,
modes from a perturbation ``*FREQUENCY`` step, imported back (issue 11 item 4).

A coarser revolve of the same section (5/10 deg) keeps the ccx run short; the comparison of
the full 0.8/4 deg mesh with the shipped FElupe frequencies is
``examples/calculix/compare_fe3d.py`` (its numbers are in docs/byo-tyre.md).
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

from contactsim.importers import (
    BasisImportWarning,
    check_basis,
    from_calculix,
    import_info,
    read_dat_eigenvalues,
)

CCX = shutil.which("ccx")
ROOT = Path(__file__).resolve().parents[1]
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        CCX is None, reason="CalculiX (ccx) is not installed: apt-get install calculix-ccx"
    ),
]


def _decks():
    spec = importlib.util.spec_from_file_location(
        "ccx_decks", ROOT / "examples" / "calculix" / "decks.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules["ccx_decks"] = mod
    spec.loader.exec_module(mod)
    return mod


def _run(deck: Path) -> str:
    p = subprocess.run(
        [CCX, "-i", deck.stem],
        cwd=deck.parent,
        capture_output=True,
        text=True,
        timeout=240,
        env={"OMP_NUM_THREADS": "2", "PATH": "/usr/bin:/bin"},
    )
    assert p.returncode == 0 and "*ERROR" not in p.stdout, p.stdout[-2000:]
    return p.stdout


def test_exported_fe_tyre_inflates_and_imports(tmp_path):
    pytest.importorskip("felupe", reason="the FE tyre's mesh needs contactsim[fe] (felupe)")
    decks = _decks()
    out = decks.fe3d_deck(
        tmp_path,
        "tyre",
        n_modes=12,
        matrices=True,
        contact_spacing_deg=5.0,
        spacing_deg=10.0,
        contact_half_angle_deg=10.0,
    )
    log = _run(out["modal"])
    # the NLGEOM inflation converged in its increments (ccx reached the perturbation step)
    assert "STEP            2" in log
    _run(out["matrices"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", BasisImportWarning)
        b = from_calculix(
            tmp_path / "tyre.frd",
            dat=tmp_path / "tyre.dat",
            mas=tmp_path / "tyre_mat.mas",
            units="m-kg-s",
            pressure_Pa=2.0e5,
        )
    tab = read_dat_eigenvalues(tmp_path / "tyre.dat")
    np.testing.assert_allclose(b.omega, tab["omega"], rtol=1e-6)
    assert b.normalisation_error() < 1e-10
    rec = import_info(b)
    assert rec["n_fixed_nodes"] == out["rim"].size
    np.testing.assert_allclose(rec["axis_file_frame"], [0, 1, 0], atol=1e-9)
    # the centre from circle fits, not the centroid pulled down by the finer contact zone
    np.testing.assert_allclose(rec["centre_file_units"], 0.0, atol=1e-6)
    # one line per section point (21 meridian stations x 4 through the thickness)
    assert len(b.lines()) == 84
    assert b.contact_nodes.size > 0
    assert np.all(np.hypot(b.nodes_ref[b.contact_nodes, 0], b.nodes_ref[b.contact_nodes, 2]) > 0.29)
    rep = check_basis(b)
    assert rep["lines"]["count"] == 84 and rep["unresolved_modes"] == []
    assert sum(rep["modes_per_order"].values()) == b.n_modes
    from contactsim.rolling import RollingTyre

    t = RollingTyre(b, 0.0, alpha=0.0, beta=0.0)
    np.testing.assert_allclose(t.eigenfrequencies()[: b.n_modes], b.frequencies_hz, rtol=1e-8)
