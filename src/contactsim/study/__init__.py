"""The paper study: runs, metrics, verdicts and reports (figures drawn by ``contactsim.viz``).

:func:`run_paper_study` reproduces Figs. 3, 4, 6, 7 and the contact-force conclusions of
the paper for an unloaded and a loaded tyre (see ``contactsim.study._report``);
:func:`viewer_inputs` computes what the Rerun viewer draws but does not compute (Campbell
data, road heights under the patch).
"""

from ._config import PAPER_NODES, PAPER_PAIRS, PAPER_SPIN, StudyConfig
from ._metrics import contact_metrics, eigen_metrics, green_metrics, speed_metrics
from ._nodes import select_paper_nodes
from ._report import run_paper_study
from ._runner import truncate_modes
from ._verdicts import Verdict, assess
from ._viewer import campbell_data, road_strip, viewer_inputs

__all__ = [
    "PAPER_NODES",
    "PAPER_PAIRS",
    "PAPER_SPIN",
    "StudyConfig",
    "Verdict",
    "assess",
    "campbell_data",
    "contact_metrics",
    "eigen_metrics",
    "green_metrics",
    "road_strip",
    "run_paper_study",
    "select_paper_nodes",
    "speed_metrics",
    "truncate_modes",
    "viewer_inputs",
]
