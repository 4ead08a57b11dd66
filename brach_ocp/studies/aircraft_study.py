"""Aircraft studies from YAML: load and check a config, solve, write tables, a report, figures.

An aircraft config has a top-level ``aircraft:`` key (that is how it is told from a glide
config)::

    title: Bryson's minimum time to climb
    aircraft: bryson                      # or: sailplane
    problem: {h_final_km: 19.99488, mach_final: 1.0, alpha_max_deg: 20}
    methods: {collocation: {intervals: 40, accuracy: 1.0e-6}}
    output: results/min_time_climb

Units: a key ending in ``_deg`` is in degrees, ``_km`` in kilometres, ``_m`` in metres,
``_kg`` in kilograms; speeds are in m/s, gravity in m/s². The physics is docs/model.md §12;
the cases are described in docs/aircraft.md.
"""

from __future__ import annotations

import csv
import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from brach_ocp.aircraft.climb import min_time_climb_problem
from brach_ocp.aircraft.dynamics import (
    dynamic_pressure_constraint,
    flight_condition,
    load_factor_constraint,
    specific_energy,
)
from brach_ocp.aircraft.glider import sailplane_glide_problem
from brach_ocp.methods.ocp_api import OCP_METHODS, ocp_options, solve_ocp
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import Solution
from brach_ocp.studies.compare import cubic_interp
from brach_ocp.studies.config_yaml import load_yaml, read_config_text
from brach_ocp.studies.signals import raise_if_interrupted

_TOP_KEYS = ("title", "aircraft", "problem", "methods", "output")
_KM, _DEG = 1000.0, math.pi / 180.0

#: Per aircraft: ``{config key: (keyword of the problem factory, factor to SI)}``.
_PROBLEM_KEYS: dict[str, dict[str, tuple[str, float]]] = {
    "bryson": {
        "h_initial_m": ("initial_height", 1.0),
        "mach_initial": ("initial_mach", 1.0),
        "mass_initial_kg": ("initial_mass", 1.0),
        "h_final_km": ("final_height", _KM),
        "mach_final": ("final_mach", 1.0),
        "alpha_max_deg": ("alpha_max", _DEG),
        "gravity": ("gravity", 1.0),
    },
    "sailplane": {
        "start_km": ("start", _KM),
        "target_km": ("target", _KM),
        "speed": ("speed", 1.0),
        "final_speed": ("final_speed", 1.0),
        "mass_kg": ("mass", 1.0),
    },
}
#: Path-constraint keys of every aircraft: ``{config key: (lowest, highest allowed, factor to
#: SI)}``; the load factor ``n = L / (m g)`` is dimensionless, ``q`` in kPa (docs/aircraft.md §5).
_PATH_KEYS: dict[str, tuple[float, float, float]] = {
    "load_factor_min": (-20.0, 20.0, 1.0),
    "load_factor_max": (-20.0, 20.0, 1.0),
    "dynamic_pressure_max_kpa": (1e-3, 1e4, _KM),
}
_FACTORIES: dict[str, Callable[..., OcpProblem]] = {
    "bryson": min_time_climb_problem,
    "sailplane": sailplane_glide_problem,
}


@dataclass(frozen=True)
class AircraftStudyConfig:
    """A checked aircraft config: the problem built, the methods' options checked."""

    path: Path
    title: str
    aircraft: str
    problem: OcpProblem
    methods: dict[str, dict[str, Any]]
    output: Path


def is_aircraft_config(data: Any) -> bool:
    """True for a parsed YAML mapping with a top-level ``aircraft`` key."""
    return isinstance(data, dict) and "aircraft" in data


def _error(path: Path, key: str, value: Any, allowed: str) -> ValueError:
    return ValueError(f"{path}: {key} = {value!r}: expected {allowed}")


def _number(path: Path, key: str, value: Any, factor: float) -> Any:
    """A finite number (or a list of them) in SI units."""
    if isinstance(value, list):
        return tuple(_number(path, key, v, factor) for v in value)
    if value is None and key == "problem.final_speed":
        return None
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _error(path, key, value, "a finite number (or a list of them)")
    return float(value) * factor


def _problem(path: Path, aircraft: str, given: Any) -> OcpProblem:
    """The problem of ``aircraft`` from the ``problem`` mapping."""
    keys = _PROBLEM_KEYS[aircraft]
    allowed = sorted(keys) + list(_PATH_KEYS)
    if not isinstance(given, dict):
        raise _error(path, "problem", given, f"a mapping with keys among {allowed}")
    arguments, limits = {}, {}
    for key, value in given.items():
        if key in _PATH_KEYS:
            limits[key] = _limit(path, key, value)
            continue
        if key not in keys:
            raise _error(path, f"problem.{key}", value, f"a key among {allowed}")
        name, factor = keys[key]
        arguments[name] = _number(path, f"problem.{key}", value, factor)
    try:
        problem = _FACTORIES[aircraft](**arguments)
    except (ValueError, TypeError) as error:
        raise ValueError(f"{path}: problem: {error}") from None
    return with_path_limits(problem, limits, path)


def _limit(path: Path, key: str, value: Any) -> float:
    """A path-constraint bound of ``key`` within its allowed range, in SI units."""
    lowest, highest, factor = _PATH_KEYS[key]
    number = _number(path, f"problem.{key}", value, 1.0)
    if not isinstance(number, float) or not lowest <= number <= highest:
        raise _error(path, f"problem.{key}", value, f"a number in [{lowest:g}, {highest:g}]")
    return number * factor


def with_path_limits(problem: OcpProblem, limits: dict[str, float], path: Path) -> OcpProblem:
    """``problem`` with the load-factor and dynamic-pressure path constraints of ``limits``
    (keys of :data:`_PATH_KEYS`, values in SI) added to its own (docs/aircraft.md §5).

    Raises
    ------
    ValueError
        When ``load_factor_min`` is not below ``load_factor_max``, naming both values.
    """
    spec, extra = problem.model.notes["spec"], []
    low, high = limits.get("load_factor_min", -math.inf), limits.get("load_factor_max", math.inf)
    if not low < high:
        allowed = f"a number below load_factor_max = {high!r}"
        raise _error(path, "problem.load_factor_min", low, allowed)
    if math.isfinite(low) or math.isfinite(high):
        extra.append(load_factor_constraint(spec, low, high))
    if "dynamic_pressure_max_kpa" in limits:
        extra.append(dynamic_pressure_constraint(spec, limits["dynamic_pressure_max_kpa"]))
    if not extra:
        return problem
    return dataclasses.replace(problem, path_constraints=(*problem.path_constraints, *extra))


def _methods(path: Path, given: Any) -> dict[str, dict[str, Any]]:
    """Method options, each checked by :func:`~brach_ocp.methods.ocp_api.ocp_options`."""
    if not isinstance(given, dict) or not given:
        raise _error(path, "methods", given, f"a mapping with keys among {sorted(OCP_METHODS)}")
    for name, options in given.items():
        if name not in OCP_METHODS:
            raise _error(path, f"methods.{name}", options, f"a method among {sorted(OCP_METHODS)}")
        if not isinstance(options, dict):
            raise _error(path, f"methods.{name}", options, "a mapping of options")
        try:
            ocp_options(name, options)
        except ValueError as error:
            raise ValueError(f"{path}: methods.{name}: {error}") from None
    return {name: dict(options) for name, options in given.items()}


def load_aircraft_config(path: str | Path) -> AircraftStudyConfig:
    """Read and check an aircraft config.

    Raises
    ------
    ValueError
        For an unknown key or a bad value; the message names the file, the key, the value
        and what is allowed.
    """
    path = Path(path)
    data, _ = load_yaml(read_config_text(path), str(path))  # bounded size, depth and aliases
    if not is_aircraft_config(data):
        raise _error(path, "aircraft", None, f"a top-level key with one of {sorted(_FACTORIES)}")
    for key in data:
        if key not in _TOP_KEYS:
            raise _error(path, key, data[key], f"a top-level key among {list(_TOP_KEYS)}")
    aircraft = data["aircraft"]
    if aircraft not in _FACTORIES:
        raise _error(path, "aircraft", aircraft, f"one of {sorted(_FACTORIES)}")
    title = data.get("title", aircraft)
    if not isinstance(title, str):
        raise _error(path, "title", title, "a string")
    output = data.get("output", f"results/{path.stem}")
    if not isinstance(output, str):
        raise _error(path, "output", output, "a folder path (string)")
    return AircraftStudyConfig(
        path=path,
        title=title,
        aircraft=aircraft,
        problem=_problem(path, aircraft, data.get("problem", {})),
        methods=_methods(path, data.get("methods", {"collocation": {}})),
        output=Path(output),
    )


#: Units of the derived columns of a trajectory.
_DERIVED_UNITS = {"mach": "1", "n": "1", "thrust": "N", "energy_height": "m"}


def derived_columns(problem: OcpProblem, samples: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Mach number, load factor ``n = L / (m g)``, thrust and energy height along a path."""
    model, spec = problem.model, problem.model.notes["spec"]
    z, u = model.states.symbol("z"), model.controls.symbol("u")
    states, controls = model.states.split(z), model.controls.split(u)
    condition = flight_condition(states, controls, spec)
    outputs = [
        condition.mach,
        condition.aero.lift / (condition.mass * spec.gravity),
        condition.thrust,
        specific_energy(states, spec),
    ]
    function = ca.Function("derived", [z, u], [ca.vertcat(*outputs)])
    stacked_z = np.vstack([samples[name] for name in model.states])
    stacked_u = np.vstack([samples[name] for name in model.controls])
    values = np.array(function.map(stacked_z.shape[1])(stacked_z, stacked_u))
    return {name: values[k] for k, name in enumerate(_DERIVED_UNITS)}


def _columns(problem: OcpProblem, solution: Solution) -> dict[str, tuple[str, np.ndarray]]:
    """``{header with unit: values}`` of one trajectory."""
    model, samples = problem.model, solution.samples
    units = {"t": "s"} | {n: model.states.unit(n) for n in model.states}
    units |= {n: model.controls.unit(n) for n in model.controls}
    columns = {name: (f"{name} [{unit}]", samples[name]) for name, unit in units.items()}
    for name, values in derived_columns(problem, samples).items():
        columns[name] = (f"{name} [{_DERIVED_UNITS[name]}]", values)
    return columns


def _write_csv(path: Path, header: list[str], rows: list[list[Any]]) -> None:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(rows)


#: Agreement of a run with a reference run of the same problem (docs/aircraft.md §5): the
#: relative final-time difference, then the max norms of the differences of height (m), speed
#: (m/s), flight-path angle (deg) and range (m) along the normalized time ``t / T``.
PATH_METRICS = ("dt_rel", "max_dh", "max_dv", "max_dgamma_deg", "max_dx")
#: Path metric -> (state, factor from SI to the metric's unit).
_PATH_STATES = {
    "max_dh": ("h", 1.0),
    "max_dv": ("v", 1.0),
    "max_dgamma_deg": ("gamma", 1.0 / _DEG),
    "max_dx": ("x", 1.0),
}


def path_agreement(solution: Solution, reference: Solution) -> dict[str, float]:
    """How far ``solution`` is from ``reference`` in final time and along the path.

    Both runs share the phase ``t ∈ [0, T]``, so the paths are compared along the normalized
    time ``τ = t / T`` of each (docs/aircraft.md §5): on the samples of the run with fewer
    samples, where the other run is evaluated by local cubic interpolation of its own samples
    (:func:`~brach_ocp.studies.compare.cubic_interp`).

    Parameters
    ----------
    solution, reference : Solution
        Two runs of one aircraft problem (samples ``t``, ``x``, ``h``, ``v``, ``gamma``).

    Returns
    -------
    dict of str to float
        :data:`PATH_METRICS`: ``dt_rel = |T - T_ref| / T_ref``, ``max_dh`` (m), ``max_dv``
        (m/s), ``max_dgamma_deg`` (deg) and ``max_dx`` (m); all NaN when either run failed,
        the path metrics NaN when either has fewer than two samples or times that do not
        increase.
    """
    metrics = dict.fromkeys(PATH_METRICS, math.nan)
    if not (solution.success and reference.success):
        return metrics
    metrics["dt_rel"] = abs(solution.final_time - reference.final_time) / reference.final_time
    runs = sorted((solution, reference), key=lambda run: len(run.samples["t"]))
    taus = [np.asarray(run.samples["t"], dtype=float) / run.final_time for run in runs]
    if any(len(tau) < 2 or not np.all(np.diff(tau) > 0) for tau in taus):
        return metrics
    for metric, (name, factor) in _PATH_STATES.items():
        on_grid = np.asarray(runs[0].samples[name], dtype=float)
        other = cubic_interp(taus[0], taus[1], np.asarray(runs[1].samples[name], dtype=float))
        metrics[metric] = float(np.max(np.abs(on_grid - other))) * factor
    return metrics


_SUMMARY = (
    "method",
    "status",
    "final_time",
    "iterations",
    "wall_time",
    "intervals",
    "error_estimate",
    *(f"{metric}_vs_first" for metric in PATH_METRICS),
    "message",
)


def _summary_row(solution: Solution, first: Solution) -> list[Any]:
    """One row; the ``*_vs_first`` columns compare the run with the config's first method
    (:func:`path_agreement`; empty where a run failed or a metric does not apply)."""
    stats = solution.stats
    agreement = path_agreement(solution, first)
    return [
        solution.method,
        str(solution.status),
        solution.final_time,
        solution.iterations,
        solution.wall_time,
        stats.get("intervals", ""),
        stats.get("error_estimate", ""),
        *("" if math.isnan(agreement[m]) else agreement[m] for m in PATH_METRICS),
        solution.message,
    ]


def run_aircraft_study(
    config: AircraftStudyConfig | str | Path, out_dir: str | Path | None = None
) -> dict[str, Solution]:
    """Solve the config's problem by each of its methods and write the results.

    Writes ``summary.csv``, ``trajectories/<method>.csv`` (units in the headers),
    ``report.md`` and ``figures/*.png`` and ``*.pdf`` (height vs range, Mach-height path over
    energy-height contours, ``α``, load factor and thrust vs time) into ``out_dir`` (default
    the config's ``output``).

    Returns
    -------
    dict of str to Solution
        The solution of each method.
    """
    if not isinstance(config, AircraftStudyConfig):
        config = load_aircraft_config(config)
    out = Path(out_dir) if out_dir is not None else config.output
    solutions: dict[str, Solution] = {}
    direct = None  # the indirect method starts from the costates of the last direct success
    for name, options in config.methods.items():
        solutions[name] = solve_ocp(config.problem, name, initial_guess=direct, **options)
        raise_if_interrupted()  # Ipopt may swallow a Ctrl-C: a run stopped writes nothing
        if name != "indirect" and solutions[name].success:
            direct = solutions[name]
    (out / "trajectories").mkdir(parents=True, exist_ok=True)  # after solving: nothing half-done
    first = next(iter(solutions.values()))
    rows = [_summary_row(s, first) for s in solutions.values()]
    _write_csv(out / "summary.csv", list(_SUMMARY), rows)
    trajectories = {}
    for name, solution in solutions.items():
        if solution.samples:
            columns = _columns(config.problem, solution)
            trajectories[name] = columns
            header = [title for title, _ in columns.values()]
            rows = np.column_stack([values for _, values in columns.values()]).tolist()
            _write_csv(out / "trajectories" / f"{name}.csv", header, rows)
    from brach_ocp.studies.aircraft_figures import draw_aircraft_figures

    figures = draw_aircraft_figures(config, trajectories, out / "figures")
    (out / "report.md").write_text(_report(config, solutions, figures, out))
    return solutions


def _report(config, solutions: dict[str, Solution], figures: list[Path], out: Path) -> str:
    """A Markdown report: the problem, the results table, the figures."""
    problem = config.problem
    lines = [
        f"# {config.title}",
        "",
        f"Aircraft `{config.aircraft}` (docs/aircraft.md, docs/model.md §12); config "
        f"`{config.path}`.",
        "",
        f"Initial states: {_states(problem.initial)}. Final states fixed: "
        f"{_states(problem.final)}; free: {', '.join(problem.free_final_states)}.",
        "",
        "| method | status | final time (s) | iterations | wall (s) | intervals | error estimate |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for s in solutions.values():
        lines.append(
            f"| {s.method} | {s.status} | {s.final_time:.6f} | {s.iterations} | "
            f"{s.wall_time:.3f} | {s.stats.get('intervals', '')} | "
            f"{s.stats.get('error_estimate', float('nan')):.1e} |"
        )
    lines.append("")
    lines += _agreement_table(solutions)
    for figure in figures:
        if figure.suffix == ".png":
            lines += [f"![{figure.stem}]({figure.relative_to(out)})", ""]
    return "\n".join(lines)


def _agreement_table(solutions: dict[str, Solution]) -> list[str]:
    """Markdown lines: each method after the first against the first (:func:`path_agreement`),
    nothing for a single method."""
    first, *others = solutions.values()
    if not others:
        return []
    lines = [
        f"Agreement with `{first.method}` along the normalized time `t / T`:",
        "",
        "| method | \\|ΔT\\| / T | max \\|Δh\\| (m) | max \\|Δv\\| (m/s) "
        "| max \\|Δγ\\| (deg) | max \\|Δx\\| (m) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for solution in others:
        agreement = path_agreement(solution, first)
        cells = " | ".join(f"{agreement[m]:.1e}" for m in PATH_METRICS)
        lines.append(f"| {solution.method} | {cells} |")
    return [*lines, ""]


def _states(values: dict[str, float]) -> str:
    return ", ".join(f"{name} = {value:.6g}" for name, value in values.items())
