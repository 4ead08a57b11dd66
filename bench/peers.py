"""Peers on the classic brachistochrone (0, 10) at rest -> (10, 5), g = 9.80665, no drag.

Run with an interpreter that has the peers (``pip install rockit-meco dymos``; neither is a
dependency of brach-ocp): ``python bench/peers.py``. Prints, per tool, the CPU time of the first
solve in the process (build + solve) and the relative error of the final time against the
closed-form cycloid (docs/model.md §6). A peer that is not installed is skipped with the reason.
"""

from __future__ import annotations

import contextlib
import importlib
import importlib.util
import io
import math
import tempfile
import time

X0, Y0, X1, Y1, G = 0.0, 10.0, 10.0, 5.0, 9.80665
INTERVALS = 20


def cycloid_time() -> float:
    """Closed form: the arc from the cusp through (10, -5) relative to P0 (docs/model.md §6)."""
    low, high = 1e-9, 2 * math.pi - 1e-9  # end angle φ1: (φ - sin φ)/(1 - cos φ) = dx/dy
    ratio = (X1 - X0) / (Y0 - Y1)
    for _ in range(200):
        mid = 0.5 * (low + high)
        if (mid - math.sin(mid)) / (1 - math.cos(mid)) < ratio:
            low = mid
        else:
            high = mid
    radius = (Y0 - Y1) / (1 - math.cos(low))
    return math.sqrt(radius / G) * low


def rockit_time() -> float:
    """rockit: time form, free final time, multiple shooting with RK4, Ipopt."""
    import casadi as ca
    from rockit import FreeTime, MultipleShooting, Ocp

    ocp = Ocp(T=FreeTime(1.0))
    x, y, v = ocp.state(), ocp.state(), ocp.state()
    theta = ocp.control()
    ocp.set_der(x, v * ca.cos(theta))
    ocp.set_der(y, v * ca.sin(theta))
    ocp.set_der(v, -G * ca.sin(theta))
    ocp.subject_to(ocp.at_t0(x) == X0)
    ocp.subject_to(ocp.at_t0(y) == Y0)
    ocp.subject_to(ocp.at_t0(v) == 0)
    ocp.subject_to(ocp.at_tf(x) == X1)
    ocp.subject_to(ocp.at_tf(y) == Y1)
    ocp.subject_to(-math.pi / 2 <= (theta <= math.pi / 2))
    ocp.set_initial(theta, -0.5)
    ocp.set_initial(v, 5.0)
    ocp.add_objective(ocp.T)
    ocp.solver(
        "ipopt",
        {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes", "ipopt.tol": 1e-10},
    )
    ocp.method(MultipleShooting(N=INTERVALS, M=4, intg="rk"))
    return float(ocp.solve().value(ocp.T))


def dymos_time() -> float:
    """dymos: its brachistochrone ODE, Radau pseudospectral (20 segments of order 3), IPOPT."""
    import dymos as dm
    import openmdao.api as om
    from dymos.examples.brachistochrone.brachistochrone_ode import BrachistochroneODE

    problem = om.Problem()
    problem.driver = (
        om.pyOptSparseDriver(optimizer="IPOPT")
        if _has("pyoptsparse")
        else (om.ScipyOptimizeDriver(optimizer="SLSQP", tol=1e-10))
    )
    transcription = dm.Radau(num_segments=INTERVALS, order=3)
    trajectory = problem.model.add_subsystem("traj", dm.Trajectory())
    phase = trajectory.add_phase(
        "phase0", dm.Phase(ode_class=BrachistochroneODE, transcription=transcription)
    )
    phase.set_time_options(fix_initial=True, duration_bounds=(0.5, 10))
    phase.add_state("x", fix_initial=True, fix_final=True)
    phase.add_state("y", fix_initial=True, fix_final=True)
    phase.add_state("v", fix_initial=True, fix_final=False)
    phase.add_control(
        "theta", continuity=True, rate_continuity=True, units="deg", lower=0.01, upper=179.9
    )
    phase.add_parameter("g", units="m/s**2", val=G, opt=False)
    phase.add_objective("time", loc="final", scaler=10)
    problem.setup(check=False)
    problem.set_val("traj.phase0.t_initial", 0.0)
    problem.set_val("traj.phase0.t_duration", 2.0)
    problem.set_val("traj.phase0.states:x", phase.interp("x", [X0, X1]))
    problem.set_val("traj.phase0.states:y", phase.interp("y", [Y0, Y1]))
    problem.set_val("traj.phase0.states:v", phase.interp("v", [0, 9.9]))
    problem.set_val("traj.phase0.controls:theta", phase.interp("theta", [5, 100]))
    dm.run_problem(problem, run_driver=True, simulate=False)
    return float(problem.get_val("traj.phase0.timeseries.time")[-1, 0])


def _has(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def brach_ocp_time() -> float:
    """brach-ocp: the default solve (collocation, time form from rest, accuracy 1e-8)."""
    import brach_ocp as bo

    solution = bo.solve(bo.Problem.benchmark())
    assert solution.success, solution.message
    return solution.final_time


PEERS = (
    ("brach-ocp", "-e .", ("brach_ocp", "brach_ocp.api"), brach_ocp_time),  # api: lazy import
    ("rockit", "rockit-meco", ("rockit",), rockit_time),
    ("dymos", "dymos", ("dymos", "openmdao.api", "dymos.examples.brachistochrone"), dymos_time),
)


def main() -> None:
    """Print one line per peer."""
    reference = cycloid_time()
    print(f"cycloid (closed form): T = {reference:.12f} s")
    for name, package, modules, solve in PEERS:
        if not all(_has(module) for module in modules):
            print(f"{name}: skipped (not installed: pip install {package})")
            continue
        for module in modules:
            importlib.import_module(module)  # imports are not part of the solve
        start = time.process_time()
        with (
            tempfile.TemporaryDirectory() as scratch,  # dymos writes reports where it runs
            contextlib.chdir(scratch),
            contextlib.redirect_stdout(io.StringIO()),
        ):
            final_time = solve()
        cpu = (time.process_time() - start) * 1e3
        error = abs(final_time / reference - 1)
        print(
            f"{name}: first solve {cpu:.0f} ms CPU, T = {final_time:.12f} s, "
            f"relative error {error:.1e}"
        )


if __name__ == "__main__":
    main()
