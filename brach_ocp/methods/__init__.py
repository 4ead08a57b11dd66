"""Solution methods; importing this package registers them all in :data:`METHODS`."""

from brach_ocp.methods import collocation  # noqa: F401  (registers)
from brach_ocp.methods.base import METHODS, get_method

__all__ = ["METHODS", "get_method"]
