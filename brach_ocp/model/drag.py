"""Drag laws r(v): the tangential drag deceleration R(v)/m of eq. (13), in m/s².

Each law is written once as a CasADi expression in the speed ``v`` and the coefficient ``c``
(paper eqs. (32)-(34)); its derivative ``r'(v)`` is obtained by automatic differentiation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as ca

DragExpression = Callable[[ca.SX, ca.SX], ca.SX]


@dataclass(frozen=True)
class DragLaw:
    """A drag deceleration law ``r(v; c)``.

    Parameters
    ----------
    name : str
        Identifier used in configs, caches and result files.
    expression : callable
        ``expression(v, c)`` returning a CasADi expression; written with CasADi operations so
        that it can be differentiated.
    """

    name: str
    expression: DragExpression

    @cached_property
    def function(self) -> ca.Function:
        """CasADi Function ``r(v, c)``."""
        v, c = ca.SX.sym("v"), ca.SX.sym("c")
        return ca.Function(f"r_{self.name}", [v, c], [self.expression(v, c)], ["v", "c"], ["r"])

    @cached_property
    def derivative(self) -> ca.Function:
        """CasADi Function ``r'(v, c) = dr/dv``, by automatic differentiation."""
        v, c = ca.SX.sym("v"), ca.SX.sym("c")
        dr = ca.jacobian(self.function(v, c), v)
        return ca.Function(f"dr_{self.name}", [v, c], [dr], ["v", "c"], ["dr_dv"])

    def __getstate__(self) -> dict:
        """Pickle the law, not its cached CasADi Functions (they are rebuilt on demand)."""
        return {"name": self.name, "expression": self.expression}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)

    def __call__(self, v, c):
        """Evaluate ``r(v; c)`` (numbers or CasADi symbols)."""
        return self.function(v, c)

    @property
    def vanishes_at_zero_coefficient(self) -> bool:
        """True if ``r(v; 0) = 0`` at a probe speed, so that ``c = 0`` means no drag."""
        return float(self.function(1.234, 0.0)) == 0.0


def _none(v, c):
    return 0 * v


def _constant(v, c):
    return c + 0 * v


def _linear(v, c):
    return c * v


def _quadratic(v, c):
    return c * v**2


DRAG_LAWS: dict[str, DragLaw] = {
    "none": DragLaw("none", _none),
    "constant": DragLaw("constant", _constant),  # eq. (32)
    "linear": DragLaw("linear", _linear),  # eq. (33)
    "quadratic": DragLaw("quadratic", _quadratic),  # eq. (34)
}


@lru_cache(maxsize=64)
def custom_drag_law(function: Callable, name: str = "custom") -> DragLaw:
    """Wrap a user function ``r(v)`` or ``r(v, c)`` written with CasADi operations.

    The same function always gives the same law, so solvers built for it are reused.

    Parameters
    ----------
    function : callable
        Either ``r(v)`` or ``r(v, c)``; it is probed with CasADi symbols.
    name : str
        Name of the law in results and caches.

    Returns
    -------
    DragLaw
    """
    v, c = ca.SX.sym("v"), ca.SX.sym("c")
    try:
        function(v, c)
        expression = function
    except TypeError:
        try:
            function(v)
        except Exception as error:
            raise TypeError(
                f"drag: expected a function r(v) or r(v, c) of CasADi symbols, got {function!r} "
                f"which failed with: {error}"
            ) from None
        expression = lambda v, c: function(v)  # noqa: E731
    _check_scalar(expression, function)
    return DragLaw(name, expression)


def _check_scalar(expression: DragExpression, function: Callable) -> None:
    """Raise unless ``expression`` gives one CasADi scalar for scalar symbols."""
    try:
        value = ca.SX(expression(ca.SX.sym("v"), ca.SX.sym("c")))
    except (TypeError, NotImplementedError, RuntimeError) as error:
        raise TypeError(
            f"drag: expected r(v) built from CasADi operations, got {function!r} "
            f"({type(error).__name__})"
        ) from None
    if value.shape != (1, 1):
        raise TypeError(
            f"drag: expected a scalar r(v), got shape {value.shape[0]}x{value.shape[1]}"
        )
