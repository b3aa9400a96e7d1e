"""The built-in 3D finite-element tyre (FElupe): a 185/70 R14-class tyre without tread
pattern, inflated, loaded on a flat rigid road and linearised about the loaded state."""

from ._build import FE3DConvergenceError, build_fe3d
from ._geometry import REGIONS, TyreSection, revolve_angles, revolve_section, section_mesh
from ._materials import FibreNeoHooke, RubberLayer, TyreMaterials

__all__ = [
    "FE3DConvergenceError",
    "FibreNeoHooke",
    "REGIONS",
    "RubberLayer",
    "TyreMaterials",
    "TyreSection",
    "build_fe3d",
    "revolve_angles",
    "revolve_section",
    "section_mesh",
]
