"""Tyre specs -> models: built-in names and files to a ``ModalBasis`` or ``RollingModel``.

This module sits above :mod:`contactsim.tyres` (the builders, which return a ``ModalBasis``)
and :mod:`contactsim.rolling` (the reduced ``RollingModel``): it is the one place that knows
both, so neither has to import the other. A spec is

- ``"builtin:NAME"``: a built-in tyre (:func:`builtin_names`). The ring tyres
  (``builtin:ring``, ``builtin:ring-loaded``) are built as a ``ModalBasis`` by
  :mod:`contactsim.tyres.ring`; the FE tyres (``builtin:fe3d``, ``builtin:fe3d-unloaded``)
  are the reduced ``RollingModel`` files shipped as package data
  (:data:`contactsim.tyres.fe3d.SHIPPED`), built and cached by
  :func:`contactsim.tyres.fe3d.cached_build_fe3d` when a file is missing;
- a file path: ``.npz`` (ModalBasis) or HDF5 holding a ModalBasis or a RollingModel;
- an object (ModalBasis, RollingModel, RollingTyre, ...): returned unchanged.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from functools import partial
from pathlib import Path
from typing import Any

from .basis import ModalBasis
from .rolling import RollingModel

__all__ = [
    "as_rolling_model",
    "builtin_loaders",
    "builtin_names",
    "load_shipped_fe3d",
    "load_tyre_file",
    "model_from_basis",
    "resolve_model",
]


def builtin_loaders() -> dict[str, Callable[[], ModalBasis | RollingModel]]:
    """Built-in tyre specs -> zero-argument loaders.

    A provider whose optional dependency is missing (an ``ImportError`` on import) is
    skipped, so the table holds what this installation can build.
    """
    out: dict[str, Callable[[], ModalBasis | RollingModel]] = {}
    try:
        from .tyres import ring
    except ImportError:
        pass
    else:
        out.update(ring.BUILTINS)
    try:
        from .tyres import fe3d
    except ImportError:
        pass
    else:
        out.update({spec: partial(load_shipped_fe3d, name) for spec, name in fe3d.SHIPPED.items()})
    return out


def builtin_names() -> list[str]:
    """Names accepted by :func:`resolve_model` besides file paths, sorted."""
    return sorted(builtin_loaders())


def model_from_basis(basis: ModalBasis) -> RollingModel:
    """Reduced RollingModel keeping the contact nodes and the basis' marked nodes.

    Parameters
    ----------
    basis : ModalBasis
        Typically a built FE tyre, whose ``paper_nodes`` (the paper's nodes 1-4,
        ``{number: node id}``) and ``extra_nodes`` (a few hub/sidewall nodes,
        ``{label: node id}``) attributes name the nodes to keep besides the contact nodes.

    Returns
    -------
    RollingModel
        With those ids in ``model.extra["paper_nodes"]``/``["extra_nodes"]`` (saved with
        the model) and ``model.paper_nodes`` (``{int: int}``).
    """
    paper = dict(getattr(basis, "paper_nodes", {}))
    extra = dict(getattr(basis, "extra_nodes", {}))
    ids = sorted({int(v) for v in [*paper.values(), *extra.values()]})
    model = RollingModel.from_basis(basis, nodes=ids)
    model.extra["paper_nodes"] = {str(k): int(v) for k, v in paper.items()}
    model.extra["extra_nodes"] = {str(k): int(v) for k, v in extra.items()}
    model.paper_nodes = {int(k): int(v) for k, v in paper.items()}
    return model


def _with_paper_nodes(model: RollingModel) -> RollingModel:
    """Restore ``model.paper_nodes`` from the ids saved in ``model.extra``."""
    model.paper_nodes = {int(k): int(v) for k, v in model.extra.get("paper_nodes", {}).items()}
    return model


def load_shipped_fe3d(name: str, progress: bool = True) -> RollingModel:
    """The shipped FE tyre ``name`` (a key of :data:`contactsim.tyres.fe3d.DEFAULT_BUILDS`).

    Parameters
    ----------
    name : str
        ``"fe3d_2750N.h5"`` or ``"fe3d_unloaded.h5"``.
    progress : bool
        Progress bar on stderr when the model has to be built (file missing from the
        install); the build is cached (:func:`contactsim.tyres.fe3d.cached_build_fe3d`).

    Returns
    -------
    RollingModel
        With ``paper_nodes`` set (the paper's nodes 1-4).
    """
    from .tyres.fe3d import DEFAULT_BUILDS, cached_build_fe3d, data_path

    if name not in DEFAULT_BUILDS:
        raise ValueError(f"unknown shipped FE tyre {name!r}; known: {sorted(DEFAULT_BUILDS)}")
    path = data_path(name)
    if path.exists():
        return _with_paper_nodes(RollingModel.load(path))
    basis, _ = cached_build_fe3d(progress=progress, **DEFAULT_BUILDS[name])
    return model_from_basis(basis)


def load_tyre_file(path: str | os.PathLike) -> ModalBasis | RollingModel:
    """Read a ModalBasis or RollingModel file (.h5/.hdf5/.npz), whichever it holds.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist (the message lists the built-in names).
    ValueError
        If an HDF5 file cannot be read.
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(
            f"tyre file {str(path)!r} does not exist (or use one of {builtin_names()})"
        )
    if path.suffix == ".npz":
        return ModalBasis.load(path)
    import h5py

    try:
        with h5py.File(path, "r") as f:
            kind = f.attrs.get("contactsim_kind", "ModalBasis")
    except OSError as exc:
        raise ValueError(f"cannot read tyre file {str(path)!r} as HDF5: {exc}") from exc
    if kind == "RollingModel":
        return _with_paper_nodes(RollingModel.load(path))
    return ModalBasis.load(path)


def resolve_model(spec: Any) -> Any:
    """A ModalBasis or RollingModel from a spec.

    Parameters
    ----------
    spec : str, path, ModalBasis, RollingModel or RollingTyre
        ``"builtin:ring"``, ``"builtin:ring-loaded"``, ``"builtin:fe3d"``,
        ``"builtin:fe3d-unloaded"`` (:func:`builtin_names`) or a file path; any other
        object is returned unchanged.

    Returns
    -------
    ModalBasis or RollingModel
        (or ``spec`` itself when it is not a string or path).
    """
    if not isinstance(spec, str | os.PathLike):
        return spec
    s = os.fspath(spec)
    if s.startswith("builtin:"):
        table = builtin_loaders()
        if s not in table:
            raise ValueError(f"unknown built-in tyre {s!r}; available: {sorted(table)}")
        return table[s]()
    return load_tyre_file(s)


def as_rolling_model(spec: Any, **from_basis_kw: Any) -> RollingModel:
    """A RollingModel from a spec, reducing a ModalBasis if the spec gives one.

    Parameters
    ----------
    spec : str, path, ModalBasis, RollingModel or RollingTyre
        As :func:`resolve_model`; a ``RollingTyre`` gives its model.
    **from_basis_kw
        Passed to :meth:`contactsim.rolling.RollingModel.from_basis` when a basis is
        reduced (``nodes``, ``stencil``, ``route``, ``skew_symmetrize``,
        ``rolling_radius``); default: every node kept. Ignored when the spec already is
        a RollingModel (or a RollingTyre).

    Returns
    -------
    RollingModel
    """
    obj = resolve_model(spec)
    if isinstance(obj, ModalBasis):
        return RollingModel.from_basis(obj, **from_basis_kw)
    if isinstance(obj, RollingModel):
        return obj
    model = getattr(obj, "model", None)  # a RollingTyre
    if isinstance(model, RollingModel):
        return model
    raise TypeError(
        f"cannot make a RollingModel from a {type(obj).__name__}: pass a tyre spec, a "
        "ModalBasis, a RollingModel or a RollingTyre"
    )
