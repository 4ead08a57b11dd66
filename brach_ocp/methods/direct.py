"""What the glide's readings of the direct transcriptions share: options, the barrier oracle,
status checks, re-simulation errors and ``λ`` from the speed costate (the NLPs are those of
any model: :mod:`~brach_ocp.methods.ocp_collocation`,
:mod:`~brach_ocp.methods.ocp_multiple_shooting`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from brach_ocp.cache import kept
from brach_ocp.methods.ipopt import NlpResult
from brach_ocp.methods.options import BudgetOptions, bounded
from brach_ocp.methods.transcription import Transcription
from brach_ocp.model.forms import MAX_SLOPE, MIN_SCALED_SPEED, Form
from brach_ocp.model.glide_ocp import form_ocp_problem
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, WarmStart, failure

#: Relative margin within which a bound counts as active.
ACTIVE_MARGIN = 1e-3
#: Ipopt's oracle of the adaptive barrier parameter for the glide's transcriptions: the probing
#: oracle (one extra linear solve per iteration). The default quality-function oracle searches
#: with many, and on the ill-conditioned KKT system of a near-singular glide
#: (``tests/test_collocation.py``, Radau on 320 intervals) spent 30 s of a 37 s Ipopt call
#: there, seconds per iteration; with probing that ladder to 1e-10 ends in 6-15 s, and the
#: paper's cases solve to the same times in no more iterations.
GLIDE_MU_ORACLE = "probing"


@dataclass(frozen=True)
class DirectOptions(BudgetOptions):
    """Options every direct method shares: ``time_limit`` (:class:`BudgetOptions`) and

    Attributes
    ----------
    form : {"auto", "graph", "time"}
        The paper's graph form ``y(x)``, the time-domain form, or ``"auto"``: the graph form
        first where ``v0 > 0`` and the chord is not steep, the other form if it fails.
    tol : float
        Ipopt tolerance.
    max_iter : int
        Ipopt iteration limit.
    accuracy : float
        Relative tolerance on the final time, met by
        :func:`~brach_ocp.methods.ladder.refinement_ladder`: the estimate is the larger of the
        re-simulation mismatch and the change from the coarser level, plus the NLP's
        termination error (docs/model.md §13; ``0``: the first grid alone, as asked; its
        re-simulation mismatch is its error estimate).
    max_intervals : int
        Finest grid the refinement may use (at least twice ``intervals``).
    """

    form: Literal["auto", "graph", "time"] = "auto"
    tol: float = bounded(1e-10, 1e-14, 1e-2)
    max_iter: int = bounded(500, 1, 100000)
    accuracy: float = bounded(1e-8, 0.0, 1.0)
    max_intervals: int = bounded(640, 1, 20000)


#: Posed problems a glide reading keeps (:meth:`GlideReading.posed`).
POSED_KEPT = 64


class GlideReading:
    """The base of the glide's readings of a direct NLP of any model (``nlp``, a
    :class:`~brach_ocp.methods.transcription.Transcription` of the ``form``'s model): the
    glide posed by :func:`~brach_ocp.model.glide_ocp.form_ocp_problem`, solved, and read by
    the subclass's ``_solution(problem, method, result, mesh)``.

    ``guess_from_warm``: whether a warm start of this form on another grid, too, is
    interpolated for the first guess (else only the coarser level of the ladder).
    """

    form: Form
    nlp: Transcription
    guess_from_warm: bool = False

    @property
    def key(self) -> tuple:
        """Identity of the NLP (that of the transcription of the form's model)."""
        return self.nlp.key

    def matching_start(self, warm: Solution | None) -> WarmStart | None:
        """Primal-dual values of ``warm`` (or of its coarser level) from this NLP, whatever
        its mesh (a parameter, like ``c``)."""
        return self.nlp.matching_start(warm)

    def solve(
        self,
        problem: Problem,
        method: str,
        warm: Solution | None,
        mesh: np.ndarray | None = None,
        coarse: Solution | None = None,
    ) -> Solution:
        """Solve ``problem`` on ``mesh`` (interval widths; uniform by default): warm from
        ``warm`` if it came from this NLP, else from a solution of this form (``coarse``, or
        ``warm`` if :attr:`guess_from_warm`) interpolated, else the cycloid (docs/model.md §6)."""
        unsupported = self.form.unsupported(problem)
        if unsupported:
            return failure(problem, method, Status.UNSUPPORTED, unsupported)
        sources = (coarse, warm) if self.guess_from_warm else (coarse,)
        source = next((s for s in sources if solution_of_form(s, self.form.name)), None)
        start = warm if self.matching_start(warm) is not None else None
        result, mesh = self.nlp.run(self.posed(problem), start, source, mesh)
        return self._solution(problem, method, result, mesh)

    def posed(self, problem: Problem) -> OcpProblem:
        """``problem`` as the :class:`OcpProblem` of the form's model
        (:func:`~brach_ocp.model.glide_ocp.form_ocp_problem`), posed once per model and
        geometry (its ends, bounds, scaling and guess depend on nothing else; at most
        :data:`POSED_KEPT` kept) and given this problem's parameters."""
        key = (problem.time_model, problem.x0, problem.y0, problem.x1, problem.y1)
        key += (problem.v0, problem.g)
        store = self.__dict__.setdefault("_posed", {})
        posed = kept(store, key, lambda: form_ocp_problem(problem, self.form.name), POSED_KEPT)
        values = dict(zip(posed.model.parameters.names, problem.parameters, strict=True))
        return posed if values == posed.parameters else posed.with_parameters(values)


def solution_of_form(solution: Solution | None, form: str) -> bool:
    """Whether ``solution`` is a direct solution of ``form`` (its scaled samples exist)."""
    return (
        solution is not None
        and solution.warm_start is not None
        and solution.warm_start.form == form
        and "scaled" in solution.extras
    )


def check_direct_result(
    form: Form, result: NlpResult, speeds: np.ndarray, controls, resimulated_lowest: float
) -> tuple[Status, str]:
    """Status of a direct solve that Ipopt solved (a failed one is
    :func:`~brach_ocp.methods.ipopt.failed_nlp`): the speed and slope bounds, then the least
    speed of the re-simulation.

    A solve that leans on the speed floor (``v -> 0``) or, in the graph form, on the slope
    limit (a vertical tangent) is not a solution of the original problem; nor is one whose
    control, re-simulated, brings the speed to zero (``resimulated_lowest``, scaled).
    """
    if np.min(speeds) <= MIN_SCALED_SPEED * (1 + ACTIVE_MARGIN):
        return Status.SPEED_LIMIT, (
            "the speed reaches its floor v -> 0 on the path: the drag is too strong or the "
            "target too high for this start"
        )
    if form.name == "graph" and np.max(np.abs(controls)) >= MAX_SLOPE * (1 - ACTIVE_MARGIN):
        return Status.VERTICAL_TANGENT, (
            "the path needs a vertical tangent, which the graph form y(x) cannot represent; "
            "use form='time'"
        )
    if not resimulated_lowest > 0:
        return Status.VERIFICATION_FAILED, (
            "re-simulating the solved control, the speed reaches zero on the path"
        )
    return Status.SOLVED, f"Ipopt: {result.stats['return_status']}"


def resimulation_error(form: Form, problem: Problem, cost: float, end, resimulated_cost) -> float:
    """Relative final-time error from re-simulating a direct solution's control.

    The cost mismatch plus the miss of the fixed end values, turned into time at the final
    speed (``Δτ = ΔX / W`` in scaled units), relative to the cost.

    Parameters
    ----------
    form : Form
        The form of the transcription (its fixed end values).
    problem : Problem
        The problem solved.
    cost : float
        The NLP's scaled cost ``J``.
    end : ndarray
        The re-simulated scaled end state.
    resimulated_cost : float
        The re-simulated scaled cost.

    Returns
    -------
    float
        The estimate; ``inf`` when the cost or the end state is not finite (a failed solve).
    """
    if not (np.isfinite(cost) and cost > 0 and np.all(np.isfinite(end))):
        return float("inf")
    target = form.bounds(problem)["final"]
    fixed = ~np.isnan(target)
    miss = float(np.max(np.abs(end[fixed] - target[fixed])))
    speed_end = max(float(end[-1]), MIN_SCALED_SPEED)
    return (abs(resimulated_cost - cost) + miss / speed_end) / abs(cost)


def multiplier_from_costate(form: Form, problem: Problem, costate, speeds) -> np.ndarray:
    """``λ = -p_v / v`` (docs/model.md §5) from the scaled speed costate ``∂J/∂W``."""
    scale = form.time_scale(problem) / problem.speed_scale
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(speeds > 0, -(costate * scale) / speeds, np.nan)
