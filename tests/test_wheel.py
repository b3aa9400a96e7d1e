"""The built wheel works on its own: installed into a fresh venv and run from outside the
repository, it imports its own copy and finds its package data (curated roads, FE tyre)."""

import json
import os
import shutil
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

from contactsim.contact import grid_auto_dt
from contactsim.roads import CURATED, DEFAULT_ROAD, map_of

REPO = Path(__file__).resolve().parents[1]


def _run(cmd, cwd, env, timeout=240):
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert p.returncode == 0, f"{cmd} failed:\n{p.stdout[-2000:]}\n{p.stderr[-4000:]}"
    return p


@pytest.mark.slow
def test_wheel_installs_and_runs_outside_the_repo(tmp_path):
    # build from a clean copy of what the wheel is made of, so no build/ or egg-info is
    # left in the checkout and no stale build/lib file can slip into the wheel
    src = tmp_path / "src_tree"
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, src / name)
    shutil.copytree(
        REPO / "src",
        src / "src",
        ignore=shutil.ignore_patterns("__pycache__", "*.egg-info", "*.pyc", ".numba_cache"),
    )
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "VIRTUAL_ENV"))}
    env.update(PYTHONPATH="", PYTHONNOUSERSITE="1", MPLBACKEND="Agg", PIP_NO_INPUT="1")
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba_cache")
    dist = tmp_path / "dist"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(dist), str(src)],
         cwd=tmp_path, env=env)  # fmt: skip
    (whl,) = dist.glob("contactsim-*.whl")
    names = set(zipfile.ZipFile(whl).namelist())
    for name in CURATED:
        assert f"contactsim/data/roads/{name}.npz" in names, name
        assert f"contactsim/data/roads/{name}.json" in names, name
    assert "contactsim/data/roads/captif-chipseal.LICENSE" in names, "the data's licence ships"
    assert "contactsim/py.typed" in names, "the package says it is typed (PEP 561)"
    assert "contactsim/data/tread/standard-tread-20c.json" in names, "tread='viscoelastic' data"
    assert "contactsim/data/fe3d_2750N.h5" in names

    venv = tmp_path / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)], cwd=tmp_path, env=env)
    py = venv / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps", "-q",
          str(whl)], cwd=tmp_path, env=env)  # fmt: skip
    venv_site = Path(
        _run([str(py), "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
             cwd=tmp_path, env=env).stdout.strip()
    )  # fmt: skip
    # the dependencies (numpy, numba, h5py, ...) of the running interpreter, as plain path
    # lines: a path line does not run the .pth files (the editable install's) found there
    parents = [*site.getsitepackages(), sysconfig.get_path("purelib")]
    (venv_site / "_test_deps.pth").write_text("".join(f"{p}\n" for p in dict.fromkeys(parents)))

    work = tmp_path / "elsewhere"  # outside the repository, no roads/ folder
    work.mkdir()
    p = _run([str(py), "-c", "import contactsim; print(contactsim.__file__)"], work, env)
    where = Path(p.stdout.strip()).resolve()
    assert where.is_relative_to(venv_site.resolve()), f"imported {where}, not the wheel's"
    assert not where.is_relative_to(REPO)

    p = _run([str(py), "-m", "contactsim", "road", "list"], work, env)
    listed = {line.split()[0]: line.split()[1] for line in p.stdout.splitlines() if line}
    assert set(CURATED) <= set(listed), p.stdout
    assert Path(listed[DEFAULT_ROAD]).resolve().is_relative_to(venv_site.resolve())

    out = tmp_path / "run.h5"
    # the main job's configuration (the converged 1 mm grid over the map), 10 ms of it
    # after a 2 ms run-in
    p = _run([str(py), "-m", "contactsim", "simulate", "--duration", "0.01", "--run-in", "0.002",
              "--out", str(out), "--no-rrd", "--json", "--no-progress"], work, env,
             timeout=300)  # fmt: skip
    summary = json.loads(p.stdout)
    steps = round(0.01 / grid_auto_dt(80 / 3.6, 1e-3))  # the default dt at the default 80 km/h
    assert summary["steps"] == steps == 111 and not summary["interrupted"]
    assert summary["mean_force_N"] > 0
    import h5py

    with h5py.File(out, "r") as f:  # the one typed record of the run
        rp = f["run_params"].attrs
        assert rp["road"] == map_of(DEFAULT_ROAD) and rp["tyre_spec"] == "builtin:fe3d"
