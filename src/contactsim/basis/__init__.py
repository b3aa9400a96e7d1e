"""Modal basis of a tyre: schema, validation, HDF5/npz I/O, node lookup."""

from ._modal_basis import (
    UNREADABLE_ERRORS,
    BasisError,
    ModalBasis,
    check_file_signature,
    node_angles,
)

__all__ = ["ModalBasis", "BasisError", "node_angles", "check_file_signature", "UNREADABLE_ERRORS"]
