"""A problem of any :class:`~brach_ocp.model.ocp.OptimalControlModel`: data, ends and limits.

Minimum of ``∫ L ds`` from fixed initial states to final states that are fixed or free, with
bounds on states and controls and path constraints ``lower <= c(s, z, u, p) <= upper``
(docs/model.md §2 and §12). The final value of the independent variable is free.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brach_ocp.model.ocp import OptimalControlModel


@dataclass(frozen=True)
class PathConstraint:
    """``lower <= expression(s, z, u, p) <= upper`` along the whole path.

    ``expression`` takes the independent variable and dicts of state, control and parameter
    symbols, like the model's rates.
    """

    name: str
    expression: Callable[[Any, dict, dict, dict], Any]
    lower: float = -math.inf
    upper: float = math.inf


def _checked_values(what: str, values: Mapping[str, Any], allowed: tuple[str, ...]) -> dict:
    """Finite floats keyed by names among ``allowed``; the error names the first bad entry."""
    checked = {}
    for name, value in dict(values).items():
        if name not in allowed:
            raise ValueError(f"{what}: expected names among {list(allowed)}, got {name!r}")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
            raise TypeError(f"{what}.{name}: expected a real number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"{what}.{name}: expected a finite number, got {value!r}")
        checked[name] = float(value)
    return checked


def _checked_bounds(what: str, bounds: Mapping[str, Any], allowed: tuple[str, ...]) -> dict:
    """``(lower, upper)`` pairs with ``lower <= upper`` keyed by names among ``allowed``."""
    checked = {}
    for name, pair in dict(bounds).items():
        if name not in allowed:
            raise ValueError(f"{what}: expected names among {list(allowed)}, got {name!r}")
        lower, upper = (float(v) for v in pair)
        if not lower <= upper:
            raise ValueError(f"{what}.{name}: expected lower <= upper, got ({lower}, {upper})")
        checked[name] = (lower, upper)
    return checked


@dataclass(frozen=True, eq=False)
class OcpProblem:
    """One minimum problem of ``model``.

    Parameters
    ----------
    model : OptimalControlModel
        The model (its dynamics and running cost).
    parameters : mapping
        A value for every parameter of the model.
    initial : mapping
        Fixed initial states (every state the model has).
    final : mapping
        Fixed final states; a state not named here is free at the end (transversality
        ``λ(s_f) = 0`` in the indirect method).
    state_bounds, control_bounds : mapping
        ``{name: (lower, upper)}``; unnamed variables are unbounded.
    path_constraints : tuple of PathConstraint
        Constraints along the path.
    duration_bounds : tuple
        Bounds of the free final value of the independent variable (its span).
    duration_guess : float
        A first guess of that span.
    """

    model: OptimalControlModel
    parameters: Mapping[str, float]
    initial: Mapping[str, float]
    final: Mapping[str, float]
    state_bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    control_bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    path_constraints: tuple[PathConstraint, ...] = ()
    duration_bounds: tuple[float, float] = (0.0, math.inf)
    duration_guess: float = 1.0

    def __post_init__(self) -> None:
        model = self.model
        parameters = _checked_values("parameters", self.parameters, model.parameters.names)
        missing = [name for name in model.parameters if name not in parameters]
        if missing:
            raise ValueError(f"parameters: expected a value for each of {missing}, got none")
        initial = _checked_values("initial", self.initial, model.states.names)
        if set(initial) != set(model.states.names):
            raise ValueError(
                f"initial: expected a value for every state {list(model.states.names)}, "
                f"got {sorted(initial)}"
            )
        object.__setattr__(self, "parameters", parameters)
        object.__setattr__(self, "initial", initial)
        object.__setattr__(self, "final", _checked_values("final", self.final, model.states.names))
        for what, names in (("state_bounds", model.states), ("control_bounds", model.controls)):
            object.__setattr__(self, what, _checked_bounds(what, getattr(self, what), names.names))
        low, high = (float(v) for v in self.duration_bounds)
        if not 0 <= low < high:
            raise ValueError(f"duration_bounds: expected 0 <= lower < upper, got ({low}, {high})")
        if not low <= self.duration_guess <= high:
            raise ValueError(
                f"duration_guess: expected a value in [{low}, {high}], got {self.duration_guess}"
            )

    @property
    def parameter_vector(self) -> np.ndarray:
        """The parameters stacked in the model's named layout."""
        return self.model.parameters.pack(self.parameters)

    @property
    def free_final_states(self) -> tuple[str, ...]:
        """States whose final value is free."""
        return tuple(name for name in self.model.states if name not in self.final)
