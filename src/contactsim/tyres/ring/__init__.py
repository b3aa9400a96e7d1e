"""Built-in in-plane ring tyres (unloaded and loaded) and their closed-form references.

``BUILTINS`` maps the tyre specs this subpackage provides to zero-argument-capable
builders; :func:`contactsim.tyres.resolve` looks them up.
"""

from ._linear import DEFAULT_CONTACT_HALF_ANGLE, build_ring, condensed_modes, ring_angles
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
    "DEFAULT_CONTACT_HALF_ANGLE",
    "inextensible_frequency",
    "harmonic_frequencies",
    "harmonic_stiffness",
    "BUILTINS",
]

#: Tyre specs provided here -> builder callable (defaults give the built-in tyre).
BUILTINS = {"builtin:ring": build_ring, "builtin:ring-loaded": build_loaded_ring}
