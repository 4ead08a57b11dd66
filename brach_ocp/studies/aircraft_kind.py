"""The aircraft's kind of study (:class:`~brach_ocp.studies.kinds.StudyKind`): an aircraft
config's problem (:mod:`brach_ocp.studies.aircraft_config`) at each point of its sweeps, by
each of its methods in turn.

At each point the first method starts from the last direct solution before it in its block
(the previous point's), each later one from that point's last direct solution, the indirect
method from its costates (docs/aircraft.md §5). The runs are compared by
:mod:`brach_ocp.studies.aircraft_metrics`, the figures drawn by :mod:`brach_ocp.plotting.aircraft`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from brach_ocp.aircraft.dynamics import flight_condition, specific_energy
from brach_ocp.methods import METHODS
from brach_ocp.methods.ocp_common import simulated_path
from brach_ocp.methods.resimulation import DENSE_POINTS
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.results.files import atomic_write
from brach_ocp.results.folder import ResultsFolder
from brach_ocp.solution import Solution
from brach_ocp.status import Status
from brach_ocp.studies.aircraft_config import case_problem, energy_state_path
from brach_ocp.studies.aircraft_metrics import PATH_METRICS, path_agreement
from brach_ocp.studies.kinds import Case, FigureJob
from brach_ocp.studies.report import (
    DataFileNotes,
    data_files_section,
    failures_section,
    figures_section,
)
from brach_ocp.studies.tables import markdown_table, number_cell

#: Units of the derived columns of a trajectory.
_DERIVED_UNITS = {"mach": "1", "n": "1", "thrust": "N", "energy_height": "m"}
#: The summary fields of a case, after ``case`` and the swept keys: these, the free final
#: states ``final_<state>``, then :data:`_SOLVER_FIELDS`.
_FIELDS = ("method", "status", "success", "final_time")
_SOLVER_FIELDS = (
    "iterations",
    "intervals",
    "error_estimate",
    "wall_time",
    "message",
)
#: Units of the agreement columns ``<metric>_vs_first`` of the summary, by metric.
_METRIC_UNITS = {
    "dt_rel": "1",
    "max_dh": "m",
    "max_dv": "m/s",
    "max_dgamma_deg": "deg",
    "max_dx": "m",
}
#: A model's unit that the summary and the report give in another (angles in degrees), and
#: the factor to it; the trajectory files keep the model's units.
_REPORTED_UNITS = {"rad": ("deg", 180.0 / math.pi)}
#: How the report writes the name of a state.
_SYMBOLS = {"gamma": "γ"}
#: What the units section of the report says of the data files (:func:`data_files_section`).
_NOTES = DataFileNotes(
    summary="`summary.csv`, a row per case (its headers, then the unit of each; angles in "
    "degrees; `final_<state>` is the final value of a state the problem leaves free):",
    empty="An empty cell is a value that does not apply: a swept key of another chain, "
    "`intervals` of a method without a grid, an `error_estimate` the method does not give "
    "(it is the estimated relative error of the final time), a final state or an agreement "
    "of a run that failed.",
    agreement="Its agreement columns `<metric>_vs_first` compare the row's run with the run of "
    "the config's first method at the same swept value (headers without the suffix, then "
    "units):",
    trajectory="`trajectories/<case>.csv`, the run sampled in time (its headers, then the "
    "unit of each; angles in radians, the model's unit):",
)
#: What the units section says of the re-simulated paths, before their columns' table.
_SIMULATED_NOTE = (
    "`trajectories/<case>.simulated.csv`, for each run of a direct method that solved: the run "
    "integrated again from its initial state under its solved control (RK4, "
    f"{DENSE_POINTS} steps per interval, a sample at the end of each), the same columns and "
    "units (the control is the solved control polynomial):"
)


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


def swept_value(row: dict[str, Any], key: str) -> str:
    """The value of the swept ``key`` in ``row`` as text; empty where its chain sweeps
    another key."""
    value = row.get(key)
    return "" if value is None or math.isnan(value) else f"{value:g}"


def reported(value: float, unit: str) -> tuple[float, str]:
    """``value`` in the model's ``unit`` as the summary and the report give it, and its unit
    there: an angle in degrees (:data:`_REPORTED_UNITS`), anything else as it is."""
    shown, factor = _REPORTED_UNITS.get(unit, (unit, 1.0))
    return value * factor, shown


def unit_template(problem: OcpProblem) -> Solution:
    """A solution of ``problem`` without values, for its units: :attr:`Solution.units` of the
    samples a trajectory file has (``t``, the states, the controls) and
    :meth:`Solution.summary_units`."""
    model = problem.model
    names = ("t", *model.states, *model.controls)
    empty = dict.fromkeys(names, np.empty(0))
    return Solution(problem, "", Status.NOT_CONVERGED, samples=empty)


def trajectory_units(problem: OcpProblem) -> dict[str, str]:
    """Each column of a trajectory file of ``problem``, in order, and its unit (the model's:
    angles in rad)."""
    return unit_template(problem).units | _DERIVED_UNITS


def summary_units(problem: OcpProblem, swept: Sequence[str]) -> dict[str, str]:
    """The unit of each quantity among the columns of ``summary.csv`` (angles in degrees; an
    agreement column by its metric): the swept keys' by their names
    (:func:`~brach_ocp.plotting.aircraft.key_unit`), :meth:`Solution.summary_units` and
    :data:`_METRIC_UNITS`."""
    from brach_ocp.plotting.aircraft import key_unit

    solved = unit_template(problem).summary_units()
    return (
        {key: key_unit(key) or "1" for key in swept}
        | {name: reported(1.0, unit)[1] for name, unit in solved.items()}
        | _METRIC_UNITS
    )


def final_states(solution: Solution) -> dict[str, float]:
    """``final_<state>`` of :meth:`Solution.summary` for each state the problem leaves free
    at the end, angles in degrees (nan without samples)."""
    summary, units = solution.summary(), solution.summary_units()
    keys = [f"final_{name}" for name in solution.problem.free_final_states]
    return {key: reported(summary[key], units[key])[0] for key in keys}


class _Run(NamedTuple):
    """A stored run as :func:`~brach_ocp.studies.aircraft_metrics.path_agreement` reads it."""

    success: bool
    final_time: float
    samples: dict[str, np.ndarray]


@dataclass(frozen=True)
class AircraftKind:
    """An aircraft config's study; ``swept`` are the problem keys its sweeps vary, ``free``
    the states its problem leaves free at the end."""

    aircraft: str
    swept: tuple[str, ...] = ()
    free: tuple[str, ...] = ()
    name = "aircraft"
    methods_together = True

    @classmethod
    def from_resolved(cls, config: dict[str, Any]) -> AircraftKind:
        """The kind of the study of a resolved config (``config.resolved.yaml``)."""
        swept = dict.fromkeys(key for sweep in config["sweeps"] for key in sweep)
        problem = case_problem(config["aircraft"], config["problem"])
        return cls(config["aircraft"], tuple(swept), problem.free_final_states)

    @property
    def figures(self) -> tuple[str, ...]:
        """:data:`~brach_ocp.studies.aircraft_config.FIGURES`."""
        from brach_ocp.studies.aircraft_config import FIGURES

        return FIGURES

    @property
    def summary_columns(self) -> tuple[str, ...]:
        """``case``, the swept keys, then the fields of a solve with the free final states."""
        finals = (f"final_{name}" for name in self.free)
        return ("case", *self.swept, *_FIELDS, *finals, *_SOLVER_FIELDS)

    def build(self, case: Case) -> OcpProblem:
        """:func:`~brach_ocp.studies.aircraft_config.case_problem` at the case's values."""
        return case_problem(**self.recipe(case))

    def recipe(self, case: Case) -> dict[str, Any]:
        """The aircraft and the case's problem values (config units)."""
        return {"aircraft": self.aircraft, "problem": {**case.problem, **case.values}}

    def passes_on(self, case: Case, solution: Solution) -> bool:
        """A direct success: the indirect method's solution is no start for a transcription."""
        return solution.success and METHODS[case.method].capabilities.kind == "direct"

    def row(self, case: Case, solution: Solution) -> dict[str, Any]:
        """The swept values and the fields of :attr:`summary_columns` (the free final states:
        :func:`final_states`)."""
        stats = solution.stats
        return {
            **case.values,
            "method": solution.method,
            "status": str(solution.status),
            "success": solution.success,
            "final_time": solution.final_time,
            **final_states(solution),
            "iterations": solution.iterations,
            "intervals": stats.get("intervals"),
            "error_estimate": float(stats.get("error_estimate", math.nan)),
            "wall_time": solution.wall_time,
            "message": solution.message,
        }

    def trajectory(self, case: Case, solution: Solution) -> dict[str, np.ndarray]:
        """``t``, the states and controls, Mach number, load factor, thrust and energy height,
        by their names (their units: :func:`trajectory_units`)."""
        if not solution.samples:
            return {}
        problem, samples = case.make_problem(), solution.samples
        model = problem.model
        columns = {name: samples[name] for name in ("t", *model.states, *model.controls)}
        return columns | derived_columns(problem, samples)

    def simulated(self, case: Case, solution: Solution) -> dict[str, np.ndarray]:
        """The columns of :meth:`trajectory` along the solution re-simulated from its solved
        control (:func:`~brach_ocp.methods.ocp_common.simulated_path`), for a direct method's
        success only (empty otherwise)."""
        if not self.passes_on(case, solution):
            return {}
        path = simulated_path(solution)
        return path | derived_columns(solution.problem, path)

    def assemble(
        self, config: Any, folder: ResultsFolder, cases: list[Case]
    ) -> list[dict[str, Any]]:
        """The rows in plan order, each with ``<metric>_vs_first``: how far it is from the run
        of the config's first method at the same point (:func:`path_agreement`; empty where
        a run failed or a metric does not apply)."""
        rows = folder.case_rows(case.id for case in cases)
        first_method = next(iter(config.methods))
        firsts = {_point(r): r for r in rows if r["method"] == first_method}
        for row in rows:
            first = firsts.get(_point(row))
            if first is None:
                continue
            agreement = path_agreement(_run(folder, row), _run(folder, first))
            for metric in PATH_METRICS:
                row[f"{metric}_vs_first"] = agreement[metric]
        return rows

    def figure_jobs(
        self, folder: ResultsFolder, names: Sequence[str], rows: list[dict[str, Any]]
    ) -> list[FigureJob]:
        """Every figure asked for, if a case solved with a trajectory."""
        drawn = any(r["success"] and r["trajectory"] for r in rows)
        return [(name, None) for name in names] if drawn else []

    def draw_figure(
        self, folder: Path, job: FigureJob, rows: list[dict[str, Any]] | None
    ) -> list[Path]:
        """:func:`~brach_ocp.plotting.aircraft.draw_aircraft_figure` of the runs of ``rows``
        (``summary.csv`` if None) that solved, and the config's problem."""
        from brach_ocp.plotting.aircraft import draw_aircraft_figure

        results = ResultsFolder(folder)
        rows = results.read_summary() if rows is None else rows
        problem = _config_problem(results)
        rutowski = energy_state_path(results.resolved_config()["aircraft"], problem)
        return draw_aircraft_figure(results, job[0], rows, self.swept, problem, rutowski)

    def _figure_notes(
        self, folder: ResultsFolder, rows: list[dict[str, Any]], figures: Sequence[Path]
    ) -> dict[str, str]:
        """The sentence each time-history figure's caption ends with: what it leaves out."""
        from brach_ocp.plotting.aircraft import flight_data, left_out

        data = flight_data(folder, rows, self.swept, _config_problem(folder))
        notes = {}
        for name in {path.stem for path in figures} & {"state_histories", "alpha_load_thrust"}:
            omitted = left_out(name, data)
            notes[name] = f" Not drawn: {', '.join(omitted)}." if omitted else ""
        return notes

    def write_report(
        self, folder: ResultsFolder, rows: list[dict[str, Any]], figures: Sequence[Path]
    ) -> Path:
        """Write ``report.md``: the problem, the results, the agreement with the first
        method, the failed cases, the figures with captions and the units of the data files."""
        config = folder.resolved_config()
        sections = [
            _heading(folder, config, rows),
            self._results(folder, rows),
            self._agreement(config, rows),
            _energy_state_section(folder),
            failures_section(rows),
            figures_section(folder, figures, notes=self._figure_notes(folder, rows, figures)),
            self._data_files(folder),
        ]
        atomic_write(folder.report_md, "\n".join(line for part in sections for line in part))
        return folder.report_md

    def show(self, folder: ResultsFolder) -> str:
        """The report: it holds every table of the study."""
        return folder.read_report()

    def _lead(self, row: dict[str, Any]) -> list[str]:
        """The row's swept values (empty for a key its chain does not sweep)."""
        return [swept_value(row, key) for key in self.swept]

    def _results(self, folder: ResultsFolder, rows: list[dict[str, Any]]) -> list[str]:
        """A row per run: its final time, the free final states (:func:`final_states`) and
        the solver's numbers, each header with its unit ("—" where a method gives none)."""
        units = summary_units(_config_problem(folder), self.swept)
        finals = [f"final_{name}" for name in self.free]
        headers = [*self.swept, "method", "status", "final time (s)"]
        headers += [_final_header(key, units[key]) for key in finals]
        headers += ["iterations", "wall (s)", "intervals", "relative error estimate"]
        cells = [
            [
                *self._lead(r),
                r["method"],
                r["status"],
                number_cell(r["final_time"], ".6f"),
                *(number_cell(r.get(key), ".6g") for key in finals),
                str(r["iterations"]),
                number_cell(r["wall_time"], ".3f"),
                number_cell(r["intervals"], "d"),
                number_cell(r["error_estimate"], ".1e"),
            ]
            for r in rows
        ]
        return ["## Results", "", markdown_table(headers, cells, align=False), ""]

    def _agreement(self, config: dict, rows: list[dict[str, Any]]) -> list[str]:
        """Each method after the first against the first at the same point; nothing for a
        single method."""
        first, *others = config["methods"]
        if not others:
            return []
        headers = [*self.swept, "method", "|ΔT| / T", "max |Δh| (m)", "max |Δv| (m/s)"]
        headers += ["max |Δγ| (deg)", "max |Δx| (m)"]
        cells = [
            [
                *self._lead(r),
                r["method"],
                *(number_cell(r[f"{m}_vs_first"], ".1e") for m in PATH_METRICS),
            ]
            for r in rows
            if r["method"] != first and "dt_rel_vs_first" in r
        ]
        return [
            "## Agreement between methods",
            "",
            f"Agreement with `{first}` along the normalized time `t / T`:",
            "",
            markdown_table(headers, cells, align=False),
            "",
        ]

    def _data_files(self, folder: ResultsFolder) -> list[str]:
        """The unit of every column of ``summary.csv`` and of the trajectory files
        (:func:`~brach_ocp.studies.report.data_files_section`, as the glide's)."""
        problem = _config_problem(folder)
        units, columns = summary_units(problem, self.swept), trajectory_units(problem)
        simulated = [
            _SIMULATED_NOTE,
            "",
            markdown_table(list(columns), [list(columns.values())], align=False),
            "",
        ]
        return data_files_section(folder, units, columns, _NOTES) + simulated


def _point(row: dict[str, Any]) -> str:
    """The sweep point of a row: its case id without the method."""
    return row["case"].removesuffix(f"-{row['method']}")


def _run(folder: ResultsFolder, row: dict[str, Any]) -> _Run:
    """A row's stored run: its success, final time and trajectory."""
    samples = folder.trajectory(row["case"]) or {}
    return _Run(bool(row["success"]), float(row["final_time"]), samples)


def _heading(folder: ResultsFolder, config: dict, rows: list[dict[str, Any]]) -> list[str]:
    versions = json.loads(folder.versions_json.read_text())
    run = json.loads(folder.run_json.read_text())
    problem = case_problem(config["aircraft"], config["problem"])
    sweeps = [
        f"{key} over {len(values)} values" for s in config["sweeps"] for key, values in s.items()
    ]
    return [
        f"# {config['title']}",
        "",
        f"Aircraft `{config['aircraft']}` (docs/aircraft.md, docs/model.md §12); config "
        f"`{run['config_file']}` (resolved: `config.resolved.yaml`, hash "
        f"`{run['config_hash'][:12]}`); brach-ocp {versions['brach_ocp']}, casadi "
        f"{versions['casadi']}, Ipopt {versions['ipopt']}, Python {versions['python']}.",
        "",
        f"Initial states: {_states(problem, problem.initial)}. Final states fixed: "
        f"{_states(problem, problem.final)}; free: {_free(problem)}."
        + (f" Swept: {'; '.join(sweeps)}." if sweeps else ""),
        f"Methods: {', '.join(config['methods'])}. {len(rows)} cases, "
        f"{sum(not r['success'] for r in rows)} failed.",
        "",
    ]


def _energy_state_section(folder: ResultsFolder) -> list[str]:
    """The energy-state approximation's time beside the runs' (docs/aircraft.md §6), for an
    aircraft it applies to."""
    config = folder.resolved_config()
    path = energy_state_path(config["aircraft"], _config_problem(folder))
    if path is None:
        return []
    return [
        "## Energy-state approximation",
        "",
        f"energy-state approximation: {path.time_to_climb:.2f} s (Rutowski path; fuel burn, "
        f"E = {path.energy[0]:.0f} m to {path.energy[-1]:.0f} m; without the zoom and dive "
        "at constant energy, docs/aircraft.md §6)",
        "",
    ]


def _states(problem: OcpProblem, values: Mapping[str, float]) -> str:
    """States and their values with units, an angle in degrees: ``h = 0 m, γ = 0°``."""
    units = trajectory_units(problem)
    return ", ".join(_quantity(name, value, units[name]) for name, value in values.items())


def _quantity(name: str, value: float, unit: str) -> str:
    """``name = value unit`` as the report writes it (:func:`reported`)."""
    shown, unit = reported(value, unit)
    suffix = "°" if unit == "deg" else "" if unit == "1" else f" {unit}"
    return f"{_SYMBOLS.get(name, name)} = {shown:.6g}{suffix}"


def _free(problem: OcpProblem) -> str:
    """The states free at the end, named as in the results table; "none" if all are fixed."""
    names = [_SYMBOLS.get(name, name) for name in problem.free_final_states]
    return f"{', '.join(names)} (their final values are in the results table)" if names else "none"


def _final_header(key: str, unit: str) -> str:
    """The results table's header of ``final_<state>``: ``final m (kg)``."""
    name = key.removeprefix("final_")
    return f"final {_SYMBOLS.get(name, name)} ({unit})"


def _config_problem(folder: ResultsFolder) -> OcpProblem:
    """The problem of the folder's resolved config (before its sweeps)."""
    config = folder.resolved_config()
    return case_problem(config["aircraft"], config["problem"])
