"""`contactsim view` through a subprocess: --help, the no-display error, bad files, --check."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from _viz_fixtures import make_result

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _run(*args, env_extra=None, drop=("DISPLAY", "WAYLAND_DISPLAY")):
    env = {k: v for k, v in os.environ.items() if k not in drop}
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    env.update(env_extra or {})
    return subprocess.run(
        [sys.executable, "-m", "contactsim", "view", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )


@pytest.fixture(scope="module")
def rrd(tmp_path_factory):
    from contactsim.viz import log_result

    path = tmp_path_factory.mktemp("view") / "run.rrd"
    log_result(make_result(nt=50), path, blueprint=False)
    return path


def test_help():
    p = _run("--help")
    assert p.returncode == 0, p.stderr
    for word in ("--web", "--check", "DISPLAY", "/forces/total"):
        assert word in p.stdout, f"{word} missing from view --help"


def test_no_display_is_a_clear_error(rrd):
    p = _run(str(rrd))
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    assert "no display available" in p.stderr and "--web" in p.stderr, p.stderr


def test_missing_and_wrong_files(tmp_path):
    p = _run(str(tmp_path / "nope.rrd"))
    assert p.returncode == 2 and "no such file" in p.stderr, p.stderr
    bad = tmp_path / "bad.rrd"
    bad.write_bytes(b"not a recording at all")
    p = _run(str(bad))
    assert p.returncode == 2 and "Rerun's file header" in p.stderr, p.stderr
    txt = tmp_path / "run.h5"
    txt.write_bytes(b"RRF2xxxx")
    p = _run(str(txt))
    assert p.returncode == 2 and "suffix .rrd" in p.stderr, p.stderr


def test_check_lists_entities(rrd):
    p = _run("--check", str(rrd))
    assert p.returncode == 0, p.stderr
    for ent in ("/forces/total", "/patch/points", "/patch/arrows", "/road/strip"):
        assert ent in p.stdout, f"{ent} not listed by view --check"
