"""The re-simulated path of a direct solution (``ocp_common.simulated_path``), its files in an
aircraft study's results folder and the figures that draw it over the solution.

Tolerances, each with its provenance:

* ``AGREEMENT = 5 %``: the path's scaled end-state miss against the verification's
  ``resimulation_miss``. Both integrate the same control by RK4 (20 and 16 steps per interval);
  against CVODES (abstol 1e-12, reltol 1e-11) on the same controls of the climb, the path's
  largest scaled error was 4.9e-6 at 10 intervals (miss 1.3e-2), 2.0e-7 at 40 (miss 1.7e-5)
  and 2.1e-8 at 160 (miss 1.4e-6): at most 1.5 % of the miss; the two RK4 misses differed by
  0.07 %, 1.7 % and 2.5 %.
* ``FINE_MISS = 1e-5`` at 160 intervals (measured 1.39e-6 scaled; 5.35e-8 at 320) and
  ``COARSE_MISS = 1e-3`` at 10 intervals (measured 1.32e-2, 69 m in height): the discrete
  solution is a true trajectory on the fine grid and visibly is not on the coarse one.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

import brach_ocp as bo
from brach_ocp import cli
from brach_ocp.aircraft.climb import min_time_climb_problem
from brach_ocp.methods.ocp_common import Scaling, simulated_path
from brach_ocp.methods.resimulation import DENSE_POINTS
from brach_ocp.plotting.aircraft import SIMULATED_LABEL, FlightData, aircraft_figure, flight_data
from brach_ocp.results.folder import SIMULATED, ResultsFolder
from brach_ocp.solution import Solution, Status
from brach_ocp.studies.aircraft_config import case_problem

AGREEMENT = 0.05
FINE_MISS, COARSE_MISS = 1e-5, 1e-3
GRIDS = (10, 40, 160)


@pytest.fixture(scope="module")
def climbs() -> dict[int, Solution]:
    """The climb by collocation on fixed grids (no refinement, no verification limit)."""
    return {
        n: bo.solve(min_time_climb_problem(), intervals=n, accuracy=0, verify_tol=1.0)
        for n in GRIDS
    }


def end_miss(solution: Solution, path: dict[str, np.ndarray]) -> float:
    """Largest scaled difference of the path's last sample and the transcribed end node."""
    scaling = Scaling.numeric(solution.problem)
    names = solution.problem.model.states.names
    end = (np.array([path[name][-1] for name in names]) - scaling.state_offset) / (
        scaling.state_scale
    )
    return float(np.max(np.abs(end - solution.extras["verification"]["last"])))


def test_the_path_ends_where_the_verification_does(climbs):
    for n, solution in climbs.items():
        assert solution.success, (n, solution.message)
        miss = solution.stats["resimulation_miss"]
        assert end_miss(solution, simulated_path(solution)) == pytest.approx(miss, rel=AGREEMENT)


def test_the_miss_grows_as_the_grid_coarsens(climbs):
    misses = [end_miss(climbs[n], simulated_path(climbs[n])) for n in GRIDS]
    assert misses[0] > COARSE_MISS
    assert misses[-1] < FINE_MISS
    assert misses == sorted(misses, reverse=True)


def test_the_path_starts_at_the_solution_exactly(climbs):
    solution = climbs[40]
    path = simulated_path(solution)
    for name in (*solution.problem.model.states, "t"):
        assert path[name][0] == solution.samples[name][0]
    assert path["alpha"][0] == pytest.approx(solution.samples["alpha"][0], abs=1e-12)


def test_the_path_is_sampled_densely_over_the_whole_flight(climbs):
    solution = climbs[10]
    path = simulated_path(solution)
    assert set(path) == {"t", *solution.problem.model.states, *solution.problem.model.controls}
    assert all(values.size == 10 * DENSE_POINTS + 1 for values in path.values())
    assert np.all(np.diff(path["t"]) > 0)
    assert path["t"][-1] == pytest.approx(solution.samples["t"][-1], rel=1e-14)


def test_multiple_shooting_has_a_path_too(climbs):
    shooting = bo.solve(
        min_time_climb_problem(),
        "multiple_shooting",
        initial_guess=climbs[40],
        intervals=40,
        accuracy=0,
        verify_tol=1.0,
    )
    assert shooting.success, shooting.message
    path = simulated_path(shooting)
    miss = shooting.stats["resimulation_miss"]
    assert end_miss(shooting, path) == pytest.approx(miss, rel=AGREEMENT)
    assert path["h"][0] == shooting.samples["h"][0]


def test_a_solution_without_a_control_has_no_path():
    failed = Solution(min_time_climb_problem(), "indirect", Status.NOT_CONVERGED)
    with pytest.raises(ValueError, match="no control to re-simulate"):
        simulated_path(failed)


SAILPLANE = {
    "title": "Sailplane, collocation and indirect",
    "aircraft": "sailplane",
    "problem": {"start_km": [0, 1.0], "target_km": [5.0, 0.8], "speed": 30, "mass_kg": 450},
    "methods": {"collocation": {"intervals": 20, "accuracy": 1.0e-4}, "indirect": {}},
    "figures": ["height_vs_range", "state_histories"],
}
#: The figures that draw the re-simulated paths.
OVER_PATHS = ("height_vs_range", "state_histories", "mach_height")


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """:data:`SAILPLANE` run into a new folder."""
    folder = tmp_path_factory.mktemp("simulated")
    path = folder / "study.yaml"
    path.write_text(yaml.safe_dump(SAILPLANE, sort_keys=False))
    out = folder / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    return out


def data_of(out: Path) -> FlightData:
    results = ResultsFolder(out)
    problem = case_problem(SAILPLANE["aircraft"], SAILPLANE["problem"])
    return flight_data(results, results.read_summary(), [], problem)


def test_the_study_writes_the_path_of_the_direct_run_only(study):
    results, rows = ResultsFolder(study), ResultsFolder(study).read_summary()
    assert all(row["success"] for row in rows)
    by_method = {row["method"]: row for row in rows}
    assert results.simulated(by_method["indirect"]["case"]) is None
    path = results.simulated(by_method["collocation"]["case"])
    trajectory = results.trajectory(by_method["collocation"]["case"])
    assert list(path) == list(trajectory)
    assert len(path["t"]) == by_method["collocation"]["intervals"] * DENSE_POINTS + 1
    for name in ("x", "h", "v", "gamma", "t"):
        assert path[name][0] == trajectory[name][0]
    report = (study / "report.md").read_text()
    assert "`trajectories/<case>.simulated.csv`" in report


@pytest.mark.parametrize("name", OVER_PATHS)
def test_a_direct_run_is_drawn_as_points_under_its_path(study, name):
    data = data_of(study)
    fig = aircraft_figure(name, data)
    ax = fig.axes[0]
    lines = ax.get_lines()
    legend = [text.get_text() for text in ax.get_legend().texts]
    assert SIMULATED_LABEL in legend
    points = next(line for line in lines if line.get_label().startswith("collocation"))
    assert points.get_linestyle() == "None" and points.get_marker() == "o"
    thin = [
        line
        for line in lines
        if line.get_color() == points.get_color() and line.get_linestyle() == "-"
    ]
    (path,) = (columns for label, columns in data.simulated.items() if "collocation" in label)
    assert len(thin) == 1 and len(thin[0].get_xdata()) == len(path["t"])
    indirect = next(line for line in lines if line.get_label().startswith("indirect"))
    assert indirect.get_linestyle() != "None"


def test_a_folder_without_the_paths_still_plots(study, tmp_path):
    older = tmp_path / "older"
    shutil.copytree(study, older)
    for path in (older / "trajectories").glob(f"*{SIMULATED}"):
        path.unlink()
    data = data_of(older)
    assert data.trajectories and not data.simulated
    fig = aircraft_figure("state_histories", data)
    assert SIMULATED_LABEL not in [t.get_text() for t in fig.axes[0].get_legend().texts]
    figure = older / "figures" / "state_histories.png"
    figure.unlink()
    assert cli.main(["plot", str(older), "--workers", "1"]) == 0
    assert figure.read_bytes().startswith(b"\x89PNG")
