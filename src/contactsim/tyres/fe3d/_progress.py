"""The build's progress bar: a tqdm bar on stderr through the stages, or nothing."""

from __future__ import annotations

import sys

__all__ = ["Progress"]


class Progress:
    """A tqdm bar through the build stages (stderr), or nothing.

    Parameters
    ----------
    enabled : bool
        Show the bar (tqdm is imported only then).
    total : int
        Number of stage steps.
    """

    def __init__(self, enabled: bool, total: int):
        self.bar = None
        if enabled:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, desc="fe3d", file=sys.stderr, leave=True)

    def stage(self, text: str, advance: int = 1) -> None:
        """Name the current stage and advance by ``advance`` steps."""
        if self.bar is not None:
            self.bar.set_description(f"fe3d: {text}")
            if advance:
                self.bar.update(advance)

    def note(self, **kw) -> None:
        """Show ``kw`` (e.g. node count, force in N) after the bar."""
        if self.bar is not None:
            self.bar.set_postfix(kw, refresh=True)

    def close(self) -> None:
        """Close the bar."""
        if self.bar is not None:
            self.bar.close()
