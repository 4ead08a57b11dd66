"""``method="analytic"``: the frictionless cycloid in closed form (paper section 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from brach_ocp.methods.base import register
from brach_ocp.methods.options import bounded
from brach_ocp.model.cycloid import solve_cycloid
from brach_ocp.model.problem import Problem
from brach_ocp.solution import Solution, Status, failure


@dataclass(frozen=True)
class AnalyticOptions:
    """Options of ``method="analytic"``.

    Attributes
    ----------
    samples : int
        Number of abscissas, uniform in ``x``, at which ``y, v, t, λ`` are sampled.
    """

    samples: int = bounded(401, 2, 1_000_000)


@register
class Analytic:
    """The exact cycloid for ``drag="none"`` (or zero drag), any ``v0 >= 0``, both branches."""

    name = "analytic"
    Options = AnalyticOptions

    def solve(
        self, problem: Problem, options: AnalyticOptions, initial_guess: Solution | None
    ) -> Solution:
        """Solve the three cycloid equations and sample the arc along ``x``."""
        if not problem.frictionless:
            return failure(
                problem,
                self.name,
                Status.UNSUPPORTED,
                f"method 'analytic' solves only the frictionless case; got drag "
                f"{problem.drag_name!r} with c = {problem.c:g}",
            )
        cycloid = solve_cycloid(problem)
        x = np.linspace(problem.x0, problem.x1, options.samples)
        sample = cycloid.sample(x)
        return Solution(
            problem=problem,
            method=self.name,
            status=Status.SOLVED,
            message=f"cycloid a = {cycloid.a:.12g} m, phi from {cycloid.phi0:.12g} to "
            f"{cycloid.phi1:.12g}",
            final_time=cycloid.final_time,
            x=x,
            **sample,
            stats={"iterations": 0},
            extras={"cycloid": cycloid},
        )
