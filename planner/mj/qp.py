"""MJTF as a Drake `MathematicalProgram` QP over the polynomial coefficients (Eq. 3.9–3.14).

This is the seed's own formulation — coefficients as decision variables, via points and
C² continuity as named linear equalities — kept for what the banded solver cannot do:
inequality constraints (speed and acceleration bounds at sample times). It also serves as
a second, independently formulated solver: both agree to 1e-9.

The solver is chosen deliberately, never by `ChooseBestSolver`: for an equality-only QP
that picks Drake's dense EqualityConstrainedQPSolver, thousands of times too slow here
(measured: 1.2 s at 50 via points, over 4 minutes at 200). Clarabel (interior point)
is the default; OSQP is available.

Conditioning: the program is built in normalized units (time in units of the median
segment duration, positions in units of the via points' extent) and per-segment
normalized coefficients, so its entries stay within a few orders of magnitude.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InfeasibleError, InputError, SolverError
from planner.mj import _validate, basis
from planner.mj.trajectory import Trajectory

#: Largest primal residual (normalized units) accepted from OSQP: above it, polishing failed.
OSQP_POLISHED_RESIDUAL = 1e-9

#: Samples per segment at which bounds are enforced by default (plus the via times).
DEFAULT_SAMPLES_PER_SEGMENT = 8


@dataclass(frozen=True)
class MjtfProgram:
    """A built MJTF program and what is needed to read its solution.

    Attributes:
        program: the `MathematicalProgram`.
        coefficients: decision variables, shape (m, 6, d), normalized and scaled.
        times: via times (s), shape (n,).
        offset, length, duration: the normalization x = offset + length·x̃, t = t0 + T·t̃
            (T, the time unit, is the median segment duration).
        equalities, bounds: named constraint bindings (for diagnostics and duals).
    """

    program: object
    coefficients: np.ndarray
    times: np.ndarray
    offset: np.ndarray
    length: float
    duration: float
    equalities: tuple
    bounds: tuple


@dataclass(frozen=True)
class QpInfo:
    """How a MathematicalProgram MJTF was solved."""

    solver: str
    status: str
    solve_time: float
    built: MjtfProgram
    result: object
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray


def _row(order: int, s: float) -> np.ndarray:
    """Row r with r·c = dʳx/dsʳ at s for normalized coefficients c (length 6)."""
    powers = np.arange(6)
    dmat = basis.derivative_matrix(5, order)
    return (s ** powers) @ dmat


def build_mjtf_program(
    times, points, start, end, *, weights=None, velocity_bounds=None,
    acceleration_bounds=None, sample_times=None,
) -> MjtfProgram:
    """Builds the MJTF QP; see `planner.mj.mjtf` for the arguments (validated there)."""
    from pydrake.solvers import MathematicalProgram

    t = np.asarray(times, dtype=float)
    pts = np.asarray(points, dtype=float)
    n, d = pts.shape
    m = n - 1
    # Time unit: the median segment duration, so normalized durations are about 1.
    duration = float(np.median(np.diff(t)))
    offset = pts.mean(axis=0)
    length = float(np.max(np.abs(pts - offset)))
    length = length if length > 0 else 1.0
    p = (pts - offset) / length
    h = np.diff(t) / duration  # normalized durations
    (v0, a0), (vf, af) = start, end
    # Velocities scale by T/L, accelerations by T²/L.
    vscale, ascale = duration / length, duration**2 / length

    prog = MathematicalProgram()
    c = prog.NewContinuousVariables(m * 6 * d, "c").reshape(m, 6, d)
    eye = np.eye(d)
    gram = np.kron(basis.G5, eye)
    for i in range(m):
        binding = prog.AddQuadraticCost(gram / h[i] ** 5, np.zeros(6 * d), c[i].ravel(),
                                        is_convex=True)
        binding.evaluator().set_description(f"jerk of segment {i}")

    r0, r1, r2 = (_row(k, 0.0) for k in range(3))
    e0, e1, e2 = (_row(k, 1.0) for k in range(3))
    hard = np.ones(n, dtype=bool) if weights is None else ~np.isfinite(weights)
    equalities = []

    def equality(rows, rhs, variables, name):
        a = np.kron(np.atleast_2d(rows), eye)
        b = np.asarray(rhs, dtype=float).reshape(-1)
        binding = prog.AddLinearEqualityConstraint(a, b, variables)
        binding.evaluator().set_description(name)
        equalities.append(binding)

    # Start and end states: x(0), ẋ(0), ẍ(0) and the same at t_f.
    start_rows, start_rhs = [r1 / h[0], r2 / h[0] ** 2], [v0 * vscale, a0 * ascale]
    if hard[0]:
        start_rows.insert(0, r0)
        start_rhs.insert(0, p[0])
    equality(np.array(start_rows), np.array(start_rhs), c[0].ravel(),
             "start: " + ("position, " if hard[0] else "") + "velocity, acceleration")
    end_rows, end_rhs = [e1 / h[-1], e2 / h[-1] ** 2], [vf * vscale, af * ascale]
    if hard[-1]:
        end_rows.insert(0, e0)
        end_rhs.insert(0, p[-1])
    equality(np.array(end_rows), np.array(end_rhs), c[-1].ravel(),
             "end: " + ("position, " if hard[-1] else "") + "velocity, acceleration")
    # Interior via points: position (hard ones), and C² continuity.
    zeros = np.zeros(6)
    for i in range(1, n - 1):
        pair = np.concatenate([c[i - 1].ravel(), c[i].ravel()])
        rows = [np.concatenate([e0, -r0]),
                np.concatenate([e1 / h[i - 1], -r1 / h[i]]),
                np.concatenate([e2 / h[i - 1] ** 2, -r2 / h[i] ** 2])]
        rhs = [np.zeros(d)] * 3
        name = f"via point {i}: continuity of position, velocity, acceleration"
        if hard[i]:
            rows.insert(0, np.concatenate([zeros, r0]))
            rhs.insert(0, p[i])
            name = f"via point {i}: position and continuity"
        equality(np.array(rows), np.array(rhs), pair, name)
    # Soft via points: ½ w_i ‖x(t_i) − x_i‖² (in physical units: w·L²·x̃ error²; the jerk
    # term is L²/T⁵ J̃, so the normalized weight is wn = w·T⁵). Written with a scaled
    # deviation variable e = √wn·(x̃(t_i) − p̃_i), cost ½‖e‖² and the equality
    # x̃(t_i) − e/√wn = p̃_i: the entries stay O(1) however large w is, and w → ∞ tends
    # smoothly to the hard constraint. (A cost wn·aᵀa puts wn in the Hessian next to
    # O(1) jerk terms; with wn ≳ 1e10 Clarabel and OSQP then report success at a point
    # whose objective is visibly above the optimum.)
    if weights is not None:
        for i in np.flatnonzero(np.isfinite(weights)):
            if weights[i] == 0:
                continue
            seg, row = (i, r0) if i < m else (m - 1, e0)
            dev = prog.NewContinuousVariables(d, f"soft_deviation_{i}")
            binding = prog.AddQuadraticCost(np.eye(d), np.zeros(d), dev, is_convex=True)
            binding.evaluator().set_description(f"soft via point {i}")
            a = np.hstack([np.kron(row[None, :], eye),
                           -np.eye(d) / np.sqrt(weights[i] * duration**5)])
            binding = prog.AddLinearEqualityConstraint(
                a, p[i], np.concatenate([c[seg].ravel(), dev]))
            binding.evaluator().set_description(f"soft via point {i}: deviation")
            equalities.append(binding)

    bounds = []
    if velocity_bounds is not None or acceleration_bounds is not None:
        samples = _sample_times(t, sample_times)
        seg = np.clip(np.searchsorted(t, samples, side="right") - 1, 0, m - 1)
        s = np.clip((samples - t[seg]) / np.diff(t)[seg], 0.0, 1.0)
        for order, limit, scale, what in (
            (1, velocity_bounds, vscale, "velocity"),
            (2, acceleration_bounds, ascale, "acceleration"),
        ):
            if limit is None:
                continue
            lim = _validate.vector(limit, d, f"{what}_bounds")
            if np.any(lim <= 0):
                k = int(np.argmax(lim <= 0))
                raise InputError("bounds must be positive", name=f"{what}_bounds",
                                 index=k, value=lim[k], valid="> 0")
            for i in np.unique(seg):
                rows = np.array([_row(order, sv) / h[i] ** order for sv in s[seg == i]])
                a = np.kron(rows, eye)
                ub = np.tile(lim * scale, rows.shape[0])
                binding = prog.AddLinearConstraint(a, -ub, ub, c[i].ravel())
                binding.evaluator().set_description(f"{what} bound in segment {i}")
                bounds.append(binding)
    return MjtfProgram(prog, c, t, offset, length, duration, tuple(equalities), tuple(bounds))


def _sample_times(t: np.ndarray, sample_times) -> np.ndarray:
    if sample_times is None:
        k = DEFAULT_SAMPLES_PER_SEGMENT
        frac = np.arange(k) / k
        samples = (t[:-1, None] + np.diff(t)[:, None] * frac[None, :]).ravel()
        return np.append(samples, t[-1])
    samples = np.atleast_1d(_validate.float_array(sample_times, "sample_times"))
    if samples.ndim != 1 or samples.size == 0:
        # No sample time would mean no bound at all: the bound would be ignored silently.
        raise InputError("bounds need at least one sample time", name="sample_times",
                         value=samples.shape,
                         valid="a non-empty 1-D array of times (s), or None for 8 per "
                               "segment plus the via times")
    _validate.finite(samples, "sample_times")
    outside = (samples < t[0]) | (samples > t[-1])
    if outside.any():
        i = int(np.argmax(outside))
        raise InputError("outside the trajectory", name="sample_times", index=i,
                         value=samples[i], valid=f"[{t[0]:.9g}, {t[-1]:.9g}] s")
    return samples


def solve_mjtf_program(built: MjtfProgram, solver: str = "clarabel") -> Trajectory:
    """Solves a built MJTF program with Clarabel or OSQP; raises on any failure."""
    from pydrake.solvers import ClarabelSolver, OsqpSolver, SolutionResult, SolverOptions

    options = SolverOptions()
    if solver == "clarabel":
        engine = ClarabelSolver()
        for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "tol_ktratio"):
            options.SetOption(engine.solver_id(), key, 1e-12)
        options.SetOption(engine.solver_id(), "max_iter", 500)
    elif solver == "osqp":
        engine = OsqpSolver()
        # ADMM to a moderate tolerance, then OSQP's polishing step solves the KKT system of
        # the identified active set exactly; tighter ADMM tolerances stall (measured).
        # Polishing solves a regularized KKT system and removes the regularization by
        # iterative refinement: with velocity and acceleration bounds both active, 10
        # refinement steps left a residual of ~5e-9 (unpolished); 50 reach ~1e-14.
        for key, value in (("eps_abs", 1e-5), ("eps_rel", 1e-5), ("max_iter", 20000),
                           ("polishing", 1), ("polish_refine_iter", 50)):
            options.SetOption(engine.solver_id(), key, value)
    else:
        raise InputError("unknown solver", name="solver", value=solver,
                         valid="'clarabel', 'osqp'")
    result = engine.Solve(built.program, None, options)
    status = result.get_solution_result()
    if status in (SolutionResult.kInfeasibleConstraints,
                  SolutionResult.kInfeasibleOrUnbounded):
        raise InfeasibleError(
            f"{solver}: the bounds cannot hold with these via points and times",
            program=built.program, result=result)
    if not result.is_success():
        raise SolverError(f"{solver} failed: {status}", program=built.program,
                          result=result)
    if solver == "osqp" and result.get_solver_details().primal_res > OSQP_POLISHED_RESIDUAL:
        raise SolverError(
            "osqp: the solution was not polished (primal residual "
            f"{result.get_solver_details().primal_res:.2e}), so it is only ADMM-accurate; "
            "use solver='clarabel'", program=built.program, result=result)
    c = result.GetSolution(built.coefficients.ravel()).reshape(built.coefficients.shape)
    c = c * built.length
    c[:, 0, :] += built.offset
    times = built.times
    trajectory = Trajectory(times, c)
    positions, velocities, accelerations = (trajectory.eval(times, k) for k in range(3))
    info = QpInfo(solver=solver, status=str(status), solve_time=_solve_time(result),
                  built=built, result=result, positions=positions, velocities=velocities,
                  accelerations=accelerations)
    return Trajectory(times, c, info)


def _solve_time(result) -> float:
    try:
        return float(result.get_solver_details().solve_time)
    except AttributeError:
        return float("nan")


def mjtf_program(times, points, start, end, *, weights=None, solver="clarabel",
                 velocity_bounds=None, acceleration_bounds=None, sample_times=None):
    """Builds and solves the MJTF QP (inputs already validated by `planner.mj.mjtf`)."""
    built = build_mjtf_program(times, points, start, end, weights=weights,
                               velocity_bounds=velocity_bounds,
                               acceleration_bounds=acceleration_bounds,
                               sample_times=sample_times)
    try:
        return solve_mjtf_program(built, solver)
    except InfeasibleError as exc:
        hints = _exceeded_bounds(times, points, start, end, weights, velocity_bounds,
                                 acceleration_bounds, sample_times)
        raise InfeasibleError(
            f"{exc.args[0]} (the unbounded minimum-jerk trajectory breaks them; largest "
            "first)",
            program=exc.program, result=exc.result, names=hints) from None


def _exceeded_bounds(times, points, start, end, weights, velocity_bounds,
                     acceleration_bounds, sample_times, most: int = 5) -> list:
    """Where the unbounded (banded) solution breaks the bounds: the likely culprits."""
    from planner.mj.banded import solve_states, trajectory_from_states

    t = np.asarray(times, dtype=float)
    pts = np.asarray(points, dtype=float)
    free = trajectory_from_states(t, solve_states(np.diff(t), pts, start, end,
                                                  weights=weights), "banded")
    samples = _sample_times(t, sample_times)
    hints = []
    for order, limit, what, unit in ((1, velocity_bounds, "velocity", "unit/s"),
                                     (2, acceleration_bounds, "acceleration", "unit/s²")):
        if limit is None:
            continue
        lim = _validate.vector(limit, pts.shape[1], f"{what}_bounds")
        values = free.eval(samples, order)
        excess = np.abs(values) / lim
        for i, k in zip(*np.nonzero(excess > 1.0), strict=True):
            hints.append((excess[i, k], f"{what} of axis {k} at t={samples[i]:.4f} s: "
                                        f"{values[i, k]:.6g} {unit} (bound {lim[k]:.6g})"))
    hints.sort(key=lambda item: -item[0])
    return [text for _, text in hints[:most]]
