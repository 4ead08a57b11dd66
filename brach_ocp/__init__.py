"""brach-ocp: the brachistochrone of a gliding aircraft in a resisting medium.

After Craifaleanu & Petre, "Influence of drag force upon the shortest time trajectory of an
aircraft", INCAS Bulletin 7(2), 2015.
"""

from brach_ocp import methods
from brach_ocp.api import solve
from brach_ocp.model import DRAG_LAWS, DragLaw, Problem, custom_drag_law
from brach_ocp.solution import Solution, Status

__version__ = "0.1.0"
METHODS = methods.METHODS

__all__ = [
    "DRAG_LAWS",
    "METHODS",
    "DragLaw",
    "Problem",
    "Solution",
    "Status",
    "custom_drag_law",
    "solve",
]
