"""Where Newton starts: a direct solution, a glide solution, or a user guess.

A start is turned into the scaled unknowns of a
:class:`~brach_ocp.methods.pontryagin.system.PontryaginSystem`:

* **samples** (named columns ``"t"`` (the independent variable), states, controls and
  ``"lambda_<state>"``, as in :attr:`brach_ocp.solution.Solution.samples`) are interpolated at
  ``s = 0`` and at the inner nodes; their last ``"t"`` is the duration of a free span;
* a **glide solution** without those columns (``x, y, v, t, slope`` and the multiplier ``lam``
  of (20)) is converted by :func:`costates_from_glide_solution` and read by the names of the
  problem's model (:func:`model_columns`: the graph form's ``y, v, slope`` over ``x - x0``);
* a **guess** ``{"duration": T, "lambda_<state>": λ(0) for every state, <control>: u(0)}`` is
  propagated through the segments to give the node values (without ``"duration"`` for a
  fixed span).
* **unknowns** (an array): the scaled unknowns of a solve on the same system (its
  ``extras["w"]``), or their extrapolation along a continuation
  (:mod:`brach_ocp.methods.pontryagin.continuation`), used as they are.

A fixed span is the problem's own (``OcpProblem.duration_bounds``), whatever the start says.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import casadi as ca
import numpy as np

from brach_ocp.cache import bounded_cache
from brach_ocp.methods.pontryagin.system import PontryaginSystem
from brach_ocp.model.glide import GLIDE_STATES
from brach_ocp.model.ocp import OptimalControlModel
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import INDEPENDENT, Solution


@bounded_cache
def _position_costates(model: OptimalControlModel) -> ca.Function:
    """``(z, θ, p_v, p) -> (p_x, p_y)`` from ``H = 0`` and ``∂H/∂θ = 0`` (docs/model.md §5).

    ``H = L + p_x f_x + p_y f_y + p_v f_v`` is linear in the costates, so the two conditions
    are a 2 × 2 linear system; its determinant is ``v²`` for the glide family.
    """
    sym = model.symbols
    p_v = ca.SX.sym("p_v")
    f, running, theta = sym["f"], sym["L"], sym["u"][0]
    z = model.states
    x, y, v = (z.index(name) for name in GLIDE_STATES)
    rows = ca.vertcat(f[x], f[y])
    matrix = ca.horzcat(rows, ca.jacobian(rows, theta)).T
    rhs = -ca.vertcat(running + p_v * f[v], ca.jacobian(running + p_v * f[v], theta))
    return ca.Function(
        "position_costates", [sym["z"], sym["u"], p_v, sym["p"]], [ca.solve(matrix, rhs)]
    )


def costates_from_glide_solution(solution: Solution) -> dict[str, np.ndarray]:
    """Time-form samples with costates from a glide-family solution that carries ``λ(x)``.

    The multiplier of (20) gives ``p_v = -λ v`` (docs/model.md §5); the path angle is
    ``θ = atan y'``; ``p_x`` and ``p_y`` then follow from ``H = 0`` (free final time, autonomous
    model) and ``∂H/∂θ = 0`` (interior control). For the glide these are
    ``p_x = -(1 + λ v r) / (v s)`` and ``p_y = -C`` of §4-§5.

    Parameters
    ----------
    solution : Solution
        A solution of a glide-family :class:`~brach_ocp.model.problem.Problem` with ``t, x, y,
        v, slope`` and ``lam`` on one grid.

    Returns
    -------
    dict
        Columns ``"t"``, ``x, y, v``, ``"theta"``, ``"slope"`` and ``"lambda_x"``,
        ``"lambda_y"``, ``"lambda_v"``.

    Raises
    ------
    ValueError
        If the solution has no multiplier or its columns differ in length.
    """
    if solution.lam is None or solution.x.size < 2:
        raise ValueError(f"start: the {solution.method} solution carries no λ(x) to start from")
    columns = {name: np.asarray(getattr(solution, name), dtype=float) for name in ("t", "x", "y")}
    columns |= {"v": np.asarray(solution.v, dtype=float)}
    slope, lam = np.asarray(solution.slope, dtype=float), np.asarray(solution.lam, dtype=float)
    if any(a.shape != slope.shape for a in (*columns.values(), lam)):
        raise ValueError(f"start: the {solution.method} solution's columns differ in length")
    model = solution.problem.time_model
    theta = np.arctan(slope)
    p_v = -lam * columns["v"]
    z = np.vstack([columns[name] for name in model.states])
    points = z.shape[1]
    position = _position_costates(model).map(points)(
        z, theta[None, :], p_v[None, :], np.repeat(solution.problem.parameters[:, None], points, 1)
    )
    position = np.array(position)
    return columns | {
        "theta": theta,
        "slope": slope,
        "lambda_x": position[0],
        "lambda_y": position[1],
        "lambda_v": p_v,
    }


def model_columns(columns: Mapping, model: OptimalControlModel) -> dict[str, np.ndarray]:
    """The time-form columns of :func:`costates_from_glide_solution` as samples of ``model``.

    Its states, controls and costates are read by name. A costate is the sensitivity of the
    remaining time to its state (docs/model.md §5), whatever the independent variable: the
    graph form's ``λ_y, λ_v`` at ``x`` are the time form's at the same point. A model in an
    independent variable other than the time (the graph form's ``x``) takes that column, from
    its start, as ``"t"``.
    """
    independent = model.independent.name
    names = [*model.states, *(f"lambda_{name}" for name in model.states), *model.controls]
    samples = {name: columns[name] for name in names if name in columns}
    s = columns[independent] if independent in columns else columns[INDEPENDENT]
    return samples | {INDEPENDENT: s - s[0]}


def start_samples(start: Solution | Mapping, model: OptimalControlModel) -> Mapping | None:
    """The named columns of ``start`` for ``model``, or None for a guess at ``s = 0``."""
    if isinstance(start, Solution):
        if any(name.startswith("lambda_") for name in start.samples):
            return start.samples
        return model_columns(costates_from_glide_solution(start), model)
    return start if "t" in start else None


def start_vector(
    system: PontryaginSystem, problem: OcpProblem, start: Solution | Mapping | np.ndarray
):
    """The scaled unknowns of ``system`` from ``start`` (see the module docstring).

    Raises
    ------
    ValueError
        If a column or guess entry the model needs is missing or not finite, or an array of
        unknowns has the wrong size or non-finite values.
    """
    if isinstance(start, np.ndarray):
        return _unknowns(system, start)
    samples = start_samples(start, system.model)
    if samples is None:
        return _propagated(system, problem, start)
    model = system.model
    t = _column(samples, INDEPENDENT)
    duration = _span(problem) if problem.fixed_span else float(t[-1] - t[0])
    nodes = t[0] + duration * np.arange(system.segments) / system.segments
    names = _w_names(model)
    values = np.vstack([np.interp(nodes, t, _column(samples, name)) for name in names])
    scaled = _scaled(system, problem, values, duration)
    return _pack(system, scaled["w"][:, 0], scaled["duration"], scaled["w"][:, 1:])


def _unknowns(system: PontryaginSystem, w: np.ndarray) -> np.ndarray:
    """``w`` as the unknowns of ``system``, checked."""
    w = np.asarray(w, dtype=float).ravel()
    if w.size != system.unknowns.size or not np.all(np.isfinite(w)):
        raise ValueError(
            f"start: expected {system.unknowns.size} finite unknowns, got {w.size} values"
        )
    return w


def _pack(system: PontryaginSystem, first: np.ndarray, duration: float, nodes: np.ndarray):
    """The unknowns from the scaled ``W(0)``, ``T̂`` and the scaled node values."""
    n_z = system.n_z
    return system.unknowns.pack(
        {
            "lam0": first[n_z : 2 * n_z, None],
            "u0": first[2 * n_z :, None],
            "duration": duration,
            "nodes": nodes,
        }
    )


def _w_names(model: OptimalControlModel) -> list[str]:
    """Column names of ``w = (z, λ, u)``."""
    return [*model.states, *(f"lambda_{name}" for name in model.states), *model.controls]


def _column(samples: Mapping, name: str) -> np.ndarray:
    if name not in samples:
        raise ValueError(f"start: expected a column {name!r}, got {sorted(samples)}")
    column = np.asarray(samples[name], dtype=float).ravel()
    if not np.all(np.isfinite(column)):
        raise ValueError(f"start: column {name!r} has non-finite values")
    return column


def _scaled(system: PontryaginSystem, problem: OcpProblem, w: np.ndarray, duration: float):
    """Scaled ``W`` (columns of ``w = (z, λ, u)``) and ``T̂`` at the problem's parameters."""
    scales = system.numeric_scales(problem.parameter_vector)
    offset = np.concatenate([scales["z_offset"], np.zeros(system.n_z), scales["u_offset"]])
    scale = np.concatenate([scales["z_scale"], scales["lam_scale"], scales["u_scale"]])
    return {
        "w": (w - offset[:, None]) / scale[:, None],
        "duration": duration / float(scales["s_scale"][0]),
    }


def _span(problem: OcpProblem) -> float:
    """The fixed span of ``problem``."""
    return float(problem.duration_bounds[0])


def _propagated(system: PontryaginSystem, problem: OcpProblem, guess: Mapping) -> np.ndarray:
    """Unknowns from a guess at ``s = 0``, the nodes by integrating segment by segment."""
    model = system.model
    entries = [*(f"lambda_{name}" for name in model.states), *model.controls]
    entries = entries if problem.fixed_span else ["duration", *entries]
    missing = [name for name in entries if name not in guess]
    if missing:
        raise ValueError(f"start: expected guess entries {missing}, got {sorted(guess)}")
    try:
        values = [float(guess[name]) for name in entries]
    except (TypeError, ValueError):
        values = [math.nan]
    if not all(math.isfinite(value) for value in values):
        raise ValueError(f"start: expected finite numbers in the guess, got {dict(guess)}")
    if problem.fixed_span:
        values = [_span(problem), *values]
    initial = [*model.states.pack(problem.initial), *values[1:]]
    scaled = _scaled(system, problem, np.array(initial)[:, None], values[0])
    state, nodes = scaled["w"][:, 0], []
    for k in range(system.segments - 1):
        q = np.concatenate([problem.parameter_vector, [scaled["duration"], k]])
        state = np.array(system.step(x0=state, p=q)["xf"]).ravel()
        nodes.append(state)
    node_values = np.array(nodes).T if nodes else np.zeros((system.n_w, 0))
    return _pack(system, scaled["w"][:, 0], scaled["duration"], node_values)
