"""The exceptions that file libraries (h5py, numpy's npz/zip, lzma, zlib, text parsing)
raise for a file that is not what it claims to be: a leaf module, so the readers of
bases (``basis/``) and of roads (``roads/``), which know nothing of each other, share one
list."""

import lzma
import zipfile
import zlib

__all__ = ["UNREADABLE_ERRORS"]

#: Exceptions of the file libraries that mean "this file is not what it claims to be".
UNREADABLE_ERRORS = (
    OSError,
    RuntimeError,  # h5py on a corrupted internal structure
    EOFError,
    KeyError,
    IndexError,
    TypeError,
    ValueError,
    UnicodeError,
    zipfile.BadZipFile,
    lzma.LZMAError,
    zlib.error,
)
