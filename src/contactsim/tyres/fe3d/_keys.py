"""Canonical parameter signatures and cache keys of FE tyre builds.

The signature of the static-solve parameters keys a static checkpoint (and must match on
restore); the cache key hashes the builder, all its parameters and the contactsim and
FElupe versions. Both normalise numbers (``4`` and ``4.0`` are the same parameter) and
objects with ``as_dict`` (sections, materials).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from ..._version import __version__

__all__ = ["STATIC_EXCLUDED", "cache_key", "static_signature"]

#: Parameters that do not change the static state (eigen stage only).
STATIC_EXCLUDED = ("n_modes", "max_frequency_hz")


def _canonical(params: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in sorted(params.items()):
        if isinstance(v, tuple):
            v = list(v)
        if hasattr(v, "as_dict"):
            v = v.as_dict()
        if isinstance(v, int | float) and not isinstance(v, bool):
            v = float(v)  # 4 and 4.0 are the same parameter (and NaN/Inf do not crash)
        out[k] = v
    return out


def static_signature(params: dict[str, Any]) -> str:
    """Canonical JSON of the static-solve parameters (``params`` without the mode count and
    cut-off): what a static checkpoint is keyed by and must match on restore.

    Parameters
    ----------
    params : dict
        Build parameters (loads N, pressure Pa, spacings deg, section, materials, ...).

    Returns
    -------
    str
        Sorted-key JSON.
    """
    static = {k: v for k, v in params.items() if k not in STATIC_EXCLUDED}
    return json.dumps(_canonical(static), sort_keys=True, default=str)


def _felupe_version() -> str:
    """FElupe's version without importing it when missing ("none")."""
    from importlib import metadata

    try:
        return metadata.version("felupe")
    except metadata.PackageNotFoundError:
        return "none"


def cache_key(builder: str, params: dict[str, Any]) -> str:
    """Hex digest of the builder name, its parameters and the package/FElupe versions.

    Parameters
    ----------
    builder : str
        Builder name (``"fe3d"``, ``"fe3d-static"``).
    params : dict
        Its parameters.

    Returns
    -------
    str
        24 hex digits.
    """
    blob = json.dumps(
        {
            "builder": builder,
            "params": _canonical(params),
            "contactsim": __version__,
            "felupe": _felupe_version(),
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:24]
