"""The built-in 3D finite-element tyre (FElupe): a 185/70 R14-class tyre without tread
pattern, inflated, loaded on a flat rigid road and linearised about the loaded state.

Importing this package and loading the shipped reduced models need neither FElupe nor
pypardiso; building a tyre needs FElupe (``pip install 'contactsim[fe]'``), else
:class:`MissingExtraError`.
"""

from ._analysis import mode_table, patch_size, radial_family
from ._basis import PAPER_NODE_ANGLES_DEG
from ._build import build_fe3d
from ._builtin import BUILTINS, load_builtin, model_from_basis
from ._cache import cache_dir, cached_build_fe3d
from ._extras import MissingExtraError
from ._geometry import REGIONS, TyreSection, revolve_angles, revolve_section, section_mesh
from ._linalg import SlowSolverWarning
from ._materials import FibreNeoHooke, RubberLayer, TyreMaterials
from ._newton import FE3DConvergenceError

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
    "MissingExtraError",
    "SlowSolverWarning",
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
