"""Argument parser and dispatch. Each subcommand lives in its own ``_<name>.py`` module
with a ``register(subparsers)`` function; imports of numerics happen inside the handlers so
``contactsim --help`` is instant."""

from __future__ import annotations

import argparse
import importlib
import sys

__all__ = ["build_parser", "main"]

#: Subcommand modules, in the order ``--help`` lists them.
SUBCOMMANDS = [
    "simulate",
    "sweep",
    "eigen",
    "green",
    "campbell",
    "road",
    "build_tyre",
    "view",
    "report",
]


class CLIError(Exception):
    """A user-facing error: printed without a traceback, exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="contactsim",
        description="Time-domain tyre/road contact with Green's functions of the loaded "
        "rolling tyre (M-ALE). Units: SI inside; speeds in km/h at the CLI.",
    )
    from .. import __version__

    parser.add_argument("--version", action="version", version=f"contactsim {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMANDS:
        module = importlib.import_module(f"._{name}", __package__)
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or (argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version")):
        # no subcommand: the main job (simulate) on the built-in defaults, with any options
        argv = ["simulate", *argv]
    args = parser.parse_args(argv)
    from ._signals import exit_code, install_handlers, last_signal

    # SIGTERM (a scheduler, `timeout`, `kill`) ends a command like Ctrl-C: with a message
    install_handlers()
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        import signal

        name = signal.Signals(last_signal() or signal.SIGINT).name
        print(f"contactsim {args.command}: interrupted ({name})", file=sys.stderr)
        return exit_code()
    except (CLIError, ValueError, FileNotFoundError, OSError) as exc:
        print(f"contactsim {args.command}: error: {exc}", file=sys.stderr)
        return 2
