"""The kinds of study one runner runs: what differs between the glide's and an aircraft's.

:mod:`~brach_ocp.studies.sweep` plans, solves, resumes and writes every study the same way;
a :class:`StudyKind` says what is particular to its models: how a case's problem is built,
which columns its summary and trajectories have, which figures it draws and what its report
says; a :class:`Case` is one solve of a study, of its kind.
:data:`~brach_ocp.studies.glide_kind.GLIDE` is the paper's glide
(:mod:`brach_ocp.studies.config`); :class:`~brach_ocp.studies.aircraft_kind.AircraftKind` the
aircraft (:mod:`brach_ocp.studies.aircraft_config`). Both are above this module, which imports
neither: :mod:`~brach_ocp.studies.loading` reads either config and tells its kind.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from brach_ocp.results.folder import ResultsFolder
from brach_ocp.solution import Solution

#: A figure job: the figure and the chain it shows (None: every chain).
FigureJob = tuple[str, str | None]


@dataclass(frozen=True, eq=False)
class Case:
    """One solve of a study: a point of a sweep and a method with its options.

    ``values`` are the swept problem keys at this point (the glide's ``drag`` and ``c``),
    ``problem`` the config's other problem data, ``chain`` the name of the chain it belongs
    to (the glide's drag law, an aircraft's swept key), ``kind`` what builds its problem.
    """

    id: str
    values: dict[str, Any]
    method: str
    problem: dict[str, Any] = field(repr=False)
    options: dict[str, Any] = field(repr=False)
    kind: StudyKind = field(repr=False)
    chain: str = ""

    def make_problem(self) -> Any:
        """The problem of this case (:meth:`~brach_ocp.studies.kinds.StudyKind.build`)."""
        return self.kind.build(self)

    @property
    def digest(self) -> str:
        """SHA-256 of the case definition: what a stored result of this case must match."""
        values = {k: repr(v) if isinstance(v, float) else v for k, v in self.values.items()}
        definition = {
            "id": self.id,
            **values,
            "method": self.method,
            "problem": self.problem,
            "options": self.options,
        }
        text = json.dumps(definition, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()


class StudyKind(Protocol):
    """What a kind of study contributes to the one runner (the glide's, an aircraft's)."""

    #: The kind recorded in ``run.json`` (``"glide"``, ``"aircraft"``).
    name: str
    #: True when a chain solves every method at each point in turn (an aircraft: the
    #: indirect method starts from that point's direct solution); False for a chain per
    #: method (the glide).
    methods_together: bool
    #: The figures a config of this kind may ask for.
    figures: tuple[str, ...]
    #: The leading columns of ``summary.csv``.
    summary_columns: tuple[str, ...]

    def build(self, case: Case) -> Any:
        """The problem of ``case``."""

    def recipe(self, case: Case) -> Any:
        """Plain data that rebuilds the problem of ``case`` in a stored warm start (None: the
        problem's own fields, :mod:`~brach_ocp.studies.warm_starts`)."""

    def passes_on(self, case: Case, solution: Solution) -> bool:
        """Whether the next case of the block starts from ``solution``."""

    def row(self, case: Case, solution: Solution) -> dict[str, Any]:
        """The summary fields of a solved case (without ``case``, ``warm_start``,
        ``trajectory``)."""

    def trajectory(self, case: Case, solution: Solution) -> dict[str, np.ndarray]:
        """The trajectory columns of a solved case (empty: none), headers as written."""

    def simulated(self, case: Case, solution: Solution) -> dict[str, np.ndarray]:
        """The columns of the solved case's path re-simulated from its solved control (empty:
        none), headers as written."""

    def assemble(
        self, config: Any, folder: ResultsFolder, cases: list[Case]
    ) -> list[dict[str, Any]]:
        """The rows of ``summary.csv``, ordered, with the agreement columns."""

    def figure_jobs(
        self, folder: ResultsFolder, names: Sequence[str], rows: list[dict[str, Any]]
    ) -> list[FigureJob]:
        """The drawings of the figures ``names`` that ``rows`` support."""

    def draw_figure(
        self, folder: Path, job: FigureJob, rows: list[dict[str, Any]] | None
    ) -> list[Path]:
        """Draw one job; its PNG and PDF files."""

    def write_report(
        self, folder: ResultsFolder, rows: list[dict[str, Any]], figures: Sequence[Path]
    ) -> Path:
        """Write ``report.md``."""

    def show(self, folder: ResultsFolder) -> str:
        """What ``brach-ocp show`` prints of a folder of this kind."""


class StudyConfigLike(Protocol):
    """What the runner reads of a checked config, of any kind."""

    source: str
    title: str
    problem: dict[str, Any]
    methods: dict[str, dict[str, Any]]
    figures: tuple[str, ...]
    output: str
    block_size: int

    @property
    def digest(self) -> str:
        """SHA-256 of what determines the results."""

    def chains(self) -> list[tuple[str, list[dict[str, Any]]]]:
        """Each chain's name and its points (the swept values), in order."""

    def resolved(self) -> dict[str, Any]:
        """The config as plain data (``config.resolved.yaml``)."""

    def with_output(self, output: str) -> StudyConfigLike:
        """A copy that writes to ``output``."""
