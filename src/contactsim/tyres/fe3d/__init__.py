"""The built-in 3D finite-element tyre (FElupe): a 185/70 R14-class tyre without tread
pattern, inflated, loaded on a flat rigid road and linearised about the loaded state."""

from ._analysis import mode_table, patch_size, radial_family
from ._build import PAPER_NODE_ANGLES_DEG, FE3DConvergenceError, build_fe3d
from ._builtin import BUILTINS, load_builtin, model_from_basis
from ._cache import cache_dir, cached_build_fe3d
from ._geometry import REGIONS, TyreSection, revolve_angles, revolve_section, section_mesh
from ._materials import FibreNeoHooke, RubberLayer, TyreMaterials

__all__ = [
    "BUILTINS",
    "PAPER_NODE_ANGLES_DEG",
    "cache_dir",
    "cached_build_fe3d",
    "load_builtin",
    "mode_table",
    "model_from_basis",
    "patch_size",
    "radial_family",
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
