"""Scaled optimal-control formulations of the glide model, shared by every direct method.

A form is a model of :mod:`brach_ocp.model.glide` (the time form itself, or the graph form
derived from it by the change of independent variable) on ``τ ∈ [0, 1]`` in dimensionless
variables: each state is ``(value - offset) / scale`` with the model's declared reference
magnitudes (docs/model.md §9), and the cost is in units of the time scale ``L / V``. Every
quantity then is of order one, which keeps Ipopt at a few iterations. The NLP parameters are
the model's named parameters, so one built solver serves every problem of the same model.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import casadi as ca
import numpy as np

from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.glide import graph_model
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.problem import Problem

#: Lower bound of the scaled speed ``v / V``: ``v`` stays strictly positive.
MIN_SCALED_SPEED = 1e-4
#: Largest slope ``|y'|`` the graph form may use; reaching it means a vertical tangent.
MAX_SLOPE = 50.0
#: Steepest initial slope taken from the cycloid guess.
_GUESS_SLOPE = 20.0
#: Lowest scaled speed taken from a guess.
_GUESS_MIN_SPEED = 0.05


def scaled_dynamics(model: OptimalControlModel, name: str) -> ca.Function:
    """``(X, U, T, p) -> (dX/dτ, dJ/dτ)`` of an autonomous ``model`` in scaled variables.

    With ``z = offset + scale X`` and ``s = s0 + S T τ`` (``S`` the scale of the independent
    variable, ``T`` the scaled span), ``dX/dτ = f S T / scale`` and ``dJ/dτ = L S T / t_ref``
    with ``t_ref`` the time scale: ``J`` is the flight time over ``L / V`` (docs/model.md §9).
    """
    states = ca.SX.sym("X", len(model.states))
    control, duration = ca.SX.sym("U", len(model.controls)), ca.SX.sym("T")
    p = model.parameters.symbol("p")
    refs = model.references(model.parameters.split(p))
    offsets = ca.vertcat(*(refs[n][0] for n in model.states))
    sizes = ca.vertcat(*(refs[n][1] for n in model.states))
    span = refs[model.independent.name][1] * duration
    rate, running = model.dynamics(0, offsets + sizes * states, control, p)
    return ca.Function(
        name,
        [states, control, duration, p],
        [rate * span / sizes, running * span / refs["t"][1]],
        ["X", "U", "T", "p"],
        ["dX", "dJ"],
    )


@dataclass(frozen=True)
class Form:
    """Base of the two formulations; see :class:`GraphForm` and :class:`TimeForm`."""

    time_model: OptimalControlModel
    name = "form"

    @property
    def model(self) -> OptimalControlModel:
        """The model this form transcribes."""
        raise NotImplementedError

    @property
    def state_names(self) -> tuple[str, ...]:
        """Names of the states."""
        return self.model.states.names

    @property
    def n_states(self) -> int:
        """Number of states."""
        return len(self.state_names)

    @cached_property
    def _dynamics(self) -> ca.Function:
        return scaled_dynamics(self.model, f"{self.name}_{self.time_model.name}")

    def dynamics(self) -> ca.Function:
        """Scaled dynamics ``(X, U, T, p) -> (dX/dτ, running cost)`` (:func:`scaled_dynamics`)."""
        return self._dynamics

    def unsupported(self, problem: Problem) -> str:
        """Why this form cannot represent ``problem`` (empty if it can)."""
        return ""

    @staticmethod
    def time_scale(problem: Problem) -> float:
        """``L / V``: the final time is ``J`` times this."""
        return problem.length / problem.speed_scale


@dataclass(frozen=True)
class GraphForm(Form):
    """The paper's graph form in ``x`` (section 3): states ``(y, v)``, control ``u = y'``."""

    name = "graph"

    @property
    def model(self) -> OptimalControlModel:
        """The model in ``x`` (:func:`~brach_ocp.model.glide.graph_model`)."""
        return graph_model(self.time_model)

    def unsupported(self, problem: Problem) -> str:
        """The graph form divides by ``v``: a start from rest needs ``form='time'``."""
        if problem.v0 <= MIN_SCALED_SPEED * problem.speed_scale:
            return (
                f"form 'graph': v0 = {problem.v0:g} m/s starts from rest with a vertical "
                "tangent, which y(x) cannot represent; use form='time'"
            )
        return ""

    def bounds(self, problem: Problem) -> dict[str, np.ndarray]:
        """Scaled state and control bounds, with the fixed end values."""
        speed, length = problem.speed_scale, problem.length
        return {
            "state_lower": np.array([-np.inf, MIN_SCALED_SPEED]),
            "state_upper": np.array([(problem.energy_height - problem.y0) / length, np.inf]),
            "initial": np.array([0.0, problem.v0 / speed]),
            "final": np.array([(problem.y1 - problem.y0) / length, np.nan]),
            "control": np.array([-MAX_SLOPE, MAX_SLOPE]),
            "duration": np.array([1.0, 1.0]),
        }

    def guess(self, problem: Problem, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Scaled states, controls and duration at ``τ`` from the frictionless cycloid."""
        x = problem.x0 + problem.length * tau
        cycloid = _cycloid_or_none(problem)
        sample = cycloid.sample(x) if cycloid is not None else chord_sample(problem, x)
        scaled_y = (sample["y"] - problem.y0) / problem.length
        scaled_v = np.maximum(sample["v"] / problem.speed_scale, _GUESS_MIN_SPEED)
        slope = np.clip(sample["slope"], -_GUESS_SLOPE, _GUESS_SLOPE)
        return np.vstack([scaled_y, scaled_v]), slope[None, :], 1.0

    def unscale(self, problem: Problem, tau, states, controls, duration) -> dict[str, np.ndarray]:
        """Physical ``x, y, v, slope`` from scaled values at ``τ``."""
        return {
            "x": problem.x0 + problem.length * tau,
            "y": problem.y0 + problem.length * states[0],
            "v": problem.speed_scale * states[1],
            "slope": controls[0],
        }


@dataclass(frozen=True)
class TimeForm(Form):
    """The time-domain form: states ``(x, y, v)``, control the path angle ``θ``, free ``T``."""

    name = "time"

    @property
    def model(self) -> OptimalControlModel:
        """The model itself."""
        return self.time_model

    def bounds(self, problem: Problem) -> dict[str, np.ndarray]:
        """Scaled state and control bounds, with the fixed end values."""
        speed, length = problem.speed_scale, problem.length
        top = (problem.energy_height - problem.y0) / length
        return {
            "state_lower": np.array([-np.inf, -np.inf, MIN_SCALED_SPEED]),
            "state_upper": np.array([np.inf, top, np.inf]),
            "initial": np.array([0.0, 0.0, problem.v0 / speed]),
            "final": np.array([1.0, (problem.y1 - problem.y0) / length, np.nan]),
            "control": np.array([-np.pi / 2, np.pi / 2]),
            "duration": np.array([1e-6, 1e6]),
        }

    def guess(self, problem: Problem, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """Scaled states, controls and duration at ``τ`` from the cycloid, uniform in ``φ``."""
        cycloid = _cycloid_or_none(problem)
        if cycloid is None:
            return self._chord_guess(problem, tau)
        point = cycloid.at_phi(cycloid.phi0 + tau * (cycloid.phi1 - cycloid.phi0))
        speed, length = problem.speed_scale, problem.length
        x = (point["x"] - problem.x0) / length
        y = (point["y"] - problem.y0) / length
        v = np.maximum(point["v"] / speed, _GUESS_MIN_SPEED)
        theta = point["theta"]
        return np.vstack([x, y, v]), theta[None, :], cycloid.final_time / self.time_scale(problem)

    def _chord_guess(self, problem: Problem, tau: np.ndarray):
        """The straight chord at the frictionless speed, where no cycloid could be found."""
        sample = chord_sample(problem, problem.x0 + problem.length * tau)
        theta = np.full_like(tau, np.arctan(sample["slope"][0]))
        speed = np.maximum(sample["v"] / problem.speed_scale, _GUESS_MIN_SPEED)
        chord = np.hypot(problem.length, problem.y1 - problem.y0) / problem.length
        states = np.vstack([tau, (sample["y"] - problem.y0) / problem.length, speed])
        return states, theta[None, :], chord / np.mean(speed)

    def unscale(self, problem: Problem, tau, states, controls, duration) -> dict[str, np.ndarray]:
        """Physical ``x, y, v, slope, t, theta`` from scaled values at ``τ``."""
        return {
            "x": problem.x0 + problem.length * states[0],
            "y": problem.y0 + problem.length * states[1],
            "v": problem.speed_scale * states[2],
            "slope": np.tan(controls[0]),
            "theta": controls[0],
            "t": duration * self.time_scale(problem) * tau,
        }


def _cycloid_or_none(problem: Problem):
    """The frictionless cycloid, or None where its equations have no usable root.

    It depends on the geometry only (not on the drag), so a sweep in ``c`` solves it once.
    """
    return _geometry_cycloid(problem.x0, problem.y0, problem.x1, problem.y1, problem.v0, problem.g)


@lru_cache(maxsize=256)
def _geometry_cycloid(x0: float, y0: float, x1: float, y1: float, v0: float, g: float):
    try:
        return solve_cycloid(Problem(x0=x0, y0=y0, x1=x1, y1=y1, v0=v0, g=g, drag="none"))
    except ValueError:
        return None


def chord_sample(problem: Problem, x: np.ndarray) -> dict[str, np.ndarray]:
    """The straight chord ``P0 P1`` with the frictionless speed of energy (3)."""
    slope = (problem.y1 - problem.y0) / problem.length
    y = problem.y0 + slope * (x - problem.x0)
    speed = np.sqrt(np.maximum(problem.v0**2 + 2 * problem.g * (problem.y0 - y), 0.0))
    return {"y": y, "v": speed, "slope": np.full_like(x, slope)}


FORMS: dict[str, type[Form]] = {"graph": GraphForm, "time": TimeForm}


#: Steepest chord ``|y1 - y0| / (x1 - x0)`` for which ``form="auto"`` tries the graph form first.
AUTO_GRAPH_MAX_CHORD_SLOPE = 2.0


def preferred_forms(problem: Problem, form: str) -> tuple[str, ...]:
    """Forms to try in order: the requested one, or for ``"auto"`` the better suited first.

    The graph form cannot start from rest; a steep chord hints at a near-vertical path, for
    which the time form goes first.
    """
    if form != "auto":
        return (form,)
    if GraphForm(problem.time_model).unsupported(problem):
        return ("time",)
    steep = abs(problem.y1 - problem.y0) > AUTO_GRAPH_MAX_CHORD_SLOPE * problem.length
    return ("time", "graph") if steep else ("graph", "time")
