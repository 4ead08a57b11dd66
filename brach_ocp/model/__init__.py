"""The model: problem data, drag laws, and the equations every method is built from."""

from brach_ocp.model import coulomb  # noqa: F401  (registers the "coulomb" family)
from brach_ocp.model.drag import DRAG_LAWS, DragLaw, custom_drag_law
from brach_ocp.model.families import MODELS
from brach_ocp.model.problem import Problem

__all__ = ["DRAG_LAWS", "MODELS", "DragLaw", "Problem", "custom_drag_law"]
