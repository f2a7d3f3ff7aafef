"""Two solvers, one answer: the banded state solve against the seed's coefficient-form QP
(Eq. 3.9–3.14, a Drake MathematicalProgram) solved by Clarabel and by OSQP.

Tolerance MJTF_SOLVERS_AGREE (1e-9) relative to the largest normalized coefficient: the QP
is built in normalized units and solved to 1e-12 (Clarabel) or polished to an exact active-set KKT
solve (OSQP); the banded solve is exact to ~1e-14. Observed: ≤ 2e-11.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner.mj import mjtf
from planner.tolerances import MJTF_SOLVERS_AGREE


def assert_same_trajectory(a, b, rtol=MJTF_SOLVERS_AGREE):
    assert_allclose(a.breaks, b.breaks, rtol=0, atol=0)
    scale = np.max(np.abs(b.coefficients))
    assert_allclose(a.coefficients, b.coefficients, rtol=0, atol=rtol * scale)


def soft_weights(rng, n):
    """Weights over four decades, one hard via point, one zero weight inside."""
    w = 10.0 ** rng.uniform(-1, 3, size=n)
    if n > 2:
        w[rng.integers(1, n - 1)] = np.inf
    if n > 3:
        w[1] = 0.0
    return w


@pytest.mark.parametrize("solver", ["clarabel", "osqp"])
@pytest.mark.parametrize("n", [2, 3, 7, 30])
@pytest.mark.parametrize("d", [1, 3])
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_qp_equals_banded_hard(make_case, solver, n, d, rest):
    case = make_case(n, d, rest=rest)
    banded = mjtf(case.times, case.points, start=case.start, end=case.end)
    qp = mjtf(case.times, case.points, start=case.start, end=case.end, solver=solver)
    assert banded.info.solver == "banded" and qp.info.solver == solver
    assert_same_trajectory(qp, banded)
    assert_allclose(qp.info.velocities, banded.info.velocities, rtol=0,
                    atol=MJTF_SOLVERS_AGREE * np.max(np.abs(banded.info.velocities)) + 1e-12)


@pytest.mark.parametrize("solver", ["clarabel", "osqp"])
@pytest.mark.parametrize("n", [2, 3, 7, 30])
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_qp_equals_banded_soft(make_case, rng, solver, n, rest):
    case = make_case(n, 3, rest=rest)
    w = soft_weights(rng, n)
    banded = mjtf(case.times, case.points, start=case.start, end=case.end, weights=w)
    qp = mjtf(case.times, case.points, start=case.start, end=case.end, weights=w,
              solver=solver)
    assert_same_trajectory(qp, banded)
    assert_allclose(qp.info.positions, banded.info.positions, rtol=0,
                    atol=MJTF_SOLVERS_AGREE * np.max(np.abs(case.points)))


def test_auto_solver_is_banded_without_bounds_and_clarabel_with(make_case):
    case = make_case(5, 2)
    assert mjtf(case.times, case.points).info.solver == "banded"
    bounded = mjtf(case.times, case.points, velocity_bounds=1e3)
    assert bounded.info.solver == "clarabel"


def test_qp_program_keeps_named_constraints(make_case):
    case = make_case(4, 2)
    traj = mjtf(case.times, case.points, solver="clarabel", velocity_bounds=1e3)
    built = traj.info.built
    names = [b.evaluator().get_description() for b in built.equalities]
    assert names[0].startswith("start") and names[1].startswith("end")
    assert names[2:] == [f"via point {i}: position and continuity" for i in (1, 2)]
    assert all(b.evaluator().get_description().startswith("velocity bound")
               for b in built.bounds)
