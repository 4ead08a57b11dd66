"""The method registry: names exist only at the edge; inside, methods are objects."""

from __future__ import annotations

from typing import Any, ClassVar, Protocol

from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution


class Method(Protocol):
    """What every solution method provides."""

    name: ClassVar[str]
    Options: ClassVar[type]

    def solve(self, problem: Problem, options: Any, initial_guess: Solution | None) -> Solution:
        """Solve ``problem`` with already-checked ``options``."""
        ...


METHODS: dict[str, Method] = {}


def register(method_class: type) -> type:
    """Class decorator: add one instance of ``method_class`` to :data:`METHODS`."""
    METHODS[method_class.name] = method_class()
    return method_class


def get_method(name: Any) -> Method:
    """The method registered under ``name``.

    Raises
    ------
    ValueError
        If no method has that name; the message lists the known ones.
    """
    if not isinstance(name, str) or name not in METHODS:
        raise ValueError(f"method: expected one of {sorted(METHODS)}, got {name!r}")
    return METHODS[name]
