"""BLAS threads for the dense eigen-solve.

LAPACK's nonsymmetric eigensolver (``dgeev``: Hessenberg reduction and QR sweeps) gains
little from threads at the sizes of a tyre model (2N ~ 1200) and loses badly when the
cores are shared: measured on a 2-core machine under load, ``scipy.linalg.eig`` of the
shipped model's 1200 x 1200 companion matrix took 1.8 s of CPU on one OpenBLAS thread and
18 s of CPU (75 s wall) on two. :func:`eigen_blas_threads` limits the BLAS libraries loaded
in the process for the duration of a ``with`` block, through ``threadpoolctl`` when it is
installed and otherwise through the OpenBLAS ``*_set_num_threads`` entry points (Linux
``/proc/self/maps``); where neither is found it does nothing.

``CONTACTSIM_EIGEN_THREADS`` sets the count (default 1; 0 leaves BLAS alone).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
from collections.abc import Iterator

__all__ = ["eigen_blas_threads", "eigen_threads"]

_PREFIXES = ("scipy_openblas", "openblas")
_SUFFIXES = ("", "64_", "_64")
_HANDLES: list[tuple] | None = None


def eigen_threads() -> int:
    """BLAS threads for the eigen-solve: ``$CONTACTSIM_EIGEN_THREADS`` (default 1; 0 =
    leave the BLAS libraries as they are).

    Returns
    -------
    int
    """
    try:
        return max(0, int(os.environ.get("CONTACTSIM_EIGEN_THREADS", "1")))
    except ValueError:
        return 1


def _openblas_handles() -> list[tuple]:
    """(get, set) function pairs of the OpenBLAS libraries loaded in this process."""
    global _HANDLES
    if _HANDLES is not None:
        return _HANDLES
    handles = []
    try:
        with open("/proc/self/maps") as f:
            paths = sorted({ln.split()[-1] for ln in f if "openblas" in ln.lower() and "/" in ln})
    except OSError:
        paths = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        for p in _PREFIXES:
            pair = None
            for s in _SUFFIXES:
                get = getattr(lib, f"{p}_get_num_threads{s}", None)
                put = getattr(lib, f"{p}_set_num_threads{s}", None)
                if get is not None and put is not None:
                    get.restype = ctypes.c_int
                    put.argtypes = [ctypes.c_int]
                    pair = (get, put)
                    break
            if pair is not None:
                handles.append(pair)
                break
    _HANDLES = handles
    return handles


@contextlib.contextmanager
def eigen_blas_threads(n: int | None = None) -> Iterator[int]:
    """Limit the BLAS threads to ``n`` inside the block, then restore them.

    Parameters
    ----------
    n : int, optional
        Threads; default :func:`eigen_threads`. 0 leaves BLAS alone.

    Yields
    ------
    int
        How many BLAS libraries were limited (0 when none could be, 1 through
        threadpoolctl).
    """
    n = eigen_threads() if n is None else int(n)
    if n <= 0:
        yield 0
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        threadpool_limits = None
    if threadpool_limits is not None:
        with threadpool_limits(limits=n, user_api="blas"):
            yield 1
        return
    pairs = _openblas_handles()
    old = [get() for get, _ in pairs]
    try:
        for _, put in pairs:
            put(n)
        yield len(pairs)
    finally:
        for (_, put), k in zip(pairs, old, strict=True):
            put(k)
