"""``contactsim simulate`` through a subprocess."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from contactsim.results import SimulationResult

# compile the kernels once in-process: the subprocesses then load them from the cache
pytestmark = pytest.mark.usefixtures("contact_kernels")

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    env.setdefault("NUMBA_CACHE_DIR", str(Path(SRC).parent / ".numba_cache"))
    return env


def _run(*args, **kw):
    return subprocess.run(
        [sys.executable, "-m", "contactsim", "simulate", *args],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=300,
        **kw,
    )


def test_simulate_cli_json_and_files(tmp_path):
    out = tmp_path / "run.h5"
    png = tmp_path / "run.png"
    p = _run(
        "--tyre",
        "builtin:ring-loaded",
        "--road",
        "sine:amp=0.05mm,wl=20mm",
        "--speed-kmh",
        "60",
        "--duration",
        "0.02",
        "--dt",
        "1e-4",
        "--out",
        str(out),
        "--plot",
        str(png),
        "--json",
        "--no-progress",
    )
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    for k in (
        "mean_force_N",
        "peak_force_N",
        "rms_force_N",
        "mean_contact_area_mm2",
        "runtime_s",
        "realtime_factor",
        "steps",
    ):
        assert k in s, k
    assert s["steps"] == 200
    r = SimulationResult.load(out)
    np.testing.assert_allclose(s["mean_force_N"], r.total_force.mean(), rtol=1e-12)
    assert r.params["speed_kmh"] == 60.0 and r.params["engine"] == "recursive"
    assert png.stat().st_size > 10_000
    import contactsim.viz as viz

    if hasattr(viz, "log_result"):
        assert s["rrd"] == str(out.with_suffix(".rrd")) and out.with_suffix(".rrd").exists()
    else:
        assert s["rrd"] is None and "no .rrd written" in p.stderr


def test_simulate_cli_errors(tmp_path):
    p = _run(
        "--tyre",
        "builtin:ring-loaded",
        "--road",
        "flat",
        "--dt",
        "1e-3",
        "--duration",
        "0.01",
        "--out",
        str(tmp_path / "x.h5"),
        "--no-progress",
        "--no-rrd",
    )
    assert p.returncode == 2 and "too coarse" in p.stderr, p.stderr
    p = _run(
        "--tyre",
        "builtin:ring-loaded",
        "--deflection-mm",
        "5",
        "--road",
        "flat",
        "--out",
        str(tmp_path / "x.h5"),
        "--no-progress",
        "--no-rrd",
    )
    assert p.returncode == 2 and "loaded basis" in p.stderr, p.stderr
