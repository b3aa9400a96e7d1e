"""Optional readers behind extras: one clear ImportError naming the extra."""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["MissingReaderError", "require"]


class MissingReaderError(ImportError):
    """An optional reader is not installed; the message names the pip extra."""


def require(module: str, extra: str, what: str) -> ModuleType:
    """Import ``module`` or raise :class:`MissingReaderError` naming ``contactsim[extra]``."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise MissingReaderError(
            f"{what} needs the optional package {module.split('.')[0]!r}: "
            f"pip install 'contactsim[{extra}]' ({exc})"
        ) from None
