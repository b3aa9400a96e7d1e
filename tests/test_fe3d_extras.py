"""The ``[fe]`` extra: FElupe and pypardiso are optional.

Without FElupe the package imports and the shipped reduced models load; a build raises one
``ImportError`` naming the extra. Without pypardiso the sparse solves fall back to SciPy's
SuperLU with a warning. Nothing is uninstalled: ``sys.modules[name] = None`` makes
``import name`` raise ImportError (in-process with monkeypatch, or in a subprocess).
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

from contactsim.tyres.fe3d import (
    FibreNeoHooke,
    MissingExtraError,
    SlowSolverWarning,
    build_fe3d,
    cached_build_fe3d,
    revolve_angles,
    revolve_section,
    section_mesh,
)

SRC = str(Path(__file__).resolve().parents[1] / "src")
HINT = "pip install 'contactsim[fe]'"


def _python(script: str, tmp_path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=SRC, CONTACTSIM_CACHE_DIR=str(tmp_path), MPLBACKEND="Agg")
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(script)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )


def test_build_without_felupe_names_the_extra(monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "felupe", None)
    monkeypatch.setenv("CONTACTSIM_CACHE_DIR", str(tmp_path))
    with pytest.raises(MissingExtraError, match=r"building an FE tyre needs FElupe") as exc:
        build_fe3d(progress=False)
    assert isinstance(exc.value, ImportError) and exc.value.name == "felupe"
    assert HINT in str(exc.value)
    with pytest.raises(ImportError, match=r"contactsim\[fe\]"):
        cached_build_fe3d(progress=False, n_modes=10)
    assert not list(tmp_path.iterdir()), "a failed build left cache files"
    # the lower-level entry points that need FElupe say the same
    sm = section_mesh(meridian_refinement=(4, 2))
    with pytest.raises(MissingExtraError, match=r"contactsim\[fe\]"):
        revolve_section(sm, revolve_angles(10.0, 30.0, 20.0))
    with pytest.raises(MissingExtraError, match=r"contactsim\[fe\]"):
        FibreNeoHooke(1e6)
    # bad input is still reported as such, before the missing extra
    with pytest.raises(ValueError, match="load_N"):
        build_fe3d(load_N=-1.0, progress=False)


def _spd(n=40, seed=3):
    rng = np.random.default_rng(seed)
    B = sp.random(n, n, density=0.1, random_state=rng, format="csr")
    return (B @ B.T + sp.identity(n) * 2.0).tocsr(), rng.standard_normal(n)


@pytest.mark.parametrize("pardiso", [True, False], ids=["pypardiso", "superlu"])
def test_sparse_solves_with_and_without_pypardiso(monkeypatch, pardiso):
    from contactsim.tyres.fe3d._linalg import factorize, spsolve

    if pardiso:
        pytest.importorskip("pypardiso")
    else:
        monkeypatch.setitem(sys.modules, "pypardiso", None)
    A, b = _spd()
    A.sort_indices()
    x_ref = np.linalg.solve(A.toarray(), b)
    if pardiso:
        x = spsolve(A, b)
        solve, free = factorize(A)
    else:
        with pytest.warns(SlowSolverWarning, match="pypardiso is not installed"):
            x = spsolve(A, b)
        with pytest.warns(SlowSolverWarning):
            solve, free = factorize(A)
    np.testing.assert_allclose(x, x_ref, rtol=1e-10, atol=1e-12, err_msg="spsolve")
    for rhs in (b, b[:, None], 2.0 * b):  # one factorisation, many right-hand sides
        np.testing.assert_allclose(
            solve(rhs), np.linalg.solve(A.toarray(), rhs.ravel()), rtol=1e-10, atol=1e-12
        )
    free()


def test_shipped_model_loads_without_felupe_or_pypardiso(tmp_path):
    """The main job's path: import the FE package and load the shipped reduced model with
    FElupe and pypardiso unavailable; a build then fails with the one clear message."""
    p = _python(
        """
        import sys
        sys.modules["felupe"] = None
        sys.modules["pypardiso"] = None
        import contactsim.tyres.fe3d as fe3d
        from contactsim import resolve_model
        model = resolve_model("builtin:fe3d")
        assert model.n_modes == 600 and model.is_loaded, model
        print("loaded", round(float(model.static_force[:, 2].sum()), 1))
        try:
            fe3d.build_fe3d(progress=False)
        except ImportError as exc:
            print("error", exc)
        """,
        tmp_path,
    )
    assert p.returncode == 0, p.stderr
    lines = p.stdout.splitlines()
    assert lines[0] == "loaded 2750.0", p.stdout
    assert lines[1].startswith("error building an FE tyre needs FElupe") and HINT in lines[1]


def test_import_and_load_do_not_import_the_fe_stack(tmp_path):
    """With FElupe installed, importing the package, loading the shipped model and asking
    for a cache key import neither FElupe nor pypardiso (nor MKL through it)."""
    p = _python(
        """
        import sys
        import contactsim.tyres.fe3d as fe3d
        from contactsim.tyres.fe3d._cache import cache_key
        from contactsim import resolve_model
        resolve_model("builtin:fe3d")
        cache_key("fe3d", {"load_N": 2750.0})
        heavy = sorted(
            m for m in sys.modules if m.split(".")[0] in ("felupe", "pypardiso", "mkl")
        )
        print(heavy)
        """,
        tmp_path,
    )
    assert p.returncode == 0, p.stderr
    assert p.stdout.strip() == "[]", p.stdout
