"""The shipped default FE tyres (package data) behind ``builtin:fe3d`` and
``builtin:fe3d-unloaded``.

``contactsim/data/fe3d_2750N.h5`` holds the reduced ``RollingModel`` of the default loaded
tyre (2750 N, 200 kPa, 0.8/4 deg mesh, 600 modes) and ``fe3d_unloaded.h5`` the inflated,
unloaded one. When a file is missing (a trimmed install), the tyre is built on first use
(progress bar on stderr) and cached.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["DEFAULT_BUILDS", "data_path", "load_builtin", "model_from_basis", "BUILTINS"]

#: build_fe3d parameters of the shipped files.
DEFAULT_BUILDS = {
    "fe3d_2750N.h5": {"load_N": 2750.0, "pressure_Pa": 2.0e5, "n_modes": 600},
    "fe3d_unloaded.h5": {"load_N": 0.0, "pressure_Pa": 2.0e5, "n_modes": 600},
}


def data_path(name: str) -> Path:
    """Path of a package data file (it may not exist)."""
    return Path(str(resources.files("contactsim") / "data" / name))


def model_from_basis(basis):
    """Reduced RollingModel keeping the contact nodes, the paper's nodes 1-4 and a few
    hub/sidewall nodes; their ids go to ``model.extra`` and ``model.paper_nodes``."""
    from ...rolling import RollingModel

    paper = dict(getattr(basis, "paper_nodes", {}))
    extra = dict(getattr(basis, "extra_nodes", {}))
    ids = sorted({int(v) for v in [*paper.values(), *extra.values()]})
    model = RollingModel.from_basis(basis, nodes=ids)
    model.extra["paper_nodes"] = {str(k): int(v) for k, v in paper.items()}
    model.extra["extra_nodes"] = {str(k): int(v) for k, v in extra.items()}
    model.paper_nodes = {int(k): int(v) for k, v in paper.items()}
    return model


def load_builtin(name: str, progress: bool = True):
    """The shipped RollingModel ``name`` (a key of :data:`DEFAULT_BUILDS`).

    Parameters
    ----------
    name : str
        ``"fe3d_2750N.h5"`` or ``"fe3d_unloaded.h5"``.
    progress : bool
        Progress bar when the model has to be built (file missing from the install).
    """
    from ...rolling import RollingModel

    if name not in DEFAULT_BUILDS:
        raise ValueError(f"unknown shipped FE tyre {name!r}; known: {sorted(DEFAULT_BUILDS)}")
    path = data_path(name)
    if path.exists():
        model = RollingModel.load(path)
        model.paper_nodes = {int(k): int(v) for k, v in model.extra.get("paper_nodes", {}).items()}
        return model
    from ._cache import cached_build_fe3d

    basis, _ = cached_build_fe3d(progress=progress, **DEFAULT_BUILDS[name])
    return model_from_basis(basis)


BUILTINS = {
    "builtin:fe3d": lambda: load_builtin("fe3d_2750N.h5"),
    "builtin:fe3d-unloaded": lambda: load_builtin("fe3d_unloaded.h5"),
}
