"""The shipped default FE tyres (package data) behind ``builtin:fe3d`` and
``builtin:fe3d-unloaded``.

``contactsim/data/fe3d_2750N.h5`` holds the reduced ``RollingModel`` of the default loaded
tyre (2750 N, 200 kPa, 0.8/4 deg mesh, 600 modes) and ``fe3d_unloaded.h5`` the inflated,
unloaded one. Reading them needs :mod:`contactsim.rolling`, which this package does not
import: :func:`contactsim.resolve_model` (``contactsim._models``) loads them, and builds and
caches the tyre with :func:`contactsim.tyres.fe3d.cached_build_fe3d` when a file is missing
(a trimmed install).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["DEFAULT_BUILDS", "SHIPPED", "data_path"]

#: build_fe3d parameters of the shipped files.
DEFAULT_BUILDS = {
    "fe3d_2750N.h5": {"load_N": 2750.0, "pressure_Pa": 2.0e5, "n_modes": 600},
    "fe3d_unloaded.h5": {"load_N": 0.0, "pressure_Pa": 2.0e5, "n_modes": 600},
}

#: Tyre specs provided by this subpackage -> shipped file (a key of DEFAULT_BUILDS).
SHIPPED = {"builtin:fe3d": "fe3d_2750N.h5", "builtin:fe3d-unloaded": "fe3d_unloaded.h5"}


def data_path(name: str) -> Path:
    """Path of a package data file (it may not exist)."""
    return Path(str(resources.files("contactsim") / "data" / name))
