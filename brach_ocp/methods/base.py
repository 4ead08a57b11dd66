"""The method registry: names exist only at the edge; inside, methods are objects."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Literal, Protocol

from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution


@dataclass(frozen=True)
class Capabilities:
    """What a method is and can do; callers ask these, never a method's name.

    Attributes
    ----------
    kind : {"direct", "indirect", "closed_form", "approximate"}
        A transcription solved by Ipopt, shooting of the optimality conditions, the exact
        cycloid, or the paper's spline approximation (section 4).
    frictionless_only : bool
        Solves only problems without drag or friction.
    costates : bool
        Its solutions carry the multiplier ``λ`` (docs/model.md §5).
    """

    kind: Literal["direct", "indirect", "closed_form", "approximate"]
    frictionless_only: bool = False
    costates: bool = True


class Method(Protocol):
    """What every solution method provides."""

    name: ClassVar[str]
    Options: ClassVar[type]
    capabilities: ClassVar[Capabilities]

    def solve(self, problem: Problem, options: Any, initial_guess: Solution | None) -> Solution:
        """Solve ``problem`` with already-checked ``options``."""
        ...


METHODS: dict[str, Method] = {}


def register(method_class: type) -> type:
    """Class decorator: add one instance of ``method_class`` to :data:`METHODS`."""
    METHODS[method_class.name] = method_class()
    return method_class


def method_names(**wanted: Any) -> tuple[str, ...]:
    """Names of the registered methods whose capabilities have the ``wanted`` values."""
    return tuple(
        name
        for name, method in METHODS.items()
        if all(getattr(method.capabilities, key) == value for key, value in wanted.items())
    )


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
