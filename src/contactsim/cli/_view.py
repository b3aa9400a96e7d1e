"""``contactsim view RUN.rrd``: open a recording in the Rerun viewer."""

from __future__ import annotations

import argparse

__all__ = ["register"]


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "view",
        help="open an .rrd recording in the Rerun viewer",
        description="Open one or more .rrd recordings (written by `contactsim simulate --rrd` "
        "or contactsim.viz.log_result) in the Rerun viewer of this environment. The native "
        "viewer needs a display (DISPLAY or WAYLAND_DISPLAY on Linux); without one the "
        "command says so and exits with code 2, unless --web serves a browser viewer. "
        "Entities: /forces/total (N), /forces/centroid/x|y (m), /contact/area (m^2), "
        "/displacement/* (m), /patch/points, /patch/arrows, /road/strip, /tyre/surface, "
        "/campbell/* (Hz vs km/h); positions in the vehicle frame, m; time in s.",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("rrd", nargs="+", help="recording file(s), .rrd")
    p.add_argument(
        "--web",
        action="store_true",
        help="serve a web viewer over HTTP instead of opening a window (no display needed)",
    )
    p.add_argument(
        "--check",
        action="store_true",
        help="only check that the file(s) are readable recordings and print their entities",
    )
    p.set_defaults(func=_handler)


def _handler(args) -> int:
    import sys

    from ..viz import (
        check_rrd_file,
        display_available,
        no_display_message,
        run_viewer,
        viewer_command,
    )
    from ._main import CLIError

    paths = [check_rrd_file(p) for p in args.rrd]
    if args.check:
        from rerun.chunk import RrdReader

        for p in paths:
            summary = RrdReader(p).store().summary()
            ents = sorted({ln.split()[0] for ln in summary.splitlines() if ln.strip()})
            print(f"{p}: {len(ents)} entities")
            for e in ents:
                print(f"  {e}")
        return 0
    if not args.web and not display_available():
        raise CLIError(no_display_message(paths[0]))
    cmd = viewer_command(paths, web=args.web)
    print("running: " + " ".join(cmd), file=sys.stderr)
    rc = run_viewer(cmd)
    if rc != 0:
        raise CLIError(f"the Rerun viewer exited with code {rc}")
    return 0
