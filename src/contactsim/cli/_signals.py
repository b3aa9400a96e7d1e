"""Interruption at any moment: SIGINT and SIGTERM during set-up, the step loop and saving.

A long command goes through three kinds of phase, and an interrupt means a different thing
in each:

- **set-up** (loading the tyre, the eigen-solve, the static contact, loading the compiled
  kernels): nothing has been computed that is worth keeping. The work runs in a worker
  thread while the main thread waits in short, interruptible waits, so a signal is acted
  on at once even while LAPACK or the compiler holds the worker for many seconds; the
  command prints one line and exits 128 + signal number (130 for Ctrl-C, 143 for SIGTERM)
  without writing any file.
- **the loop**: SIGTERM is turned into the same ``KeyboardInterrupt`` as Ctrl-C, which the
  loop catches between chunks and answers by returning the steps computed so far.
- **saving**: signals are held until the file is complete (:func:`held_signals`) and each
  file is written under a temporary name and renamed into place (:func:`atomic_output`), so
  an interrupted save never leaves a half-written result.
"""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TypeVar

__all__ = [
    "exit_code",
    "install_handlers",
    "last_signal",
    "run_setup",
    "held_signals",
    "atomic_output",
]

T = TypeVar("T")

_state = {"signal": None}


def last_signal() -> int | None:
    """The number of the last SIGINT/SIGTERM received (None before any)."""
    return _state["signal"]


def exit_code(default: int = signal.SIGINT) -> int:
    """Shell convention for a command ended by a signal: 128 + its number."""
    sig = _state["signal"] or default
    return 128 + int(sig)


def _raise_interrupt(signum, frame) -> None:
    _state["signal"] = signum
    raise KeyboardInterrupt


def install_handlers() -> None:
    """Make SIGINT and SIGTERM raise ``KeyboardInterrupt`` in the main thread and remember
    which one came. A process started with SIGINT ignored (a shell's background job) gets
    the handler too: an interrupt must never be lost."""
    if threading.current_thread() is not threading.main_thread():
        return
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, _raise_interrupt)


def run_setup(fn: Callable[[], T], *, command: str, phase: Callable[[], str]) -> T:
    """Run ``fn()`` in a worker thread; exit at once on SIGINT/SIGTERM.

    Parameters
    ----------
    fn : callable
        The set-up work; it must not write any output file.
    command : str
        Name of the command for the message (``"simulate"``).
    phase : callable returning str
        What the set-up is doing right now, for the message.

    Returns
    -------
    Whatever ``fn`` returns; its exception is re-raised in the calling thread.
    """
    box: dict = {}

    def work() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # re-raised in the main thread
            box["error"] = exc

    worker = threading.Thread(target=work, name=f"contactsim-{command}-setup", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.05)
    except KeyboardInterrupt:
        sig = _state["signal"] or signal.SIGINT
        name = signal.Signals(sig).name
        print(
            f"contactsim {command}: interrupted ({name}) during set-up ({phase()}); "
            "nothing was written",
            file=sys.stderr,
            flush=True,
        )
        sys.stdout.flush()
        # the worker may sit inside LAPACK for seconds: end the process now, no file is open
        os._exit(128 + int(sig))
    if "error" in box:
        raise box["error"]
    return box["value"]


@contextlib.contextmanager
def held_signals() -> Iterator[list[int]]:
    """Hold SIGINT/SIGTERM for the duration of the block (a file being written), then act on
    the first one held: the block completes, and the caller learns of the signal through
    the yielded list (its numbers) and :func:`last_signal`."""
    got: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield got
        return

    def hold(signum, frame) -> None:
        _state["signal"] = signum
        got.append(signum)

    old = {s: signal.signal(s, hold) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield got
    finally:
        for s, h in old.items():
            signal.signal(s, h)


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` when the block ends
    without an exception, delete it otherwise (no half-written file under the real name)."""
    final = Path(path)
    tmp = final.with_name(f".{final.stem}.{os.getpid()}.part{final.suffix}")
    try:
        yield tmp
        os.replace(tmp, final)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
