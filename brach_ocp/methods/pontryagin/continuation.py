"""Continuation in one parameter of the problem: a start for the generic indirect method.

Shooting converges only from near an extremal. Where no start is near, one parameter of the
problem (any of its model's, named by the ``continuation`` option) is moved from a value where
a start is known (``continuation_from``: the glide's drag coefficient ``c = 0``, whose
extremal is the frictionless cycloid, docs/model.md §6) to the problem's own value, each
extremal the start of the next, as the glide's own indirect method moves its drag from the
cycloid. Every step solves Pontryagin's
conditions of docs/model.md §5 on one system: the parameters are data of the built system
(:mod:`brach_ocp.methods.pontryagin.system`), so its scaled unknowns extrapolate linearly from
one step to the next.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import Solution, Status, failure

#: The continuation gives up when its step falls below this fraction of the whole path.
MIN_STEP = 1e-4
#: Largest number of shooting solves along one continuation (successes and failures).
MAX_CALLS = 60

#: One shooting solve: ``(problem, start, segments) -> Solution``.
Shoot = Callable[[OcpProblem, "Solution | np.ndarray", int], Solution]


@dataclass
class Path:
    """The accepted values of the parameter and their extremals."""

    values: list[float] = field(default_factory=list)
    solutions: list[Solution] = field(default_factory=list)
    calls: int = 0

    def accept(self, value: float, solution: Solution) -> None:
        """Record an extremal at ``value``."""
        self.values.append(value)
        self.solutions.append(solution)

    def predicted(self, value: float, segments: int) -> Solution | np.ndarray:
        """A start at ``value`` on ``segments``: the line through the scaled unknowns of the
        last two extremals where both are on ``segments``, else the last extremal itself."""
        last = self.solutions[-1]
        if len(self.values) < 2 or any(
            s.stats["segments"] != segments for s in self.solutions[-2:]
        ):
            return last
        (a, b) = self.values[-2:]
        w_a, w_b = (np.asarray(s.extras["w"], dtype=float) for s in self.solutions[-2:])
        return w_b + (value - b) / (b - a) * (w_b - w_a)


def _stalled(solution: Solution) -> bool:
    """True if Newton met its tolerance but the verified residual did not: the integration's
    own noise on segments too long for the sensitivity of the flight, which a shorter step in
    the parameter cannot lower (the glide's own continuation stalls alike)."""
    return "residual_norm" in solution.extras


def with_parameter(problem: OcpProblem, name: str, value: float) -> OcpProblem:
    """``problem`` with its parameter ``name`` set to ``value``.

    Raises
    ------
    ValueError
        If the model has no parameter ``name``.
    """
    if name not in problem.parameters:
        raise ValueError(
            f"option 'continuation' of method 'indirect': expected one of the model's "
            f"parameters {sorted(problem.parameters)}, got {name!r}"
        )
    return dataclasses.replace(problem, parameters={**problem.parameters, name: value})


def continued(
    problem: OcpProblem, name: str, first: Solution, shoot: Shoot, max_segments: int
) -> Solution:
    """Move the parameter ``name`` from the value of the extremal ``first`` to ``problem``'s.

    Each step starts from the extrapolation of the last two extremals (:class:`Path`),
    first on ``first``'s segments; its length doubles after a solved step and halves after a
    failed one, but a step that stalls on integration noise (:func:`_stalled`) is repeated on
    twice the segments, up to ``max_segments``. An extremal refused only on its final-time
    estimate (``stats["refused"] == "accuracy"``) is a root all the same, and a step of the
    path. The answer is the extremal at the problem's value, with
    ``stats["continuation"] = {"parameter", "from", "accepted", "calls"}`` (refused on its
    estimate, it is the caller's to refine); a continuation
    that stops (a step below :data:`MIN_STEP` of the path, or :data:`MAX_CALLS` solves, or a
    step that solves but does not verify) is ``NOT_CONVERGED`` (or that step's status), its
    message naming where it stopped and the last step's cause.
    """
    easy, target = float(first.problem.parameters[name]), float(problem.parameters[name])
    path, segments = Path(), int(first.stats["segments"])
    path.accept(easy, first)
    step, last = target - easy, first
    while path.values[-1] != target and path.calls < MAX_CALLS:
        done = path.values[-1]
        trial = target if abs(target - done) <= abs(step) else done + step
        start = path.predicted(trial, segments)
        last = shoot(with_parameter(problem, name, trial), start, segments)
        path.calls += 1
        if last.status is Status.SOLVED or last.stats.get("refused") == "accuracy":
            path.accept(trial, last)
            step *= 2
        elif last.status is not Status.NOT_CONVERGED:
            break
        elif _stalled(last) and 2 * segments <= max_segments:
            segments *= 2
        elif abs(step) > MIN_STEP * abs(target - easy):
            step /= 2
        else:
            break
    record = {"parameter": name, "from": easy, "accepted": path.values[1:], "calls": path.calls}
    if path.values[-1] == target:
        last.problem = problem
        last.stats["continuation"] = record
        return last
    message = (
        f"continuation in {name} from {easy:g} stopped at {name} = {path.values[-1]:g} of "
        f"{target:g} after {path.calls} solves: {last.message}"
    )
    status = Status.NOT_CONVERGED if last.status is Status.SOLVED else last.status
    return failure(problem, last.method, status, message, segments=segments, continuation=record)
