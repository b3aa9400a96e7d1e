"""The core CLI subcommands through a subprocess (issue 2 item 7)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from _fixtures import spring_ring

SRC = str(Path(__file__).resolve().parents[1] / "src")


def run(*args, check=True):
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.run(
        [sys.executable, "-m", "contactsim", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    if check and p.returncode != 0:
        raise AssertionError(f"exit {p.returncode}\nstdout:\n{p.stdout}\nstderr:\n{p.stderr}")
    return p


@pytest.fixture(scope="module")
def basis_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "ring.h5"
    spring_ring(36, n_modes=24).save(path)
    return path


def test_eigen_json(basis_file):
    out = json.loads(
        run("eigen", str(basis_file), "--speed-kmh", "0", "60", "--json", "--n", "6").stdout
    )
    assert [s["speed_kmh"] for s in out["speeds"]] == [0.0, 60.0]
    f0, f60 = (np.array(s["frequencies_hz"]) for s in out["speeds"])
    assert f0.size == 6 and np.all(np.diff(f0) >= 0)
    assert out["speeds"][1]["spin_rad_s"] == pytest.approx(60 / 3.6 / 0.3)
    assert out["speeds"][0]["max_re_pole"] < 0
    text = run("eigen", str(basis_file), "--speed-kmh", "100").stdout
    assert "km/h" in text and "Hz" in text


def test_green_writes_h5_and_plot(basis_file, tmp_path):
    out, png = tmp_path / "g.h5", tmp_path / "g.png"
    p = run(
        "green",
        str(basis_file),
        "--speed-kmh",
        "100",
        "--response",
        "0:z",
        "c:z",
        "--excitation",
        "0:z",
        "--dt",
        "1e-4",
        "--duration",
        "0.02",
        "--out",
        str(out),
        "--plot",
        str(png),
        "--json",
    )
    summary = json.loads(p.stdout)
    with h5py.File(out) as f:
        assert f["g"].shape == (201, 2, 1)
        assert f["t"][-1] == pytest.approx(0.02)
        assert f.attrs["speed_kmh"] == 100.0
    assert summary["shape"] == [201, 2, 1]
    assert png.stat().st_size > 5000


def test_campbell_json_and_plot(basis_file, tmp_path):
    png = tmp_path / "c.png"
    out = json.loads(
        run(
            "campbell",
            str(basis_file),
            "--speeds",
            "0:100:50",
            "--n",
            "5",
            "--plot",
            str(png),
            "--json",
        ).stdout
    )
    assert out["speeds_kmh"] == [0.0, 50.0, 100.0]
    assert np.array(out["frequencies_hz"]).shape == (3, 5)
    assert png.stat().st_size > 5000


def test_cli_errors(basis_file, tmp_path):
    p = run("eigen", str(tmp_path / "missing.h5"), check=False)
    assert p.returncode == 2 and "does not exist" in p.stderr
    p = run("green", str(basis_file), "--response", "0:q", check=False)
    assert p.returncode == 2 and "direction" in p.stderr
    p = run("eigen", "builtin:nonsense", check=False)
    assert p.returncode == 2 and "unknown built-in tyre" in p.stderr
    p = run("campbell", str(basis_file), "--speeds", "0:10:-1", check=False)
    assert p.returncode == 2 and "START:STOP:STEP" in p.stderr
