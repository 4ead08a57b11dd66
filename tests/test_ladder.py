"""The refinement ladder that every direct method runs (glide and any model), on scripted levels.

Each test scripts what the levels return, so that the ladder's own rules are checked apart from
any solver: the estimate of a level, acceptance, retries, the end of the ladder on an interrupt,
and the check of the accepted level.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import pytest

import brach_ocp as bo
from brach_ocp.methods.ipopt import ABORTED
from brach_ocp.methods.ladder import refinement_ladder
from brach_ocp.solution import Solution, Status


@dataclass
class Options:
    """The ladder's options (``DirectOptions`` fields it reads)."""

    intervals: int = 10
    max_intervals: int = 80
    accuracy: float = 1e-8
    form: str = "time"


@dataclass
class Script:
    """Levels returned in turn: ``(status, final time, re-simulation estimate or None)``."""

    levels: list[tuple[Status, float, float | None]]
    asked: list[int] = field(default_factory=list)

    def __call__(self, form: str, intervals: int, coarse: Solution | None) -> Solution:
        status, time, estimate = self.levels[len(self.asked)]
        self.asked.append(intervals)
        stats = {"iterations": 3, "intervals": intervals}
        if status is Status.SOLVER_FAILED:
            stats["return_status"] = "Restoration_Failed"
        if status is Status.NOT_CONVERGED:  # an interrupt inside Ipopt
            stats["return_status"] = ABORTED
        if estimate is not None:
            stats["error_estimate"] = estimate
        return Solution(problem=PROBLEM, method="test", status=status, final_time=time, stats=stats)


PROBLEM = bo.Problem.paper()
T = 10.0


def test_two_levels_that_agree_end_the_ladder_with_their_change_as_estimate():
    script = Script([(Status.SOLVED, T * (1 + 1e-6), 1e-9), (Status.SOLVED, T, 1e-12)])
    solution = refinement_ladder(PROBLEM, Options(accuracy=2e-6), script, forms=("time",))
    assert solution.success and script.asked == [10, 20]
    assert solution.stats["error_estimate"] == pytest.approx(1e-6, rel=1e-6)
    assert [a["intervals"] for a in solution.stats["attempts"]] == [10, 20]


def test_a_failed_first_level_is_retried_on_twice_the_intervals():
    script = Script(
        [(Status.SOLVER_FAILED, math.nan, None), (Status.SOLVED, T, 1e-12), (Status.SOLVED, T, 0)]
    )
    solution = refinement_ladder(PROBLEM, Options(), script, forms=("time",))
    assert solution.success and script.asked == [10, 20, 40]
    statuses = [a["status"] for a in solution.stats["attempts"]]
    assert statuses == ["solver_failed", "solved", "solved"]


def test_two_failed_levels_end_the_ladder_with_every_attempt_named():
    failed = (Status.SOLVER_FAILED, math.nan, None)
    script = Script([failed, failed, (Status.SOLVED, T, 0)])
    solution = refinement_ladder(PROBLEM, Options(), script, forms=("time",))
    assert solution.status is Status.SOLVER_FAILED and script.asked == [10, 20]
    assert "time/10: solver_failed, time/20: solver_failed" in solution.message


def test_an_interrupt_inside_ipopt_ends_the_ladder_at_once():
    script = Script([(Status.NOT_CONVERGED, math.nan, None), (Status.SOLVED, T, 0)])
    solution = refinement_ladder(PROBLEM, Options(), script, forms=("time",))
    assert script.asked == [10] and not solution.success


def test_a_level_without_an_estimate_is_accepted_at_accuracy_zero_and_checked():
    """A transcription whose re-simulation is pass-or-fail (any model's) leaves the estimate
    out; the ladder then passes the accepted level to ``check``, which may fail it."""
    checked = []

    def check(solution: Solution) -> Solution:
        checked.append(solution.stats["intervals"])
        solution.status = Status.VERIFICATION_FAILED
        return solution

    script = Script([(Status.SOLVED, T, None)])
    solution = refinement_ladder(
        PROBLEM, Options(accuracy=0.0), script, forms=("time",), check=check
    )
    assert checked == [10] and solution.status is Status.VERIFICATION_FAILED
    assert math.isnan(solution.stats["error_estimate"])


def test_a_single_level_whose_resimulation_misses_fails_verification():
    script = Script([(Status.SOLVED, T, 1e-3), (Status.SOLVED, T, 1e-3)])
    solution = refinement_ladder(PROBLEM, Options(accuracy=0.0), script, forms=("time",))
    assert solution.status is Status.VERIFICATION_FAILED


def test_levels_that_never_agree_come_back_not_converged_with_the_best():
    times = [T * (1 + 10.0**-k) for k in range(1, 5)]
    script = Script([(Status.SOLVED, t, 1e-12) for t in times])
    solution = refinement_ladder(PROBLEM, Options(accuracy=1e-9), script, forms=("time",))
    assert solution.status is Status.NOT_CONVERGED and script.asked == [10, 20, 40, 80]
    assert solution.stats["intervals"] == 80
    assert "exceeds accuracy" in solution.message
