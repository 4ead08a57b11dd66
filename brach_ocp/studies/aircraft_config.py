"""The config of an aircraft study: read from YAML, checked, its problem built.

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

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from brach_ocp.aircraft.climb import min_time_climb_problem
from brach_ocp.aircraft.dynamics import dynamic_pressure_constraint, load_factor_constraint
from brach_ocp.aircraft.glider import sailplane_glide_problem
from brach_ocp.methods.ocp_api import OCP_METHODS, ocp_options
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.studies.config_yaml import load_yaml, read_config_text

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
