"""MJTO as a `MathematicalProgram` NLP over log durations, solved by SNOPT or IPOPT.

`build_mjto_program` builds the program (J*(h) as a cost with its exact gradient,
Σh = T, h ≥ h_min); `solve` runs SNOPT or IPOPT on it from given durations. pydrake is
imported only here, and only when a program is built.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from planner.errors import SolverError
from planner.mj.optimal_times.strategy import Outcome, Problem, certify

#: SNOPT's major-iteration limit before the exact-Hessian Newton method takes over.
SNOPT_ITERATION_LIMIT = 200

#: IPOPT's iteration limit before the exact-Hessian Newton method takes over. IPOPT sees
#: no Hessian (Drake gives it a limited-memory quasi-Newton approximation); on via points
#: planted on one point-to-point motion (n ≥ 20) it wanders for thousands of iterations.
IPOPT_ITERATION_LIMIT = 500


@dataclass(frozen=True)
class MjtoProgram:
    """The MJTO nonlinear program over u = log(h / unit) and what is needed to read it.

    Attributes:
        program: the `MathematicalProgram`.
        log_durations: decision variables u (n-1,).
        unit: the time unit (T/(n-1), seconds): h = unit·exp(u).
        history: J* at every cost evaluation, appended to as the program is solved.
    """

    program: object
    log_durations: np.ndarray
    unit: float
    history: list

    def initial_guess(self, h) -> np.ndarray:
        """Decision-variable values u = log(h/unit) of durations h (seconds)."""
        return np.log(np.asarray(h, dtype=float) / self.unit)


def build_mjto_program(problem: Problem) -> MjtoProgram:
    """The NLP: min log J*(h) s.t. Σ h = T, h ≥ h_min, with h = unit·exp(u).

    The cost is a Python function that returns J* with its exact gradient (envelope
    theorem) as an `AutoDiffXd`, so SNOPT/IPOPT see exact first derivatives. log J* and
    log durations make the problem scale-free.
    """
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue
    from pydrake.solvers import MathematicalProgram

    m = problem.points.shape[0] - 1
    unit = problem.duration / m
    history = []

    def log_cost(u):
        if u.dtype == object:
            values, du = ExtractValue(u).reshape(-1), ExtractGradient(u)
        else:
            values, du = np.asarray(u, dtype=float), None
        h = np.exp(values) * unit
        cost, grad = problem.cost(h)
        history.append(cost)
        if du is None:
            return np.log(cost)
        return AutoDiffXd(np.log(cost), (grad * h / cost) @ du)

    prog = MathematicalProgram()
    u = prog.NewContinuousVariables(m, "log_duration")
    def total(u):
        if u.dtype == object:
            values, du = ExtractValue(u).reshape(-1), ExtractGradient(u)
            e = np.exp(values)
            return np.array([AutoDiffXd(e.sum(), e @ du)])
        return np.array([np.exp(np.asarray(u, dtype=float)).sum()])

    prog.AddCost(log_cost, vars=u).evaluator().set_description("log of J*(h)")
    # Σ exp(u) = m, with its exact gradient (a symbolic sum takes 15 s to build at
    # n = 10,000).
    prog.AddConstraint(total, [float(m)], [float(m)], u).evaluator() \
        .set_description("durations sum to the total duration")
    prog.AddBoundingBoxConstraint(np.log(problem.h_min / unit),
                                  np.log(problem.duration / unit), u).evaluator() \
        .set_description("minimum segment duration")
    return MjtoProgram(prog, u, unit, history)


def solve(problem: Problem, h0, method, tolerance, max_iterations) -> Outcome:
    from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

    built = build_mjto_program(problem)
    options = SolverOptions()
    if method == "snopt":
        solver = SnoptSolver()
        sid = solver.solver_id()
        options.SetOption(sid, "Major optimality tolerance", tolerance)
        options.SetOption(sid, "Major feasibility tolerance", 1e-12)
        limit = min(max_iterations, SNOPT_ITERATION_LIMIT)
        options.SetOption(sid, "Major iterations limit", limit)
        options.SetOption(sid, "Iterations limit", 50 * limit)
    else:
        solver = IpoptSolver()
        sid = solver.solver_id()
        options.SetOption(sid, "tol", tolerance)
        options.SetOption(sid, "max_iter", min(max_iterations, IPOPT_ITERATION_LIMIT))
        options.SetOption(sid, "print_level", 0)
    if not solver.available():  # pragma: no cover - both ship with the drake wheel
        raise SolverError(f"{method} is not available in this drake build")
    # Drake logs a warning when IPOPT stops at its iteration limit; that stop is expected
    # here (the Newton method finishes the solve) and recorded in the returned status.
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)
    try:
        result = solver.Solve(built.program, built.initial_guess(h0), options)
    finally:
        drake_log.setLevel(level)
    h = np.exp(result.GetSolution(built.log_durations)) * built.unit
    h *= problem.duration / h.sum()
    status = str(result.get_solution_result()).replace("SolutionResult.", "")
    # An iteration limit at a point MJTO certifies (`certify`: equal free gradient
    # components, or a positive definite Newton model predicting no decrease at working
    # precision) is a solution; the same test decides whether the Newton method
    # continues (`planner.mj.optimal_times`), so the two never disagree.
    predicted, certified = certify(problem, h)
    success = result.is_success() or certified
    if success and not result.is_success():
        status += (" (optimality certified at working precision: predicted relative "
                   f"decrease {predicted:.1e})")
    return Outcome(h, status, success, len(built.history), built.history, built.program,
                    result)
