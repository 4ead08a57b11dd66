"""The generic collocation of the glide against the glide's own, on the paper's cases.

Run: ``python bench/bench_generic_glide.py [repeats] [oracle]`` (default 5 repeats; the
generic collocation's ``mu_oracle``, default :data:`GENERIC_ORACLE`; ``none`` passes no
``mu_oracle``, for a release without that option). For each of the paper's
nine cases (``bench/paper_cases.py``) and each form, the glide's own collocation
(``bo.solve(problem, "collocation", form=form)``) and the collocation of any model on the same
problem posed as an ``OcpProblem`` (``form_ocp_problem(problem, form)``, docs/model.md §2,
§3) are timed in this one process, interleaved, in three ways:

* ``first``: the solve after every built solver was dropped (``brach_ocp.cache.clear``) and
  the sampled guesses of ``form_ocp_problem`` too, so the build of the interval functions,
  the NLP and Ipopt's solver, and the first guess are included (the cycloid itself stays
  solved, for both);
* ``warm``: the re-solve from the solution of a neighbouring coefficient (``c`` times
  :data:`NEIGHBOUR`), the solver built;
* ``cold``: a solve without an initial guess, the solver built.

Each on the fixed grid (:data:`FIXED`: ``accuracy=0``, 20 intervals of degree 3, ``tol
1e-10``, the same for both) and at each stack's default options. The figures are CPU times
(both threads of a threaded evaluation add up), the median over the repeats; the ratio is
generic over glide per case, and the summary row the median of the cases' ratios. The
machine's load is printed first: wall times grow with it, the ratios much less.
"""

from __future__ import annotations

import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import brach_ocp as bo
from brach_ocp import cache
from brach_ocp.model import glide_ocp
from brach_ocp.model.glide_ocp import form_ocp_problem

sys.path.insert(0, str(Path(__file__).resolve().parent))
from paper_cases import paper_cases  # (next to this script)

#: The same fixed grid for both stacks.
FIXED = {"intervals": 20, "degree": 3, "accuracy": 0.0, "tol": 1e-10}
#: The option sets timed: the fixed grid, and each stack's defaults.
MODES = {"fixed grid": FIXED, "defaults": {}}
#: The warm start comes from the solution at ``NEIGHBOUR * c``.
NEIGHBOUR = 1.05
#: The generic collocation's ``mu_oracle`` on the glide: the glide's own collocation probes
#: (``direct.GLIDE_MU_ORACLE``), so a glide routed to the generic pipeline passes it too.
GENERIC_ORACLE = "probing"
FORMS = ("graph", "time")
KINDS = ("first", "warm", "cold")

Solver = Callable[[bo.Problem, "bo.Solution | None"], bo.Solution]


def glide(form: str, options: dict) -> Solver:
    """The glide's own collocation of ``form`` with ``options``."""

    def solve(problem: bo.Problem, guess: bo.Solution | None = None) -> bo.Solution:
        return bo.solve(problem, "collocation", guess, form=form, **options)

    return solve


def generic(form: str, options: dict) -> Solver:
    """The collocation of any model on ``problem`` posed in ``form`` (posing included)."""

    def solve(problem: bo.Problem, guess: bo.Solution | None = None) -> bo.Solution:
        return bo.solve(form_ocp_problem(problem, form), "collocation", guess, **options)

    return solve


def cpu(function: Callable[[], bo.Solution]) -> tuple[float, bo.Solution]:
    """CPU ms of one call, and its result."""
    start = time.process_time()
    result = function()
    return (time.process_time() - start) * 1e3, result


def iterations(solution: bo.Solution) -> int:
    """Ipopt iterations over every level of the solve."""
    if solution.attempts:
        return sum(level.iterations for level in solution.attempts)
    return int(solution.stats.get("iterations", 0))


def timed_once(solve: Solver, problem: bo.Problem, kind: str) -> tuple[float, bo.Solution]:
    """One timed solve of ``kind`` (module docstring)."""
    if kind == "first":
        cache.clear()
        glide_ocp._sampled_guess.cache_clear()
        return cpu(lambda: solve(problem, None))
    if kind == "warm":
        previous = solve(problem.with_(c=problem.c * NEIGHBOUR), None)
        return cpu(lambda: solve(problem, previous))
    solve(problem, None)
    return cpu(lambda: solve(problem, None))


def measure(
    stacks: dict[str, Solver], problem: bo.Problem, kind: str, repeats: int
) -> dict[str, tuple[float, bo.Solution]]:
    """Median CPU ms of each stack, interleaved over ``repeats``, and its last solution."""
    times: dict[str, list[float]] = {name: [] for name in stacks}
    last: dict[str, bo.Solution] = {}
    for _ in range(repeats):
        for name, solve in stacks.items():
            elapsed, last[name] = timed_once(solve, problem, kind)
            times[name].append(elapsed)
    return {name: (statistics.median(times[name]), last[name]) for name in stacks}


def case_row(label: str, kind: str, measured: dict[str, tuple[float, bo.Solution]]) -> float:
    """Print one case's times, ratio, iterations and final-time agreement; return the ratio."""
    (t_glide, s_glide), (t_generic, s_generic) = measured["glide"], measured["generic"]
    ratio = t_generic / t_glide
    agreement = abs(s_generic.final_time / s_glide.final_time - 1)
    ok = "" if s_glide.success and s_generic.success else "  FAILED"
    print(
        f"  {label:<22} {kind:<6} {t_glide:9.1f} {t_generic:9.1f} {ratio:7.2f}"
        f" {iterations(s_glide):5d} {iterations(s_generic):5d} {agreement:10.1e}{ok}"
    )
    return ratio


def bench_mode(mode: str, options: dict, generic_options: dict, repeats: int) -> None:
    """Every case, form and kind of solve at ``options`` (the generic collocation's with
    ``generic_options`` added); the median ratios per kind."""
    print(f"\n{mode}: {options or 'each stack at its defaults'}; generic adds {generic_options}")
    print(
        f"  {'case':<22} {'solve':<6} {'glide ms':>9} {'generic':>9} {'ratio':>7}"
        f" {'it gl':>5} {'it ge':>5} {'|dT|/T':>10}"
    )
    ratios: dict[tuple[str, str], list[float]] = {}
    for form in FORMS:
        stacks = {
            "glide": glide(form, options),
            "generic": generic(form, options | generic_options),
        }
        for law, c in paper_cases():
            problem = bo.Problem.paper(drag=law, c=c)
            for kind in KINDS:
                measured = measure(stacks, problem, kind, repeats)
                ratio = case_row(f"{form} {law} {c:g}", kind, measured)
                ratios.setdefault((form, kind), []).append(ratio)
    for (form, kind), values in ratios.items():
        median = statistics.median(values)
        print(f"  median ratio generic/glide, {mode}, {form:<5} {kind:<6} {median:6.2f}")


def load_row(when: str) -> None:
    """Print the machine's load average."""
    print(f"load average {when} (1, 5, 15 min): " + ", ".join(f"{x:.2f}" for x in os.getloadavg()))


def main(repeats: int, oracle: str) -> None:
    """Print the load, then the tables of both modes, the generic collocation with ``oracle``
    as its ``mu_oracle`` (``"none"``: its default)."""
    load_row("at the start")
    bo.solve(bo.Problem.paper(), "collocation")  # Ipopt's library loaded before any timing
    for mode, options in MODES.items():
        generic_options = {} if oracle == "none" else {"mu_oracle": oracle}
        bench_mode(mode, options, generic_options, repeats)
    load_row("at the end")


if __name__ == "__main__":
    arguments = sys.argv[1:]
    main(
        int(arguments[0]) if arguments else 5,
        arguments[1] if len(arguments) > 1 else GENERIC_ORACLE,
    )
