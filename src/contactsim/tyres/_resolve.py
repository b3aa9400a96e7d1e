"""Tyre specs: ``builtin:NAME`` or a file holding a ModalBasis or a RollingModel."""

from __future__ import annotations

import importlib
from pathlib import Path

__all__ = ["resolve", "builtin_names", "load_tyre_file"]

#: subpackages that define ``BUILTINS = {"builtin:name": loader, ...}``
_PROVIDERS = ("contactsim.tyres.ring", "contactsim.tyres.fe3d")


def _builtins() -> dict:
    out = {}
    for mod in _PROVIDERS:
        try:
            m = importlib.import_module(mod)
        except ImportError:  # a provider whose optional dependency is missing
            continue
        out.update(getattr(m, "BUILTINS", {}))
    return out


def builtin_names() -> list[str]:
    """Names accepted by :func:`resolve` besides file paths."""
    return sorted(_builtins())


def load_tyre_file(path: str | Path):
    """Read a ModalBasis or RollingModel file (.h5/.hdf5/.npz), whichever it holds."""
    from ..basis import ModalBasis
    from ..rolling import RollingModel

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
    return RollingModel.load(path) if kind == "RollingModel" else ModalBasis.load(path)


def resolve(spec):
    """A ModalBasis or RollingModel from a spec.

    Parameters
    ----------
    spec : str, path, ModalBasis, RollingModel or RollingTyre
        ``"builtin:ring"``, ``"builtin:ring-loaded"``, ``"builtin:fe3d"``,
        ``"builtin:fe3d-unloaded"`` or a file path; objects are returned unchanged.
    """
    if not isinstance(spec, str | Path):
        return spec
    s = str(spec)
    if s.startswith("builtin:"):
        table = _builtins()
        if s not in table:
            raise ValueError(f"unknown built-in tyre {s!r}; available: {sorted(table)}")
        return table[s]()
    return load_tyre_file(s)
