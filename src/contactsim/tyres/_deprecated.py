"""The one deprecated upward shim of :mod:`contactsim.tyres`.

``tyres/`` builds tyre models and knows nothing of :mod:`contactsim.rolling`; resolving tyre
specs to a ``ModalBasis`` or ``RollingModel`` moved to :mod:`contactsim._models`
(:func:`contactsim.resolve_model`), which sits above both. The old names
(``contactsim.tyres.resolve``, ``builtin_names``, ``load_tyre_file``, used by the README of
0.1.0) still work through the package's module ``__getattr__``, which calls
:func:`forward`: it warns and imports ``contactsim._models`` by name at call time, so
importing ``contactsim.tyres`` never imports rolling/. ``tests/test_import_graph.py`` lists
this module as the only allowed exception to the tyres/ layer rule; remove it with the
deprecated names.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable
from typing import Any

__all__ = ["forward"]


def forward(module: str, name: str, table: dict[str, tuple[str, Callable[[Any], Any]]]) -> Any:
    """Value of the deprecated ``module.name`` taken from :mod:`contactsim._models`.

    Parameters
    ----------
    module : str
        The module whose ``__getattr__`` was called (for the messages).
    name : str
        The attribute asked for.
    table : dict
        ``{old name: (replacement shown to the user, getter(_models module) -> value)}``.

    Raises
    ------
    AttributeError
        If ``name`` is not in ``table``.
    """
    if name not in table:
        raise AttributeError(f"module {module!r} has no attribute {name!r}")
    replacement, getter = table[name]
    warnings.warn(
        f"{module}.{name} is deprecated; use {replacement} (tyres/ no longer imports rolling/)",
        DeprecationWarning,
        stacklevel=3,
    )
    return getter(importlib.import_module("contactsim._models"))
