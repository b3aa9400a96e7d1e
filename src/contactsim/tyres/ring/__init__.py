"""Built-in in-plane ring tyres (unloaded and loaded) and their closed-form references.

``BUILTINS`` maps the tyre specs this subpackage provides to zero-argument-capable
builders; :func:`contactsim.resolve_model` looks them up.
"""

from ...basis import ModalBasis
from ._linear import (
    DEFAULT_CONTACT_HALF_ANGLE,
    build_ring,
    condensed_modes,
    condensed_stiffness,
    ring_angles,
    ring_residual,
)
from ._loaded import DEFAULT_LOADED_REFINE, RingLoadError, build_loaded_ring
from ._params import RingParams
from ._reference import harmonic_frequencies, harmonic_stiffness, inextensible_frequency

__all__ = [
    "RingParams",
    "build_ring",
    "build_loaded_ring",
    "RingLoadError",
    "DEFAULT_LOADED_REFINE",
    "ring_angles",
    "condensed_modes",
    "condensed_stiffness",
    "ring_residual",
    "DEFAULT_CONTACT_HALF_ANGLE",
    "inextensible_frequency",
    "harmonic_frequencies",
    "harmonic_stiffness",
    "BUILTINS",
    "BUILTIN_MAX_FREQUENCY_HZ",
    "builtin_ring",
    "builtin_ring_loaded",
]

#: Highest frequency the built-in ring tyres keep, Hz (the paper keeps modes to ~800 Hz).
#: All modes of a 0.8/4 deg grid include wavenumbers the M-ALE derivatives cannot
#: resolve: with them, sym(G1) is 54 % of G1 and the rolling ring goes unstable at
#: 95 km/h; up to 800 Hz (46 modes) it is 1.1 % and stable.
BUILTIN_MAX_FREQUENCY_HZ = 800.0


def builtin_ring() -> ModalBasis:
    """``builtin:ring``: unloaded ring, uniform 2 deg grid, modes up to 800 Hz."""
    return build_ring(max_frequency_hz=BUILTIN_MAX_FREQUENCY_HZ, name="builtin:ring")


def builtin_ring_loaded() -> ModalBasis:
    """``builtin:ring-loaded``: 2750 N, 200 kPa, 0.8/4 deg grid, modes up to 800 Hz."""
    return build_loaded_ring(max_frequency_hz=BUILTIN_MAX_FREQUENCY_HZ, name="builtin:ring-loaded")


#: Tyre specs provided here -> builder callable (no arguments: the built-in tyre).
BUILTINS = {"builtin:ring": builtin_ring, "builtin:ring-loaded": builtin_ring_loaded}
