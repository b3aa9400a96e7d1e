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
    for word in ("--web", "--check", "--bind", "--port", "127.0.0.1", "DISPLAY", "/forces/total"):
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


# --- the command line handed to rerun: loopback unless asked -------------------------------


def _flag(cmd, name):
    """Value following ``name`` in ``cmd`` (None when absent); the flag appears at most once."""
    assert cmd.count(name) <= 1, cmd
    return cmd[cmd.index(name) + 1] if name in cmd else None


def test_viewer_command_binds_loopback_by_default():
    from contactsim.viz import DEFAULT_BIND, viewer_command

    assert DEFAULT_BIND == "127.0.0.1"
    for web in (False, True):
        cmd = viewer_command(["a.rrd"], web=web)
        assert cmd[:3] == [sys.executable, "-m", "rerun_cli"] and cmd[-1] == "a.rrd", cmd
        assert _flag(cmd, "--bind") == "127.0.0.1", cmd
        assert ("--web-viewer" in cmd) is web, cmd
        assert "--web-viewer-port" not in cmd and "--port" not in cmd, cmd


def test_viewer_command_explicit_bind_and_ports():
    from contactsim.viz import viewer_command

    cmd = viewer_command(["a.rrd", "b.rrd"], web=True, bind="0.0.0.0", port=8123, grpc_port=8124)
    assert _flag(cmd, "--bind") == "0.0.0.0", cmd
    assert _flag(cmd, "--web-viewer-port") == "8123" and _flag(cmd, "--port") == "8124", cmd
    assert cmd[-2:] == ["a.rrd", "b.rrd"], cmd
    assert _flag(viewer_command(["a.rrd"], bind="::1"), "--bind") == "::1"
    assert _flag(viewer_command(["a.rrd"], bind="[::1]"), "--bind") == "::1"
    assert _flag(viewer_command(["a.rrd"], bind="localhost"), "--bind") == "127.0.0.1"
    assert _flag(viewer_command(["a.rrd"], grpc_port=9), "--port") == "9"


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"bind": "example.org"}, "not an IP address"),
        ({"bind": "127.0.0.1; rm -rf /"}, "not an IP address"),
        ({"web": True, "port": 70000}, "0..65535"),
        ({"web": True, "port": -1}, "0..65535"),
        ({"grpc_port": "9876"}, "0..65535"),
        ({"port": 9090}, "web=True"),
    ],
)
def test_viewer_command_rejects(kwargs, match):
    from contactsim.viz import viewer_command

    with pytest.raises(ValueError, match=match):
        viewer_command(["a.rrd"], **kwargs)


def test_loopback_classification():
    from contactsim.viz import is_loopback, non_loopback_warning

    for addr in ("127.0.0.1", "127.1.2.3", "::1", "[::1]", "localhost"):
        assert is_loopback(addr) and non_loopback_warning(addr) is None, addr
    for addr in ("0.0.0.0", "::", "192.168.1.20", "10.0.0.1"):
        assert not is_loopback(addr), addr
        w = non_loopback_warning(addr)
        assert w.startswith("warning:") and addr in w and "\n" not in w, w


def test_cli_defaults_match_the_library():
    from contactsim.cli import build_parser
    from contactsim.viz import DEFAULT_BIND, RERUN_GRPC_PORT, RERUN_WEB_VIEWER_PORT

    args = build_parser().parse_args(["view", "--web", "x.rrd"])
    assert (args.bind, args.port, args.grpc_port) == (
        DEFAULT_BIND,
        RERUN_WEB_VIEWER_PORT,
        RERUN_GRPC_PORT,
    )


def _view_in_process(monkeypatch, capsys, *argv):
    """Run ``contactsim view`` in this process with the viewer replaced by a recorder."""
    import contactsim.viz
    from contactsim.cli import main

    seen = []
    monkeypatch.setattr(contactsim.viz, "run_viewer", lambda cmd: seen.append(cmd) or 0)
    rc = main(["view", *argv])
    return rc, seen, capsys.readouterr()


def test_cli_web_default_is_loopback_without_warning(rrd, monkeypatch, capsys):
    rc, seen, out = _view_in_process(monkeypatch, capsys, "--web", str(rrd))
    assert rc == 0 and len(seen) == 1, out.err
    cmd = seen[0]
    assert _flag(cmd, "--bind") == "127.0.0.1" and "--web-viewer" in cmd, cmd
    assert _flag(cmd, "--web-viewer-port") == "9090" and _flag(cmd, "--port") == "9876", cmd
    assert "warning" not in out.err, out.err


def test_cli_non_loopback_bind_warns_once(rrd, monkeypatch, capsys):
    rc, seen, out = _view_in_process(
        monkeypatch, capsys, "--web", "--bind", "0.0.0.0", "--port", "0", str(rrd)
    )
    assert rc == 0 and _flag(seen[0], "--bind") == "0.0.0.0", (seen, out.err)
    assert _flag(seen[0], "--web-viewer-port") == "0", seen
    warnings = [ln for ln in out.err.splitlines() if ln.startswith("warning:")]
    assert len(warnings) == 1 and "0.0.0.0" in warnings[0], out.err


def test_cli_bad_bind_is_a_clear_error(rrd, monkeypatch, capsys):
    rc, seen, out = _view_in_process(monkeypatch, capsys, "--web", "--bind", "nowhere", str(rrd))
    assert rc == 2 and not seen, out.err
    assert "not an IP address" in out.err, out.err


def test_spawned_viewer_listens_on_loopback_only(monkeypatch):
    """``log_result(spawn=True)`` / ``simulate --spawn`` start the native viewer themselves
    with ``--bind 127.0.0.1`` (rerun's own spawn listens on every interface) and stream to
    it only once it listens."""
    import socket
    import subprocess

    from contactsim.viz import _rerun

    started = []
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()
    port = server.getsockname()[1]

    class FakePopen:
        def __init__(self, cmd, **kw):
            started.append((cmd, kw))

    monkeypatch.setattr(subprocess, "Popen", FakePopen)
    try:
        url = _rerun._spawn_local_viewer(grpc_port=port, timeout_s=30)
    finally:
        server.close()
    ((cmd, kw),) = started
    assert cmd[cmd.index("--bind") + 1] == "127.0.0.1"
    assert cmd[cmd.index("--port") + 1] == str(port) and "--expect-data-soon" in cmd
    assert kw.get("start_new_session") is True
    assert url == f"rerun+http://127.0.0.1:{port}/proxy"
