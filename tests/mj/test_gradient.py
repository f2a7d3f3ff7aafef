"""The MJTO gradient and Hessian of J*(h): finite differences, and the envelope theorem
checked against the KKT multipliers of the seed's coefficient-form QP."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner.mj import optimal_cost
from planner.mj.qp import build_mjtf_program

# Central differences with a relative step δ = 1e-5·h_i: truncation error ~δ²·J'''/6
# (≈1e-10 relative for J* ∝ h⁻⁵), rounding ~eps·J/δ (≈1e-11 relative). Observed ≤ 2e-9.
FD_STEP = 1e-5
RTOL_FD_GRADIENT = 1e-7
RTOL_FD_HESSIAN = 1e-6


def random_cost_problem(rng, n, d, rest, spread=(0.3, 1.5)):
    h = rng.uniform(*spread, size=n - 1)
    points = rng.normal(size=(n, d))
    if rest:
        return h, points, None, None
    return (h, points, (rng.normal(size=d), rng.normal(size=d)),
            (rng.normal(size=d), rng.normal(size=d)))


@pytest.mark.parametrize("n", [2, 3, 5, 12, 40])
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_gradient_and_hessian_equal_finite_differences(rng, n, rest):
    h, points, start, end = random_cost_problem(rng, n, 3, rest)
    cost, grad, hess = optimal_cost(h, points, start, end, derivatives=2)
    assert_allclose(optimal_cost(h, points, start, end, derivatives=0), cost, rtol=1e-15)
    fd_grad = np.empty_like(h)
    fd_hess = np.empty((h.size, h.size))
    for i in range(h.size):
        step = np.zeros_like(h)
        step[i] = FD_STEP * h[i]
        plus, minus = h + step, h - step
        fd_grad[i] = (optimal_cost(plus, points, start, end, derivatives=0)
                      - optimal_cost(minus, points, start, end, derivatives=0)) / (2 * step[i])
        fd_hess[:, i] = (optimal_cost(plus, points, start, end)[1]
                         - optimal_cost(minus, points, start, end)[1]) / (2 * step[i])
    assert_allclose(grad, fd_grad, rtol=RTOL_FD_GRADIENT)
    assert_allclose(hess, fd_hess, rtol=0, atol=RTOL_FD_HESSIAN * np.max(np.abs(hess)))
    assert_allclose(hess, hess.T, rtol=0, atol=1e-12 * np.max(np.abs(hess)))


def exact_gradient(exact, h, points):
    """∂J*/∂h_i by central differences of the *exact* J* (rational arithmetic, relative
    step 1e-9 taken exactly): truncation ~1e-18, no rounding. One axis."""
    hf = [Fraction(float(x)) for x in h]

    def cost(durations):
        times = [Fraction(0)]
        for x in durations:
            times.append(times[-1] + x)
        return exact(times, points, exact_cost=True)[2]

    grad = np.empty(len(h))
    for i in range(len(h)):
        delta = hf[i] / 10**9
        plus, minus = list(hf), list(hf)
        plus[i] += delta
        minus[i] -= delta
        grad[i] = float((cost(plus) - cost(minus)) / (2 * delta))
    return float(cost(hf)), grad


def short_segment_problem(rng, ratio):
    """Five segments of ~1 s with the middle one `ratio` s; positions of a smooth walk."""
    h = np.array([1.0, 0.7, ratio, 1.3, 0.9])
    steps = rng.normal(size=h.size + 1) * np.r_[1.0, h]
    return h, np.cumsum(steps)


@pytest.mark.parametrize(
    "ratio",
    [1e-1, 1e-2, 1e-3,
     pytest.param(1e-4, marks=pytest.mark.xfail(strict=True, reason=(
         "gradient of J* w.r.t. a short segment loses precision like eps/ratio³ "
         "(measured 1e-3 relative at ratio 1e-4, 0.27 at 1e-5): the envelope formula at "
         "fixed physical states cancels O(h·v) terms down to O(h³·jerk); so mjto refuses "
         "a min_duration below 1e-3 of the mean segment duration")))],
)
def test_gradient_with_a_short_segment_against_exact_arithmetic(rng, exact, ratio):
    """J* and ∂J*/∂h next to a segment `ratio` times shorter than its neighbours, against
    exact rational arithmetic. J* stays precise (normalized coefficients): ≤ 1e-10. The
    gradient should be good to 1e-6 down to ratio 1e-4; it is down to 1e-3 (MJTO's default
    minimum duration is 1e-3 of the mean)."""
    h, points = short_segment_problem(rng, ratio)
    cost, grad = optimal_cost(h, points)
    exact_cost, exact_grad = exact_gradient(exact, h, points)
    assert_allclose(cost, exact_cost, rtol=1e-10)
    assert_allclose(grad, exact_grad, rtol=1e-6)


# ------------------------------------------------------ envelope theorem vs KKT
def lagrangian(built, primal, duals):
    """L = Σ costs(c) − Σ λᵀ(A c − b) of a built MJTF program at fixed (c, λ), using the
    program's own cost and constraint data (Drake's sign convention: ∇f = Aᵀλ)."""
    prog = built.program

    def values(binding):
        idx = [prog.FindDecisionVariableIndex(v) for v in binding.variables()]
        return primal[idx]

    total = sum(b.evaluator().Eval(values(b))[0] for b in prog.quadratic_costs())
    for binding, lam in zip(built.equalities, duals, strict=True):
        ev = binding.evaluator()
        total -= lam @ (ev.GetDenseA() @ values(binding) - ev.lower_bound())
    return total


@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_envelope_gradient_equals_lagrangian_derivative_from_kkt_multipliers(rng, rest):
    """∂J*/∂h_i = ∂L/∂h_i at the optimal (c*, λ*), L the Lagrangian of the coefficient QP.

    The QP is built by `build_mjtf_program`, solved by Clarabel, its multipliers read with
    `GetDualSolution`. ∂L/∂h_i is a central difference of the *program data* rebuilt at
    h ± δe_i with c*, λ* held fixed. The program is normalized (time unit T = median
    segment duration, length unit L); its normalized coefficients do not depend on T, and
    J = L²/T⁵·J̃, so ∂J*/∂h = L²/T⁶·∂J̃*/∂h̃ at a fixed T. To keep T fixed under every
    perturbation, three durations tie at the median (perturbing one leaves the median).
    """
    from pydrake.solvers import ClarabelSolver, SolverOptions

    d = 3
    h = rng.permutation([0.3, 0.6, 1.0, 1.0, 1.0, 1.7, 2.4])
    points = rng.normal(size=(h.size + 1, d))
    zero = (np.zeros(d), np.zeros(d))
    start, end = (zero, zero) if rest else (
        (rng.normal(size=d), rng.normal(size=d)), (rng.normal(size=d), rng.normal(size=d)))
    times = np.concatenate([[0.0], np.cumsum(h)])
    built = build_mjtf_program(times, points, start, end)
    assert built.duration == 1.0

    solver = ClarabelSolver()
    options = SolverOptions()
    for key in ("tol_gap_abs", "tol_gap_rel", "tol_feas", "tol_ktratio"):
        options.SetOption(solver.solver_id(), key, 1e-12)
    result = solver.Solve(built.program, None, options)
    assert result.is_success()
    primal = result.GetSolution(built.program.decision_variables())
    duals = [result.GetDualSolution(b) for b in built.equalities]

    # Stationarity with these multipliers (so the sign convention and data are right):
    # ∇J̃(c*) = Σ Aᵀλ.
    prog = built.program
    grad_cost = np.zeros(primal.size)
    constraint_force = np.zeros(primal.size)
    for b in prog.quadratic_costs():
        idx = [prog.FindDecisionVariableIndex(v) for v in b.variables()]
        grad_cost[idx] += b.evaluator().Q() @ primal[idx] + b.evaluator().b()
    for b, lam in zip(built.equalities, duals, strict=True):
        idx = [prog.FindDecisionVariableIndex(v) for v in b.variables()]
        constraint_force[idx] += b.evaluator().GetDenseA().T @ lam
    assert_allclose(grad_cost, constraint_force, rtol=0,
                    atol=1e-9 * np.max(np.abs(grad_cost)))

    # At the optimum L = J̃*: the QP's optimal cost is the banded one.
    scale = built.length**2 / built.duration**5
    cost, grad = optimal_cost(h, points, start, end)
    assert_allclose(scale * lagrangian(built, primal, duals), cost, rtol=1e-10)

    kkt_grad = np.empty_like(h)
    for i in range(h.size):
        delta = 1e-6 * h[i]
        sides = []
        for sign in (1, -1):
            hp = h.copy()
            hp[i] += sign * delta
            rebuilt = build_mjtf_program(np.concatenate([[0.0], np.cumsum(hp)]), points,
                                         start, end)
            assert rebuilt.duration == built.duration and rebuilt.length == built.length
            sides.append(lagrangian(rebuilt, primal, duals))
        kkt_grad[i] = scale / built.duration * (sides[0] - sides[1]) / (2 * delta)
    # Clarabel's multipliers are accurate to ~1e-9 of the largest one (observed 1.4e-9).
    assert_allclose(kkt_grad, grad, rtol=1e-5, atol=1e-7 * np.max(np.abs(grad)))


# ----------------------------------------------- grouped and matrix-free Hessian
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_hessian_product_and_groups_equal_the_dense_hessian(rng, rest):
    """hessian_product(V) = H·V and groups=labels → (Qᵀg, QᵀHQ), against the dense H
    (itself checked against finite differences above)."""
    from planner.mj import hessian_product

    h, points, start, end = random_cost_problem(rng, 31, 3, rest)
    cost, grad, hess = optimal_cost(h, points, start, end, derivatives=2)
    vectors = rng.normal(size=(h.size, 3))
    c2, g2, hv = hessian_product(h, points, start, end, vectors=vectors)
    assert c2 == cost and np.array_equal(g2, grad)
    assert_allclose(hv, hess @ vectors, rtol=0, atol=1e-12 * np.max(np.abs(hess)))
    one = hessian_product(h, points, start, end, vectors=vectors[:, 0])[2]
    assert_allclose(one, hv[:, 0], rtol=0, atol=1e-13 * np.max(np.abs(hv)))
    labels = np.repeat(np.arange(6), 5)
    q = np.zeros((h.size, 6))
    q[np.arange(h.size), labels] = 1.0
    for groups in (labels, q):
        c3, g3, h3 = optimal_cost(h, points, start, end, derivatives=2, groups=groups)
        assert c3 == cost
        assert_allclose(g3, q.T @ grad, rtol=1e-13)
        assert_allclose(h3, q.T @ hess @ q, rtol=0, atol=1e-12 * np.max(np.abs(hess)))
    # A time scale per group: d/dc J*(h + Q·diag(h)…) — a non-indicator Q works too.
    scales = q * h[:, None]
    _, g4, h4 = optimal_cost(h, points, start, end, derivatives=2, groups=scales)
    assert_allclose(g4, scales.T @ grad, rtol=1e-13)
    assert_allclose(h4, scales.T @ hess @ scales, rtol=0,
                    atol=1e-12 * np.max(np.abs(scales.T @ hess @ scales)))
