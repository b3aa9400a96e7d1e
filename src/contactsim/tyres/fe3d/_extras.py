"""The optional FE stack (the ``[fe]`` extra): FElupe, imported only when a tyre is built.

``import contactsim.tyres.fe3d`` and loading the shipped reduced models need neither FElupe
nor pypardiso; building a tyre needs FElupe (:func:`require_felupe` raises one clear error
naming the extra when it is missing). pypardiso (MKL, x86-64 only) is optional even for a
build: :mod:`._linalg` falls back to SciPy's SuperLU.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["FE_EXTRA_HINT", "MissingExtraError", "require_felupe"]

#: How to install the FE stack.
FE_EXTRA_HINT = "pip install 'contactsim[fe]'"


class MissingExtraError(ImportError):
    """An optional dependency of the requested feature is not installed; the message names
    the package extra that provides it."""


def require_felupe() -> ModuleType:
    """The ``felupe`` module, imported on demand.

    Returns
    -------
    module
        ``felupe``.

    Raises
    ------
    MissingExtraError
        If FElupe cannot be imported; the message names the ``[fe]`` extra.
    """
    try:
        return importlib.import_module("felupe")
    except ImportError as exc:
        raise MissingExtraError(
            f"building an FE tyre needs FElupe: {FE_EXTRA_HINT} ({exc})", name="felupe"
        ) from exc
