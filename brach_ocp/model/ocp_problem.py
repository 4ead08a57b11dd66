"""A problem of any :class:`~brach_ocp.model.ocp.OptimalControlModel`: data, ends and limits.

Minimum of ``∫ L ds`` from fixed initial states to final states that are fixed or free, with
bounds on states and controls and path constraints ``lower <= c(s, z, u, p) <= upper``
(docs/model.md §2 and §12). The span of the independent variable ``s`` (from ``s = 0``) is free
within bounds, or fixed: the glide's graph form flies the fixed span ``x1 - x0`` (§3).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from brach_ocp.model.checks import bound_pair, mapping, real_number, shown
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

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise TypeError(f"path constraint: expected a non-empty name, got {shown(self.name)}")
        where = f"path constraint {self.name}"
        if not callable(self.expression):
            value = shown(self.expression)
            raise TypeError(f"{where}: expression: expected a function (s, z, u, p), got {value}")
        lower = real_number(f"{where}: lower", self.lower, infinite=True)
        upper = real_number(f"{where}: upper", self.upper, infinite=True)
        if not lower <= upper:
            raise ValueError(f"{where}: expected lower <= upper, got ({lower:g}, {upper:g})")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)


def _checked_values(what: str, values: Any, allowed: tuple[str, ...]) -> dict:
    """Finite floats keyed by names among ``allowed``; the error names the first bad entry."""
    checked = {}
    for name, value in mapping(what, values, "name -> number").items():
        if name not in allowed:
            raise ValueError(f"{what}: expected names among {list(allowed)}, got {name!r}")
        checked[name] = real_number(f"{what}.{name}", value)
    return checked


def _checked_bounds(what: str, bounds: Any, allowed: tuple[str, ...]) -> dict:
    """``(lower, upper)`` pairs with ``lower <= upper`` keyed by names among ``allowed``."""
    checked = {}
    for name, pair in mapping(what, bounds, "name -> (lower, upper)").items():
        if name not in allowed:
            raise ValueError(f"{what}: expected names among {list(allowed)}, got {name!r}")
        checked[name] = bound_pair(f"{what}.{name}", pair)
    return checked


class EndOutsideBoundsError(ValueError):
    """A fixed initial or final state outside its state bounds.

    Attributes
    ----------
    end : str
        ``"initial"`` or ``"final"``.
    state : str
        The state's name.
    value, lower, upper : float
        The fixed value and the bounds it lies outside.
    """

    def __init__(self, end: str, state: str, value: float, lower: float, upper: float) -> None:
        super().__init__(
            f"{end}.{state}: expected a value within state_bounds.{state} = "
            f"[{lower:g}, {upper:g}], got {value:g}"
        )
        self.end, self.state, self.value, self.lower, self.upper = end, state, value, lower, upper


def _check_within(what: str, values: dict, bounds: dict) -> None:
    """Raise :class:`EndOutsideBoundsError` unless each value lies within its state bounds."""
    for name, value in values.items():
        lower, upper = bounds.get(name, (-math.inf, math.inf))
        if not lower <= value <= upper:
            raise EndOutsideBoundsError(what, name, value, lower, upper)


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
    free_initial : tuple of str
        States free at the start: their values in ``initial`` are only first guesses, and
        they range over their ``state_bounds`` (transversality ``λ(0) = 0``, docs/model.md §5).
    state_bounds, control_bounds : mapping
        ``{name: (lower, upper)}``; unnamed variables are unbounded.
    path_constraints : tuple of PathConstraint
        Constraints along the path.
    duration_bounds : tuple
        Bounds ``(lower, upper)`` of the span of the independent variable (its final value,
        from ``s = 0``): free within them for ``0 <= lower < upper``, fixed to ``lower`` for
        ``0 < lower == upper`` (:attr:`fixed_span`; the graph form's ``x1 - x0``,
        docs/model.md §3).
    duration_guess : float, optional
        A first guess of that span; by default the fixed span, or 1 for a free one.
    guess : callable, optional
        ``guess(tau) -> {name: values}``: physical values of every state and control at the
        points ``tau`` in ``[0, 1]`` (the fraction of the span), the first guess of the direct
        methods in place of the straight line between the ends
        (:func:`~brach_ocp.methods.ocp_common.first_guess`); the span's guess stays
        ``duration_guess``.

    Notes
    -----
    A solution's ``final_time`` is the final value of the time: the span for a model in its
    own independent variable, the optimal cost ``∫ L ds`` for a model derived by
    :meth:`~brach_ocp.model.ocp.OptimalControlModel.change_independent` from a minimum-time
    model (``L = dt/ds``, docs/model.md §3). A model derived from any other cost is refused:
    its time is neither.
    """

    model: OptimalControlModel
    parameters: Mapping[str, float]
    initial: Mapping[str, float]
    final: Mapping[str, float]
    state_bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    control_bounds: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    path_constraints: tuple[PathConstraint, ...] = ()
    duration_bounds: tuple[float, float] = (0.0, math.inf)
    duration_guess: float | None = None
    free_initial: tuple[str, ...] = ()
    guess: Callable[[np.ndarray], Mapping[str, np.ndarray]] | None = None

    def __post_init__(self) -> None:
        model = self.model
        if not isinstance(model, OptimalControlModel):
            raise TypeError(f"model: expected an OptimalControlModel, got {shown(model)}")
        try:
            self._check()
        except (TypeError, ValueError) as error:
            named = str(error).startswith(f"model {model.name}: ")
            where = "" if named else f"problem of model {model.name}: "
            error.args = (where + str(error),)  # the same error (and type), named
            raise error from error.__cause__

    def _check(self) -> None:
        """Check and normalise every field (the error names the field)."""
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
        final = _checked_values("final", self.final, model.states.names)
        unknown = [name for name in self.free_initial if name not in model.states]
        if not isinstance(self.free_initial, tuple) or unknown:
            raise ValueError(
                f"free_initial: expected a tuple of names among {list(model.states.names)}, "
                f"got {shown(self.free_initial)}"
            )
        for what, names in (("state_bounds", model.states), ("control_bounds", model.controls)):
            object.__setattr__(self, what, _checked_bounds(what, getattr(self, what), names.names))
        _check_within("initial", initial, self.state_bounds)
        _check_within("final", final, self.state_bounds)
        object.__setattr__(self, "parameters", parameters)
        object.__setattr__(self, "initial", initial)
        object.__setattr__(self, "final", final)
        self._check_path_constraints()
        self._check_span()
        self._check_time()
        if self.guess is not None and not callable(self.guess):
            raise TypeError(f"guess: expected a function of tau, got {shown(self.guess)}")

    def _check_span(self) -> None:
        """The span's bounds (free, or fixed to a positive value) and its guess within them."""
        low, high = bound_pair("duration_bounds", self.duration_bounds)
        if not (0 <= low < high or 0 < low == high):
            raise ValueError(
                "duration_bounds: expected 0 <= lower < upper (free span) or 0 < lower == upper "
                f"(fixed span), got ({low}, {high})"
            )
        object.__setattr__(self, "duration_bounds", (low, high))
        default = low if low == high else 1.0
        given = default if self.duration_guess is None else self.duration_guess
        guess = real_number("duration_guess", given)
        if not low <= guess <= high:
            raise ValueError(f"duration_guess: expected a value in [{low}, {high}], got {guess}")
        object.__setattr__(self, "duration_guess", guess)

    def _check_time(self) -> None:
        """A derived model's time is its cost only if the original minimises time (Notes)."""
        original = self.model.original
        if original is not self.model and not original.minimum_time:
            raise ValueError(
                f"model: expected a model in its own independent variable or one derived from "
                f"a minimum-time model, got one derived from {original.name!r} (cost not 1)"
            )

    def _check_path_constraints(self) -> None:
        """Each a :class:`PathConstraint`, named once, one scalar of the model's symbols."""
        constraints = self.path_constraints
        if not isinstance(constraints, tuple | list):
            value = shown(constraints)
            raise TypeError(f"path_constraints: expected a tuple of PathConstraint, got {value}")
        names = []
        for constraint in constraints:
            if not isinstance(constraint, PathConstraint):
                value = shown(constraint)
                raise TypeError(f"path_constraints: expected PathConstraint items, got {value}")
            if constraint.name in names:
                twice = constraint.name
                raise ValueError(f"path_constraints: expected distinct names, got {twice!r} twice")
            names.append(constraint.name)
            self.model.checked_expression(
                f"path constraint {constraint.name}", constraint.expression
            )
        object.__setattr__(self, "path_constraints", tuple(constraints))

    def with_parameters(self, values: Mapping[str, float]) -> OcpProblem:
        """This problem with the parameters ``values`` changed (the others kept): a sweep's
        next step. Only the new values are checked; the rest was checked with this problem.

        Raises
        ------
        ValueError
            If a name is not a parameter of the model or a value is not a finite number.
        """
        checked = _checked_values("parameters", values, self.model.parameters.names)
        changed = copy.copy(self)
        object.__setattr__(changed, "parameters", {**self.parameters, **checked})
        return changed

    @property
    def parameter_vector(self) -> np.ndarray:
        """The parameters stacked in the model's named layout."""
        return self.model.parameters.pack(self.parameters)

    @property
    def fixed_span(self) -> bool:
        """True if the span of the independent variable is fixed (``lower == upper``)."""
        low, high = self.duration_bounds
        return low == high

    @property
    def free_final_states(self) -> tuple[str, ...]:
        """States whose final value is free."""
        return tuple(name for name in self.model.states if name not in self.final)
