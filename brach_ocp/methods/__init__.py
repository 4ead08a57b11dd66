"""Solution methods; importing this package registers them all in :data:`METHODS`."""

from brach_ocp.methods import (  # noqa: F401  (each module registers its method)
    analytic,
    collocation,
    indirect,
    multiple_shooting,
    spline,
)
from brach_ocp.methods.base import METHODS, get_method

__all__ = ["METHODS", "get_method"]
