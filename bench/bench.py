"""Benchmarks of brach-ocp: prints a table of measured figures against their targets.

Run: ``python bench/bench.py [section ...]`` with sections ``peer``, ``vectorized``, ``peers``,
``scaling``, ``direct``, ``indirect``, ``spline``, ``cli``, ``sweep``, ``robust``, ``memory``
(default: all; several run one after the other, each in a fresh process).
Timings are wall-clock on this machine unless a section says CPU time. The "bar" column is the
target the README's "Benchmarks" table gives for each figure.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

import brach_ocp as bo
from brach_ocp import cache
from brach_ocp.methods.collocation_nlp import CollocationTranscription, Grid
from brach_ocp.model.forms import GraphForm
from brach_ocp.model.space import random_problem
from brach_ocp.studies import StudyConfig

REPEATS = 50
BENCH = Path(__file__).resolve().parent
sys.path.insert(0, str(BENCH))
from plain_script import PlainScript  # noqa: E402  (the peer script next to this one)
from vectorized_script import VectorizedScript  # noqa: E402  (the vectorized peer)


def timed(function: Callable[[], object]) -> float:
    """Wall time of one call in s."""
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def row(name: str, value: float, unit: str, bar: str) -> None:
    """Print one line of the table."""
    print(f"{name:<58} {value:>12.4g} {unit:<8} {bar}")


#: A 20-interval collocation grid (the build-time figure).
DEFAULT_GRID = Grid("graph", 20, 3, "legendre", 1e-10, 500)
#: Labels and options of the two ways of solving: one NLP on the default grid, or the default
#: accuracy control (a coarse level and the default grid, their change as the error estimate).
SOLVE_MODES = (
    ("one NLP on the 20-interval grid, accuracy=0", {"intervals": 20, "accuracy": 0.0}),
    ("default accuracy 1e-8: one level where its estimate allows", {}),
)


def cpu_ms(function: Callable[[], object]) -> float:
    """CPU time of one call in ms (both cores of a multi-threaded call add up)."""
    start = time.process_time()
    function()
    return (time.process_time() - start) * 1e3


#: One fresh process: import (brach_ocp's lazy modules included), then time the first call
#: (``{call}``) in CPU ms.
FIRST_CALL = """
import sys, time
sys.path.insert(0, {bench!r})
import brach_ocp as bo
import brach_ocp.api
from plain_script import PlainScript
from vectorized_script import VectorizedScript
problem = bo.Problem.paper(drag="constant", c=2.0)
start = time.process_time()
{call}
print((time.process_time() - start) * 1e3)
"""


def first_call_ms(call: str) -> float:
    """CPU time of ``call`` as the first solve in a new process."""
    code = FIRST_CALL.format(bench=str(BENCH), call=call)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return float(run.stdout.split()[-1])


def first_calls_ms(ours: str, plain: str, repeats: int = 7) -> tuple[float, float]:
    """Medians of ``ours`` and ``plain`` as first calls, run in turn (the speed drifts)."""
    pairs = [(first_call_ms(ours), first_call_ms(plain)) for _ in range(repeats)]
    return statistics.median(p[0] for p in pairs), statistics.median(p[1] for p in pairs)


def ratio_row(name: str, ours: float, plain: float) -> None:
    """A line with both CPU times and their ratio against the bar of 0.5."""
    print(f"{name:<58} {ours:>9.1f} ms {plain:>9.1f} ms   ratio {ours / plain:5.2f} (<= 0.5)")


def bench_peer() -> None:
    """Per call against the plain Opti script (bench/plain_script.py), CPU ms, median.

    Paper data, constant drag; ours at the default accuracy (verified, error estimate at most
    1e-8), the plain script with no verification on the same number of final intervals.
    """
    print(f"{'call':<58} {'brach-ocp':>12} {'plain':>12}")
    ratio_row(
        "first solve in a process (build + solve), default",
        *first_calls_ms("bo.solve(problem)", "PlainScript('constant', 20).solve(2.0)"),
    )
    ratio_row(
        "first solve in a process, 40 intervals",
        *first_calls_ms(
            "bo.solve(problem, intervals=40)", "PlainScript('constant', 40).solve(2.0)"
        ),
    )
    problems = [bo.Problem.paper(drag="constant", c=c) for c in np.linspace(1.0, 3.0, 11)]
    script = PlainScript("constant", 20)
    bo.solve(problems[0])
    script.solve(problems[0].c)
    new = [cpu_ms(partial(bo.solve, p)) for p in problems[1:]]
    plain_new = [cpu_ms(partial(script.solve, p.c)) for p in problems[1:]]
    ratio_row(
        "new problem, no initial guess, solver built",
        statistics.median(new),
        statistics.median(plain_new),
    )
    for label, options in (("default", {}), ("accuracy=0", {"accuracy": 0.0})):
        previous, warm = bo.solve(problems[0], **options), []
        for p in problems[1:]:
            start = time.process_time()
            previous = bo.solve(p, initial_guess=previous, **options)
            warm.append((time.process_time() - start) * 1e3)
        script.solve(problems[0].c)
        plain_warm = []
        for p in problems[1:]:
            previous_plain = script.solution
            plain_warm.append(cpu_ms(partial(script.solve, p.c, previous_plain)))
        ratio_row(
            f"warm re-solve from the previous c, {label}",
            statistics.median(warm),
            statistics.median(plain_warm),
        )


#: Quadratic drag coefficients (1/m) of the new-problem row against the vectorized script.
NEW_PROBLEM_COEFFICIENTS = np.linspace(1e-5, 2e-4, 11)


def bench_vectorized() -> None:
    """Per call against the vectorized Opti script (bench/vectorized_script.py), CPU ms, median.

    The best hand-written peer: degree 3 Legendre on 50 intervals, ``expand: True``, tol 1e-10,
    ``c`` a parameter. Ours at default options (verified, error estimate at most 1e-8). The
    new-problem row gives ours no guess, against the script warm-started from the previous c.
    """
    print(f"{'call':<58} {'brach-ocp':>12} {'vectorized':>12}")
    ratio_row(
        "first solve in a process (build + solve), default",
        *first_calls_ms("bo.solve(problem)", "VectorizedScript('constant', 50).solve(2.0)"),
    )
    problems = [bo.Problem.paper(drag="quadratic", c=c) for c in NEW_PROBLEM_COEFFICIENTS]
    script = VectorizedScript("quadratic", 50)
    bo.solve(problems[0])
    script.solve(problems[0].c)
    new = [cpu_ms(partial(bo.solve, p)) for p in problems[1:]]
    plain_new = []
    for p in problems[1:]:
        plain_new.append(cpu_ms(partial(script.solve, p.c, script.solution)))
    ratio_row(
        "new problem, no initial guess, solver built",
        statistics.median(new),
        statistics.median(plain_new),
    )


def bench_peers() -> None:
    """rockit and dymos on the classic problem (bench/peers.py; skipped where not installed)."""
    subprocess.run([sys.executable, "-W", "ignore", str(BENCH / "peers.py")], check=True)


SCALING_INTERVALS = (20, 40, 80, 160, 320, 640)
#: Builds timed per grid in the scaling section (their median is the figure).
SCALING_BUILDS = 3


def built_and_solved_ms(problem: bo.Problem, intervals: int) -> float:
    """CPU time of a solve on ``intervals`` whose transcription is built anew, in ms."""
    cache.clear()
    return cpu_ms(partial(bo.solve, problem, intervals=intervals, accuracy=0.0))


def bench_scaling() -> None:
    """Solve time against the number of intervals (one level, ``accuracy=0``): fitted exponents.

    "build + solve" is the median of :data:`SCALING_BUILDS` solves, each building its
    transcription anew; the process has solved once before on another grid, so what every
    grid shares (Ipopt's library, the interval functions) is not charged to the coarsest.
    """
    load_row()
    problem = bo.Problem.paper(drag="quadratic", c=5e-5)
    bo.solve(problem, intervals=10, accuracy=0.0)
    first, solve = [], []
    for n in SCALING_INTERVALS:
        builds = [built_and_solved_ms(problem, n) for _ in range(SCALING_BUILDS)]
        first.append(statistics.median(builds))
        solve.append(
            statistics.median(
                cpu_ms(partial(bo.solve, problem.with_(c=c), intervals=n, accuracy=0.0))
                for c in (4e-5, 6e-5, 7e-5)
            )
        )
        print(f"{n:>5} intervals: build + solve {first[-1]:8.1f} ms, solve {solve[-1]:8.1f} ms")
    for label, times in (("build + solve", first), ("solve, no guess", solve)):
        exponent = np.polyfit(np.log(SCALING_INTERVALS), np.log(times), 1)[0]
        row(f"fitted exponent of {label} time in N (20-640)", exponent, "", "<= 1")


def fresh_collocation(form: GraphForm) -> CollocationTranscription:
    """The collocation NLP of ``form`` on :data:`DEFAULT_GRID`, built anew (caches emptied)."""
    cache.clear()
    return CollocationTranscription(form, DEFAULT_GRID)


def bench_direct() -> None:
    """Collocation: build time, warm-started solve, sweep rate, and the classic benchmark."""
    problem = bo.Problem.paper(drag="quadratic", c=5e-5)
    row(
        "collocation build (graph form, 20 intervals)",
        timed(partial(fresh_collocation, GraphForm(problem.time_model))),
        "s",
        "<= 0.5",
    )
    for label, options in SOLVE_MODES:
        previous = bo.solve(problem, "collocation", **options)
        times = [
            timed(partial(bo.solve, problem, "collocation", previous, **options))
            for _ in range(REPEATS)
        ]
        row(f"warm-started solve ({label}), median", statistics.median(times) * 1e3, "ms", "<= 5")
        start = time.perf_counter()
        solution = None
        for c in np.linspace(0.0, 1.25e-4, 100):
            solution = bo.solve(problem.with_(c=float(c)), "collocation", solution, **options)
        rate = 100 / (time.perf_counter() - start)
        row(f"100-point sweep of c, quadratic ({label})", rate, "solves/s", ">= 150")
    benchmark = bo.Problem.benchmark()
    bo.solve(benchmark, "collocation", form="time")
    times = [timed(partial(bo.solve, benchmark, "collocation", form="time")) for _ in range(10)]
    row("classic benchmark (0,10)->(10,5), cold", statistics.median(times) * 1e3, "ms", "")


def bench_indirect() -> None:
    """Indirect method (system (24)-(25) of docs/model.md): the first solve in a process
    against collocation's, and solves warm-started along a sweep."""
    indirect, collocation = first_calls_ms("bo.solve(problem, 'indirect')", "bo.solve(problem)")
    row("indirect first solve in a process / collocation's, CPU", indirect / collocation, "", "<=3")
    for law, coefficients in (
        ("linear", np.linspace(0.005, 0.025, 11)),
        ("quadratic", np.linspace(2.5e-5, 1.25e-4, 11)),
    ):
        previous = bo.solve(bo.Problem.paper(drag=law, c=float(coefficients[0])), "indirect")
        times = []
        for c in coefficients[1:]:
            problem = bo.Problem.paper(drag=law, c=float(c))
            start = time.perf_counter()
            previous = bo.solve(problem, "indirect", initial_guess=previous)
            times.append(time.perf_counter() - start)
        row(
            f"indirect solve warm-started from previous c ({law}), median",
            statistics.median(times) * 1e3,
            "ms",
            "<= 10",
        )


def bench_spline() -> None:
    """The paper's spline method with n = 20 (reported in the README, no target)."""
    problem = bo.Problem.paper(drag="quadratic", c=5e-5)
    bo.solve(problem, "spline", n=20)
    times = [timed(partial(bo.solve, problem, "spline", n=20)) for _ in range(5)]
    row(
        "spline method n = 20, cold solve (solver built), median",
        statistics.median(times) * 1e3,
        "ms",
        "(reported)",
    )


SWEEP_CASES = 1000


def load_row() -> None:
    """Print the machine's load when a timed section starts (wall times grow with it)."""
    row("load average over the last minute, at the start", os.getloadavg()[0], "", "(context)")


def bench_cli() -> None:
    """The paper study (configs/paper.yaml) from process start to the last figure, as a user
    runs it; then the same command with ``--resume`` on the finished folder (nothing to solve,
    nothing to redraw)."""
    load_row()
    with tempfile.TemporaryDirectory() as folder:
        for workers in (2, 1):
            out = Path(folder) / f"paper-{workers}"
            command = [
                "brach-ocp",
                "run",
                "configs/paper.yaml",
                "--out",
                str(out),
                "--quiet",
                "--workers",
                str(workers),
            ]
            elapsed = timed(partial(subprocess.run, command, check=True))
            bar = "<= 5" if workers == 2 else "(serial)"
            row(f"brach-ocp run configs/paper.yaml, {workers} worker(s), wall", elapsed, "s", bar)
            if workers == 2:
                again = timed(partial(subprocess.run, [*command, "--resume"], check=True))
                row("the same again with --resume (nothing solved or redrawn)", again, "s", "")


def sweep_config(folder: Path, accuracy: float) -> StudyConfig:
    """The config of a 1,000-coefficient collocation sweep of linear drag, without figures."""
    config_path = Path(folder) / "sweep.yaml"
    config_path.write_text(
        "problem: {x0: 0, y0: 3000, x1: 2000, y1: 3000, v0: 200, g: 9.81}\n"
        "sweeps: [{drag: linear, c: {linspace: [0.001, 0.03], "
        f"count: {SWEEP_CASES}}}}}]\n"
        f"methods: {{collocation: {{accuracy: {accuracy}}}}}\nfigures: []\n"
    )
    return bo.load_config(config_path)


def bare_loop(config: StudyConfig) -> None:
    """The cases of a sweep config solved by the API alone, chained as the study chains them."""
    problem = config.make_problem(config.laws[0], 0.0)
    coefficients = config.coefficients(config.laws[0])
    options = config.methods["collocation"]
    for start in range(0, len(coefficients), config.block_size):
        solution = None
        for c in coefficients[start : start + config.block_size]:
            solution = bo.solve(problem.with_(c=float(c)), "collocation", solution, **options)


def bench_sweep() -> None:
    """A 1,000-coefficient collocation sweep of one law, 2 workers and serial; and the CPU the
    study adds to a bare API loop over the same cases (serial, one process)."""
    load_row()
    for accuracy in (1e-8, 0.0):
        with tempfile.TemporaryDirectory() as folder:
            config = sweep_config(Path(folder), accuracy)
            for workers in (2, 1):
                out = Path(folder) / f"out-{workers}"
                start = time.perf_counter()
                bo.run_study(config, out=out, workers=workers)
                rate = SWEEP_CASES / (time.perf_counter() - start)
                bar = ">= 500" if workers == 2 and accuracy else "(serial)" if workers == 1 else ""
                row(
                    f"1000-case sweep, accuracy={accuracy:g}, {workers} worker(s)",
                    rate,
                    "cases/s",
                    bar,
                )
    with tempfile.TemporaryDirectory() as folder:
        config = sweep_config(Path(folder), 1e-8)
        bare_loop(config)  # builds the solvers once, for both
        start = time.process_time()
        bare_loop(config)
        bare = time.process_time() - start
        start = time.process_time()
        bo.run_study(config, out=Path(folder) / "out", workers=1)
        study = time.process_time() - start
    row("study CPU over a bare API loop, 1000 cases, serial", 100 * (study / bare - 1), "%", "")


ROBUST_SAMPLE = 200
AGREEMENT = 1e-6  # a success that disagrees with a second method by more is wrong


def second_opinion(problem: bo.Problem, solution: bo.Solution) -> bo.Solution:
    """The other form, or the same form at one degree higher where the other cannot."""
    other = "graph" if solution.stats["form"] == "time" else "time"
    second = bo.solve(problem, "collocation", form=other)
    if second.success:
        return second
    return bo.solve(
        problem, "collocation", form=solution.stats["form"], degree=solution.stats["degree"] + 1
    )


def single_level_holds(problem: bo.Problem, solution: bo.Solution) -> bool:
    """Whether a single-level answer is within its error estimate of an 8 times finer grid."""
    reference = bo.solve(
        problem,
        "collocation",
        form=solution.stats["form"],
        intervals=8 * solution.stats["intervals"],
        accuracy=0.0,
    )
    error = abs(solution.final_time / reference.final_time - 1)
    return reference.success and error <= solution.stats["error_estimate"]


def bench_robust() -> None:
    """A fixed random sample of the problem space (brach_ocp.model.space), every result checked."""
    rng = np.random.default_rng(20261213)
    solved = infeasible = failed = wrong = unconfirmed = single = understated = 0
    times = []
    for _ in range(ROBUST_SAMPLE):
        problem = random_problem(rng)
        start = time.perf_counter()
        solution = bo.solve(problem, "collocation")
        times.append(time.perf_counter() - start)
        if solution.status in (bo.Status.INFEASIBLE_ENERGY, bo.Status.INFEASIBLE_DRAG):
            infeasible += 1
        elif not solution.success:
            failed += 1
        else:
            solved += 1
            if len(solution.attempts) == 1:
                single += 1
                understated += not single_level_holds(problem, solution)
            second = second_opinion(problem, solution)
            if not second.success:
                unconfirmed += 1
            elif abs(second.final_time / solution.final_time - 1) > AGREEMENT:
                wrong += 1
    row("random problems: solved and verified", solved / ROBUST_SAMPLE, "fraction", "")
    row("random problems: reported infeasible (energy)", infeasible / ROBUST_SAMPLE, "fraction", "")
    row("random problems: other clear failures", failed / ROBUST_SAMPLE, "fraction", "")
    row("random problems: wrong successes (vs second method)", wrong, "count", "== 0")
    row("random problems: successes no second method confirmed", unconfirmed, "count", "")
    row(
        "random problems: accepted on one collocation level", single / ROBUST_SAMPLE, "fraction", ""
    )
    row("  of which the error exceeds its estimate (vs 8x finer)", understated, "count", "== 0")
    row("random problems: median solve time", statistics.median(times) * 1e3, "ms", "")
    row("random problems: 95th percentile solve time", np.percentile(times, 95) * 1e3, "ms", "")


MEMORY_SAMPLE = 200
MEMORY_METHODS = ("collocation", "multiple_shooting", "spline")


def bench_memory() -> None:
    """Peak resident memory of one process solving random problems by several methods.

    The built-solver caches are bounded by memory (brach_ocp.cache, ``BRACH_OCP_CACHE_MB``): the
    peak should stay below the baseline (after import and a first solve) plus that budget.
    """
    import resource

    bo.solve(bo.Problem.paper(), "collocation")
    baseline = cache.resident_bytes() - cache.cache_info().bytes
    rng = np.random.default_rng(20261214)
    start = time.perf_counter()
    for _ in range(MEMORY_SAMPLE):
        problem = random_problem(rng)
        for method in MEMORY_METHODS:
            if method != "spline" or problem.v0 > 0:
                bo.solve(problem, method)
    elapsed = time.perf_counter() - start
    info = cache.cache_info()
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
    mb = 2.0**20
    label = f"{MEMORY_SAMPLE} random problems x {'/'.join(MEMORY_METHODS)}"
    row(f"{label}: baseline RSS (no cache)", baseline / mb, "MB", "")
    row(f"{label}: cache budget", info.budget / mb, "MB", "")
    row(f"{label}: peak RSS", peak / mb, "MB", "")
    # the caches hold at most the budget; on top of it the process needs the working memory of
    # the build or solve in progress (Ipopt, MUMPS, temporary expression graphs)
    row(f"{label}: peak RSS - baseline - budget", (peak - baseline - info.budget) / mb, "MB", "")
    row(f"{label}: final RSS", cache.resident_bytes() / mb, "MB", "")
    row(f"{label}: cached entries", info.entries, "entries", "")
    row(f"{label}: estimated cache size", info.bytes / mb, "MB", f"<= {info.budget / mb:.0f}")
    row(f"{label}: evictions", info.evictions, "count", "")
    row(f"{label}: wall time", elapsed, "s", "")


SECTIONS = {
    "peer": bench_peer,
    "vectorized": bench_vectorized,
    "peers": bench_peers,
    "scaling": bench_scaling,
    "direct": bench_direct,
    "indirect": bench_indirect,
    "spline": bench_spline,
    "cli": bench_cli,
    "sweep": bench_sweep,
    "robust": bench_robust,
    "memory": bench_memory,
}


def main(names: list[str]) -> None:
    """Run the chosen sections (all by default), each in a fresh process of its own when there
    are several: one section's caches, pools and threads then do not bias the next's timings.
    """
    if "-h" in names or "--help" in names:
        print(f"usage: python bench/bench.py [{' | '.join(SECTIONS)}] ...")
        raise SystemExit(0)
    unknown = [name for name in names if name not in SECTIONS]
    if unknown:
        print(f"bench.py: unknown section {unknown[0]!r}; allowed: {', '.join(SECTIONS)}")
        raise SystemExit(2)
    chosen = names or list(SECTIONS)
    print(f"{'figure':<58} {'value':>12} {'unit':<8} bar", flush=True)
    if len(chosen) == 1:
        SECTIONS[chosen[0]]()
        return
    for name in chosen:
        subprocess.run([sys.executable, __file__, "--section", name], check=True)


if __name__ == "__main__":  # the process pool of run_study needs this guard
    if sys.argv[1:2] == ["--section"]:
        SECTIONS[sys.argv[2]]()
    else:
        main(sys.argv[1:])
