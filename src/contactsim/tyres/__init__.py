"""Built-in tyre models (linear and loaded ring, FElupe 3D tyre) returning a ModalBasis or
RollingModel, and the resolver for tyre specs (``builtin:NAME`` or a file)."""

from ._resolve import builtin_names, load_tyre_file, resolve

__all__ = ["resolve", "builtin_names", "load_tyre_file"]
