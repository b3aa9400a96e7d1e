"""Finding out whether a native Rerun viewer can open, and opening one on a file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

__all__ = [
    "display_available",
    "no_display_message",
    "viewer_command",
    "check_rrd_file",
    "run_viewer",
]


def display_available(environ: dict[str, str] | None = None) -> bool:
    """True when a native viewer window can open.

    On Linux and the BSDs that needs an X11 (``DISPLAY``) or Wayland (``WAYLAND_DISPLAY``)
    session; macOS and Windows always have a desktop.

    Parameters
    ----------
    environ : dict, optional
        Environment to inspect (default ``os.environ``).
    """
    env = os.environ if environ is None else environ
    if sys.platform.startswith(("darwin", "win")):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def no_display_message(path: str | os.PathLike | None = None) -> str:
    """The user-facing explanation when no display is available, with what to do instead."""
    target = str(path) if path is not None else "run.rrd"
    return (
        "no display available (neither DISPLAY nor WAYLAND_DISPLAY is set), so the native "
        f"Rerun viewer cannot open. Copy {target} to a machine with a desktop and run "
        f"`rerun {target}` (or `contactsim view {target}`) there, open it in the browser "
        f"viewer at https://rerun.io/viewer, or serve it from here with "
        f"`contactsim view --web {target}`."
    )


def check_rrd_file(path: str | os.PathLike) -> Path:
    """Check that ``path`` is an existing, readable Rerun recording; return it as a Path.

    Raises
    ------
    FileNotFoundError
        The file does not exist.
    ValueError
        The file is not an .rrd recording (wrong suffix, empty, or not Rerun's format).
    """
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(
            f"{p}: no such file; write one with `contactsim simulate ... --rrd {p}` or "
            "contactsim.viz.log_result(result, path)"
        )
    if p.is_dir():
        raise ValueError(f"{p} is a directory; give the path of an .rrd file")
    if p.suffix.lower() not in (".rrd", ".rbl"):
        raise ValueError(f"{p}: expected a Rerun recording with suffix .rrd, got {p.suffix!r}")
    with open(p, "rb") as fh:
        head = fh.read(4)
    if len(head) < 4:
        raise ValueError(f"{p} is empty or truncated; re-run the simulation with --rrd {p}")
    if head[:3] != b"RRF":
        raise ValueError(
            f"{p} does not start with Rerun's file header (got {head!r}); it is not an .rrd "
            "recording or it is corrupted"
        )
    return p


def viewer_command(paths: list[str | os.PathLike], *, web: bool = False) -> list[str]:
    """Command line that opens ``paths`` in the Rerun viewer of this environment.

    Uses the ``rerun_cli`` module of the installed rerun-sdk (the same version that wrote
    the file), so no separate viewer install is needed. ``web=True`` serves a web viewer
    over HTTP instead of opening a window (works without a display).
    """
    cmd = [sys.executable, "-m", "rerun_cli"]
    if web:
        cmd.append("--web-viewer")
    cmd.extend(str(p) for p in paths)
    return cmd


def run_viewer(cmd: list[str]) -> int:
    """Run the viewer in the foreground and return its exit code (Ctrl-C closes it)."""
    return subprocess.call(cmd)
