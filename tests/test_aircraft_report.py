"""An aircraft study's ``report.md`` and data files to the glide's standard: units in the
problem statement and in every table header, the free final states, "—" where a method gives
no number, plain CSV headers and a units table naming every column.

The study is the sailplane at two masses by collocation (20 intervals, accuracy 1e-4) and the
indirect method (no error estimate), without figures: about a second of solving.
"""

from __future__ import annotations

import csv
import math
import re
import shutil
from pathlib import Path

import pytest
import yaml

from brach_ocp import cli

STUDY = {
    "title": "Sailplane at two masses",
    "aircraft": "sailplane",
    "problem": {"start_km": [0, 1.0], "target_km": [5.0, 0.8], "speed": 30, "mass_kg": 450},
    "sweeps": [{"mass_kg": [400, 450]}],
    "methods": {"collocation": {"intervals": 20, "accuracy": 1.0e-4}, "indirect": {}},
    "figures": [],
}


@pytest.fixture(scope="module")
def out(tmp_path_factory) -> Path:
    """The study run once into a new folder."""
    folder = tmp_path_factory.mktemp("report")
    config = folder / "study.yaml"
    config.write_text(yaml.safe_dump(STUDY, sort_keys=False))
    results = folder / "out"
    assert cli.main(["run", str(config), "--out", str(results), "--workers", "1", "--quiet"]) == 0
    return results


def tables(report: str) -> list[list[list[str]]]:
    """Every Markdown table of ``report``: its rows of cells (the rule line dropped)."""
    found, current = [], []
    for line in [*report.splitlines(), ""]:
        if line.startswith("| "):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line)[1:-1]]
            if not all(set(c) <= set("-:") for c in cells):
                current.append(cells)
        elif current:
            found, current = [*found, current], []
    return found


def section(report: str, title: str) -> str:
    return report.split(f"## {title}\n", 1)[1].split("\n## ", 1)[0]


def csv_header(path: Path) -> list[str]:
    with path.open(newline="") as handle:
        return next(csv.reader(handle))


def summary(out: Path) -> list[dict[str, str]]:
    with (out / "summary.csv").open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_the_problem_statement_gives_every_state_with_its_unit(out):
    report = (out / "report.md").read_text()
    assert "Initial states: x = 0 m, h = 1000 m, v = 30 m/s, γ = 0°." in report
    assert "Final states fixed: x = 5000 m, h = 800 m, v = 30 m/s; free: γ " in report


def test_the_results_table_has_units_and_the_free_final_state(out):
    results = tables(section((out / "report.md").read_text(), "Results"))[0]
    header = results[0]
    assert header == [
        "mass_kg",
        "method",
        "status",
        "final time (s)",
        "final γ (deg)",
        "iterations",
        "wall (s)",
        "intervals",
        "relative error estimate",
    ]
    column = header.index("final γ (deg)")
    for cells, row in zip(results[1:], summary(out), strict=True):
        with (out / row["trajectory"]).open(newline="") as handle:
            last = list(csv.DictReader(handle))[-1]
        final = math.degrees(float(last["gamma"]))  # rad in the trajectory file
        assert float(row["final_gamma"]) == pytest.approx(final, rel=1e-12)
        assert float(cells[column]) == pytest.approx(final, abs=1e-4)
        assert 10.0 < final < 30.0  # the sailplane ends climbing


def test_a_method_without_a_grid_shows_a_dash_and_no_cell_is_nan(out):
    report = (out / "report.md").read_text()
    results = tables(section(report, "Results"))[0]
    indirect = [cells for cells in results if cells[1] == "indirect"]
    assert indirect and all(cells[-2] == "—" for cells in indirect)  # intervals
    assert all(0 < float(cells[-1]) < 1e-8 for cells in indirect)  # its final-time estimate
    cells = [cell for table in tables(report) for row in table for cell in row]
    assert cells and not [c for c in cells if "nan" in c.lower()]


def test_the_units_table_names_every_column_of_the_data_files(out):
    text = section((out / "report.md").read_text(), "Data files and their units")
    data = tables(text)
    named = {name: unit for table in data for name, unit in zip(*table, strict=True)}
    summary_columns = csv_header(out / "summary.csv")
    for column in summary_columns:
        assert column.split("_vs_")[0] in named, column
    trajectory = next((out / "trajectories").glob("*.csv"))
    for column in csv_header(trajectory):
        assert column in named, column
    assert named["mass_kg"] == "kg" and named["final_gamma"] == "deg"
    assert named["final_time"] == "s" and named["max_dgamma_deg"] == "deg"
    assert named["gamma"] == named["alpha"] == "rad" and named["thrust"] == "N"
    assert "angles in radians" in text and "angles in degrees" in text


def test_every_csv_header_of_the_folder_is_a_plain_name(out):
    files = sorted(out.rglob("*.csv"))
    # summary.csv, four trajectories and the re-simulated paths of the two direct runs
    assert len(files) == 7
    for path in files:
        header = csv_header(path)
        assert all(re.fullmatch(r"[a-z][a-z0-9_]*", name) for name in header), (path, header)


def test_a_folder_with_headers_carrying_units_is_refused_in_one_line(out, tmp_path, capsys):
    old = tmp_path / "old"
    shutil.copytree(out, old)
    trajectory = next((old / "trajectories").glob("*.csv"))
    lines = trajectory.read_text().split("\n", 1)
    trajectory.write_text(lines[0].replace("t,", "t [s],", 1) + "\n" + lines[1])
    config = tmp_path / "study.yaml"
    config.write_text(yaml.safe_dump(STUDY, sort_keys=False))
    assert cli.main(["run", str(config), "--out", str(old), "--resume", "--quiet"]) == 2
    error = capsys.readouterr().err
    assert "header 't [s]' is not a plain column name" in error and "--force" in error
