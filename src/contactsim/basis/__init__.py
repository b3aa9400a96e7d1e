"""Modal basis of a tyre: schema, validation, HDF5/npz I/O, node lookup."""

from ._modal_basis import BasisError, ModalBasis, node_angles

__all__ = ["ModalBasis", "BasisError", "node_angles"]
