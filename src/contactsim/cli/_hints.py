"""Library messages in the words of the command that shows them.

The library's error and warning texts name Python keywords (``allow_coarse_dt=True``,
``history=``, ``lcp='bpp'``) and sometimes the flags of another command (``--max-gap-mm``
and ``--repeat`` belong to ``road info`` / ``road make``). :func:`cli_message` rewrites
each such fix hint into what the running command accepts: its own flag where it has one,
else the road-spec option or the command that does it. The rules are kept here, next to
the CLI, so the library stays free of command-line knowledge.
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Callable, Collection

__all__ = ["cli_message", "command_flags", "command_parser"]

Rule = tuple[re.Pattern[str], Callable[[re.Match[str], Collection[str]], str]]


def _lower_speed(flags: Collection[str]) -> str:
    if "--speed-kmh" in flags:
        return "a lower --speed-kmh"
    for f in ("--speeds", "--contact-speeds-kmh"):
        if f in flags:
            return f"lower speeds in {f}"
    return "a lower speed"


def _damping(flags: Collection[str]) -> str:
    return "more damping (--alpha, --beta)" if "--alpha" in flags else "more damping"


def _extend(m: re.Match[str], flags: Collection[str]) -> str:
    if "--repeat" in flags:
        return "Extend it with --repeat or --mirror and --length-m"
    need = m.group("need") or "L"
    shorter = "a shorter --duration" if "--duration" in flags else "a shorter run"
    return (
        f"Extend it with 'contactsim road make ROAD --length-m {need} --repeat --out long.npz' "
        f"and pass long.npz as the road, or use {shorter}"
    )


def _lcp_failed(flags: Collection[str]) -> str:
    tread = [f for f in ("--tread-modulus-mpa", "--tread-thickness-mm") if f in flags]
    if not tread:
        return "the contact compliance may be ill-conditioned"
    return (
        f"the contact compliance may be ill-conditioned: check {' and '.join(tread)} for "
        "extreme values"
    )


def _reader_hint(flag: str, spec_key: str, value: str) -> Callable[..., str]:
    def fix(m: re.Match[str], flags: Collection[str]) -> str:
        if flag in flags:
            return f"{flag} {value}"
        return f"the road-spec option {spec_key}={value} (e.g. --road FILE:{spec_key}={value})"

    return fix


_RULES: list[Rule] = [
    # contact/_run.py: the coarse-step check
    (re.compile(r"use dt <= (\S+) s,? or pass allow_coarse_dt=True \(--allow-coarse-dt\)"),
     lambda m, f: f"use --dt {m.group(1)} or less, or pass --allow-coarse-dt"),
    # contact/_fine_grid.py: the fine grid's set-up memory
    (re.compile(r"use grid_mm >= (\S+)"), lambda m, f: f"use --grid-mm {m.group(1)} or more"),
    # contact/_run.py: the table engine's memory
    (re.compile(r"pass history= \(steps\) or use the recursive engine"),
     lambda m, f: "pass --history STEPS or use --engine recursive"),
    # contact/_run.py: a failed LCP step
    (re.compile(r"Try lcp='bpp', a larger lcp_max_iter or a looser lcp_tol"),
     lambda m, f: "Try --lcp bpp" if "--lcp" in f else "Try the bpp solver"),
    # contact/_lcp.py
    (re.compile(r"lcp='pgs' needs"), lambda m, f: "--lcp pgs needs"),
    (re.compile(r"use lcp='bpp' or 'auto'"), lambda m, f: "use --lcp bpp or --lcp auto"),
    (re.compile(r"raise the iteration cap, loosen the tolerance, or use method='bpp'"),
     lambda m, f: _lcp_failed(f)),
    # rolling/_tyre.py: an unstable pole
    (re.compile(r"Use skew_symmetrize=True, more damping, a lower speed, or allow_unstable=True "
                r"to inspect them"),
     lambda m, f: f"Use {_damping(f)} or {_lower_speed(f)}"),
    # contact/_foh.py: an unstable pole of the system
    (re.compile(r"lower the speed, add damping \(alpha, beta\) or check the basis "
                r"\(skew_symmetrize=True removes spurious ones\)"),
     lambda m, f: f"use {_lower_speed(f)}, add {_damping(f)} or check the basis"),
    # contact/_system.py
    (re.compile(r"steady_convective=True needs"), lambda m, f: "--steady-convective needs"),
    # roads/_road.py: a road too short for the run
    (re.compile(r"Extend it explicitly with road\.extended\((?P<need>[^,]*), "
                r"mode='repeat'\|'mirror'\) \(CLI: --repeat or --mirror\), or shorten the run"),
     _extend),
    (re.compile(r"Use road\.extended\(length, mode='repeat'\|'mirror'\) \(CLI: --repeat/"
                r"--mirror\) for longer runs(?P<need>)"),
     _extend),
    # roads/_readers.py: reader limits (road info/make have the flags; others the spec option)
    (re.compile(r"Raise max_gap \(CLI: --max-gap-mm\)"),
     lambda m, f: "Raise " + _reader_hint("--max-gap-mm", "max_gap", "50mm")(m, f)
     .replace("--max-gap-mm 50mm", "--max-gap-mm 50")),
    (re.compile(r"pass units='(\w+)', CLI --units \1"),
     lambda m, f: "pass " + _reader_hint("--units", "units", m.group(1))(m, f)),
    (re.compile(r"read it with units='(\w+)' \(CLI --units \1\)"),
     lambda m, f: "read it with " + _reader_hint("--units", "units", m.group(1))(m, f)),
    (re.compile(r"raise max_abs_height \(CLI --max-height-mm\)"),
     lambda m, f: "raise --max-height-mm" if "--max-height-mm" in f
     else "raise the road-spec option max_height (e.g. --road FILE:max_height=0.5m)"),
    (re.compile(r"datum='mean' \(spec option datum=mean, CLI --datum mean\)"),
     lambda m, f: "--datum mean" if "--datum" in f
     else "the road-spec option datum=mean (e.g. --road FILE:datum=mean)"),
]  # fmt: skip


def cli_message(text: str, flags: Collection[str]) -> str:
    """``text`` with every library fix hint rewritten for a command with ``flags``.

    Parameters
    ----------
    text : str
        A library error or warning message.
    flags : collection of str
        The long options of the command that prints it (``{"--dt", "--history", ...}``).

    Returns
    -------
    str
        The message as one line, naming only options the command has.
    """
    for pattern, fix in _RULES:
        text = pattern.sub(lambda m, fix=fix: fix(m, flags), text)
    return " ".join(text.split())


def command_parser(parser: argparse.ArgumentParser, argv: list[str]) -> argparse.ArgumentParser:
    """The (sub)parser of the command that ``argv`` selects (``road info`` -> its parser)."""
    rest = list(argv)
    while True:
        sub = next((a for a in parser._actions if isinstance(a, argparse._SubParsersAction)), None)
        name = None if sub is None else next((a for a in rest if a in sub.choices), None)
        if name is None:
            return parser
        rest = rest[rest.index(name) + 1 :]
        parser = sub.choices[name]


def command_flags(parser: argparse.ArgumentParser, argv: list[str]) -> set[str]:
    """The long options of the (sub)command that ``argv`` selects in ``parser``."""
    p = command_parser(parser, argv)
    return {s for a in p._actions for s in a.option_strings if s.startswith("--")}
