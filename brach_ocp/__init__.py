"""brach-ocp: the brachistochrone of a gliding aircraft in a resisting medium.

After Craifaleanu & Petre, "Influence of drag force upon the shortest time trajectory of an
aircraft", INCAS Bulletin 7(2), 2015.
"""

from brach_ocp import methods
from brach_ocp.api import solve
from brach_ocp.methods.pontryagin import solve_pontryagin
from brach_ocp.model import DRAG_LAWS, MODELS, DragLaw, Problem, custom_drag_law
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.ocp_problem import OcpProblem, PathConstraint
from brach_ocp.solution import Solution, Status
from brach_ocp.studies import Comparison, compare, load_config, run_study

__version__ = "0.1.0"
METHODS = methods.METHODS

__all__ = [
    "DRAG_LAWS",
    "METHODS",
    "MODELS",
    "Comparison",
    "DragLaw",
    "OcpProblem",
    "OptimalControlModel",
    "PathConstraint",
    "Problem",
    "Solution",
    "Status",
    "compare",
    "custom_drag_law",
    "load_config",
    "run_study",
    "solve",
    "solve_pontryagin",
]
