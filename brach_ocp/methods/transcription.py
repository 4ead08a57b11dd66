"""What every direct transcription of any model shares (docs/model.md §2, §9): its identity for
warm starts, the refinement's error indicator, and one Ipopt call on a mesh from a warm start,
an interpolated coarser level or the problem's first guess."""

from __future__ import annotations

from typing import Any

import numpy as np

from brach_ocp.cache import kept
from brach_ocp.methods.ipopt import (
    COLD,
    INTERPOLATED,
    WARM,
    NlpResult,
    failed_nlp,
    matching_start,
    warm_or_cold,
)
from brach_ocp.methods.ocp_common import Scaling, interval_misses, with_neighbours
from brach_ocp.model.ocp_problem import OcpProblem
from brach_ocp.solution import Solution, WarmStart

#: Sets of packed bounds a transcription keeps (:meth:`Transcription.bounds`).
BOUNDS_KEPT = 64


class Transcription:
    """The base of the collocation and multiple-shooting NLPs of one model, set of path
    constraints and grid (:mod:`~brach_ocp.methods.ocp_collocation`,
    :mod:`~brach_ocp.methods.ocp_multiple_shooting`).

    A subclass sets ``method``, ``tag`` (the first element of :attr:`key`), ``model``,
    ``path_constraints``, ``grid``, ``variables`` (with a ``nodes`` block) and ``_solvers``,
    and provides ``_bounds(problem)``, ``guess(problem, coarse, mesh)`` and
    ``_solution(problem, result, mesh)``.
    """

    method: str
    tag: str
    model: Any
    path_constraints: tuple
    grid: Any

    @property
    def key(self) -> tuple:
        """Identity of this transcription, for warm starts."""
        return (self.tag, self.model, self.path_constraints, self.grid)

    def matching_start(self, warm: Solution | None) -> WarmStart | None:
        """Primal-dual values of ``warm`` (or of its coarser level) from this transcription
        (:func:`~brach_ocp.methods.ipopt.matching_start`), whatever its mesh."""
        return matching_start(self.key, warm)

    def error_indicator(self, solution: Solution) -> np.ndarray:
        """Local error per interval of a ``solution`` of this transcription, to refine the
        mesh: the scaled miss of each end node by its interval re-simulated from its start
        node (:func:`~brach_ocp.methods.ocp_common.interval_misses`), spread to the
        neighbouring intervals (:func:`~brach_ocp.methods.ocp_common.with_neighbours`)."""
        data = solution.extras["verification"]
        nodes = self.variables.unpack(solution.warm_start.w)["nodes"]
        misses = interval_misses(
            solution.problem,
            data["roots"],
            nodes,
            data["controls"],
            data["duration"],
            solution.warm_start.mesh,
        )
        return with_neighbours(misses)

    def solve(
        self,
        problem: OcpProblem,
        warm: Solution | None,
        coarse: Solution | None,
        mesh: np.ndarray | None = None,
    ) -> Solution:
        """Solve ``problem`` on ``mesh`` (interval widths in ``τ``; uniform by default):
        primal-dual warm start from ``warm`` if it came from this transcription, else from
        ``coarse`` (or ``warm``) interpolated, else the problem's first guess."""
        result, mesh = self.run(problem, warm, coarse, mesh)
        if not result.stats["solver_success"]:
            return failed_nlp(problem, self.method, result)
        return self._solution(problem, result, mesh)

    def run(
        self,
        problem: OcpProblem,
        warm: Solution | None,
        coarse: Solution | None,
        mesh: np.ndarray | None = None,
    ) -> tuple[NlpResult, np.ndarray]:
        """The Ipopt call of :meth:`solve` and the mesh it solved on: the NLP's result, which
        a problem adapter may read in its own terms (the glide's forms,
        :mod:`~brach_ocp.methods.collocation_nlp`, :mod:`~brach_ocp.methods.multiple_shooting`)."""
        n = self.grid.intervals
        mesh = np.full(n, 1.0 / n) if mesh is None else np.asarray(mesh, dtype=float)
        lbx, ubx, lbg, ubg = self.bounds(problem)
        parameters = np.concatenate([problem.parameter_vector, mesh])
        arguments = {"p": parameters, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg}
        start, kind = self.matching_start(warm), WARM
        if start is not None:
            arguments |= {"x0": start.w, "lam_x0": start.lam_w, "lam_g0": start.lam_g}
        else:
            source = coarse or warm
            arguments["x0"] = self.guess(problem, source, mesh)
            duals = self.interpolated_duals(source, mesh)
            if duals is None:
                kind = COLD
            else:
                arguments |= {"lam_x0": duals[0], "lam_g0": duals[1]}
                kind = INTERPOLATED
        return warm_or_cold(self._solvers, arguments, kind), mesh

    def bounds(self, problem: OcpProblem) -> tuple[np.ndarray, ...]:
        """The variable and constraint bounds of ``problem`` (``_bounds``), packed once per
        set of ends, bounds and scaling: a sweep of a coefficient that the scaling does not
        depend on (the glide's drag) packs them once; at most :data:`BOUNDS_KEPT` sets kept."""
        scaling = Scaling.numeric(problem)
        key = (
            tuple(sorted(problem.initial.items())),
            tuple(sorted(problem.final.items())),
            tuple(sorted(problem.state_bounds.items())),
            tuple(sorted(problem.control_bounds.items())),
            tuple(problem.duration_bounds),
            problem.free_initial,
            *(np.asarray(value, dtype=float).tobytes() for value in vars(scaling).values()),
        )
        store = self.__dict__.setdefault("_kept_bounds", {})
        return kept(store, key, lambda: self._bounds(problem), BOUNDS_KEPT)

    def interpolated_duals(
        self, source: Solution | None, mesh: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """Multipliers for a start interpolated from ``source`` onto ``mesh`` (``lam_x``,
        ``lam_g``), or None: none is interpolated here (a subclass may)."""
        return None
