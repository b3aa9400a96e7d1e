"""Deprecated: the paper study moved to :mod:`contactsim.study`.

Every name this module had is forwarded lazily (module ``__getattr__`` + importlib, so
``contactsim.viz`` imports nothing of the study or the numerics) with a DeprecationWarning.
"""

import importlib
import warnings

#: old name here -> (new module, its name there)
_MOVED = {
    "PAPER_SPIN": ("contactsim.study", "PAPER_SPIN"),
    "PAPER_NODES": ("contactsim.study", "PAPER_NODES"),
    "PAPER_PAIRS": ("contactsim.study", "PAPER_PAIRS"),
    "StudyConfig": ("contactsim.study", "StudyConfig"),
    "run_paper_study": ("contactsim.study", "run_paper_study"),
    "select_paper_nodes": ("contactsim.study", "select_paper_nodes"),
    "green_metrics": ("contactsim.study", "green_metrics"),
    "eigen_metrics": ("contactsim.study", "eigen_metrics"),
    "speed_metrics": ("contactsim.study", "speed_metrics"),
    "contact_metrics": ("contactsim.study", "contact_metrics"),
    "Verdict": ("contactsim.study", "Verdict"),
    "assess": ("contactsim.study", "assess"),
    "truncate_modes": ("contactsim.study", "truncate_modes"),
}

__all__ = list(_MOVED)


def __getattr__(name: str):
    if name in _MOVED:
        mod, attr = _MOVED[name]
        warnings.warn(
            f"contactsim.viz._report.{name} moved to {mod}.{attr}",
            DeprecationWarning,
            stacklevel=2,
        )
        return getattr(importlib.import_module(mod), attr)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
