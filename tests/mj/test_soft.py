"""Soft via points (§8.2 of the seed): J = ½∫‖x⃛‖² + ½ Σ w_i ‖x(t_i) − x_i‖²."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner.mj import mjtf
from planner.mj.banded import solve_states, trajectory_from_states

SOLVERS = ["banded", "clarabel", "osqp"]


def soft_objective(traj, times, points, weights):
    dev = traj.eval(times) - points
    return traj.jerk_cost() + 0.5 * np.sum(weights[:, None] * dev**2)


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_infinite_weights_equal_hard(make_case, solver, rest):
    case = make_case(7, 2, rest=rest)
    hard = mjtf(case.times, case.points, start=case.start, end=case.end)
    for w in (np.full(case.n, np.inf), np.inf):
        soft = mjtf(case.times, case.points, start=case.start, end=case.end, weights=w,
                    solver=solver)
        assert_allclose(soft.coefficients, hard.coefficients, rtol=0,
                        atol=1e-10 * np.max(np.abs(hard.coefficients)))


@pytest.mark.parametrize("solver", SOLVERS)
def test_large_weights_converge_to_hard_like_one_over_w(make_case, solver):
    """The deviation from the hard solution is O(1/w); up to w = 1e12 on all solvers (the
    QP once failed silently there: w in the Hessian next to O(1) jerk terms)."""
    case = make_case(7, 2, rest=False)
    hard = mjtf(case.times, case.points, start=case.start, end=case.end)
    scale = np.max(np.abs(hard.coefficients))
    errors = []
    for w in (1e6, 1e8, 1e10, 1e12):
        soft = mjtf(case.times, case.points, start=case.start, end=case.end,
                    weights=np.full(case.n, w), solver=solver)
        errors.append(np.max(np.abs(soft.coefficients - hard.coefficients)) / scale)
    errors = np.array(errors)
    # Each factor 100 in w divides the deviation by ~100 (1/w convergence).
    assert_allclose(errors[1:] / errors[:-1], 0.01, rtol=0.05)
    assert errors[-1] < 1e-7


@pytest.mark.parametrize("w", [1e-2, 1.0, 1e3, 1e8, 1e12], ids=lambda w: f"w={w:g}")
@pytest.mark.parametrize("solver", ["clarabel", "osqp"])
def test_qp_objective_equals_banded(make_case, rng, solver, w):
    case = make_case(9, 3, rest=False)
    weights = w * 10.0 ** rng.uniform(-1, 1, size=case.n)
    banded = mjtf(case.times, case.points, start=case.start, end=case.end, weights=weights)
    qp = mjtf(case.times, case.points, start=case.start, end=case.end, weights=weights,
              solver=solver)
    assert_allclose(soft_objective(qp, case.times, case.points, weights),
                    soft_objective(banded, case.times, case.points, weights), rtol=1e-10)
    assert_allclose(qp.coefficients, banded.coefficients, rtol=0,
                    atol=1e-9 * np.max(np.abs(banded.coefficients)))


@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_soft_solution_minimizes_the_soft_objective(make_case, rng, rest):
    """Perturbing the free states (interior velocity/acceleration, soft positions) of the
    solution never lowers J + ½Σw‖x(t_i) − x_i‖²: the objective is a convex quadratic and
    the solution its minimizer, so the increase is ½δᵀHδ ≥ 0 (up to rounding)."""
    case = make_case(8, 2, rest=rest)
    w = 10.0 ** rng.uniform(-1, 2, size=case.n)
    w[3] = np.inf
    sol = mjtf(case.times, case.points, start=case.start, end=case.end, weights=w)
    finite = np.isfinite(w)
    base = soft_objective(sol, case.times[finite], case.points[finite], w[finite])
    z = np.stack([sol.info.positions, sol.info.velocities, sol.info.accelerations])
    free = np.zeros(z.shape, dtype=bool)
    free[1:, 1:-1] = True
    free[0, finite] = True
    for size in (1e-6, 1e-3, 1e-1):
        for _ in range(20):
            zp = z + np.where(free, size * rng.normal(size=z.shape), 0.0)
            traj = trajectory_from_states(case.times, zp, "perturbed")
            value = soft_objective(traj, case.times[finite], case.points[finite], w[finite])
            assert value >= base * (1 - 1e-13), f"lower objective at perturbation {size}"
    # And the state-level solve is that minimizer: positions match the info.
    (v0, a0), (vf, af) = case.ends()
    z2 = solve_states(np.diff(case.times), case.points, (v0, a0), (vf, af), weights=w)
    assert_allclose(z2, z, rtol=0, atol=1e-14 * np.max(np.abs(z)))


def test_hard_points_of_a_soft_problem_are_interpolated(make_case):
    case = make_case(6, 3)
    w = np.array([np.inf, 1.0, np.inf, 0.0, 5.0, np.inf])
    traj = mjtf(case.times, case.points, weights=w)
    hard = np.isinf(w)
    assert_allclose(traj.eval(case.times[hard]), case.points[hard], rtol=0, atol=1e-13)
    # Soft points are missed (finite weight), and a zero weight ignores its point.
    assert np.all(np.abs(traj.eval(case.times[~hard]) - case.points[~hard]).max(axis=1)
                  > 1e-6)


def test_zero_weight_ends_with_positive_interior_weights_solve(make_case):
    """Free end positions are determined by the interior points and end conditions."""
    case = make_case(6, 2)
    w = np.array([0.0, 1.0, 2.0, 1.0, 3.0, 0.0])
    trajs = [mjtf(case.times, case.points, weights=w, solver=s) for s in SOLVERS]
    for traj in trajs[1:]:
        assert_allclose(traj.coefficients, trajs[0].coefficients, rtol=0,
                        atol=1e-9 * np.max(np.abs(trajs[0].coefficients)))
