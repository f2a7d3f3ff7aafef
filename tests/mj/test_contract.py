"""The minimum-jerk side of the numerical contract (planner/tolerances.py), each guarantee at
the bound its constant gives and against a reference the planner did not compute:

* VIA_POINT_ERROR: every MJTF solver (banded, soft with hard points, Clarabel, OSQP,
  bounded) and MJTO pass through their hard via points, against the input points;
* MJTO_GRADIENT_SPREAD: at an MJTO optimum the free components of ∂J*/∂h agree, with
  ∂J*/∂h taken by finite differences of a J* computed from scipy's quintic spline;
* MJTO_SOLVERS_AGREE: the MJTO methods reach one cost, each cost checked against that
  same independent J*.

Only the public API of planner.mj is used (the package's modules are being reorganized).
"""

from __future__ import annotations

import numpy as np
import pytest
from _mj_problems import random_problem
from scipy.interpolate import make_interp_spline

from planner.mj import chord_times, mjtf, mjto, optimal_cost
from planner.tolerances import MJTO_GRADIENT_SPREAD, MJTO_SOLVERS_AGREE, VIA_POINT_ERROR

MJTO_METHODS = ["banded", "newton", "snopt", "ipopt"]
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(3)


def scipy_jstar(h, points, start=None, end=None):
    """J* = ½∫‖x⃛‖² of the MJTF through ``points`` with durations h, from scipy's C⁴ quintic
    interpolating spline (collocation on B-splines; shares nothing with planner.mj). The
    jerk is quadratic on each segment, so 3-point Gauss-Legendre integrates its square
    exactly."""
    t = np.concatenate([[0.0], np.cumsum(h)])
    zero = np.zeros(points.shape[1])
    (v0, a0), (vf, af) = start or (zero, zero), end or (zero, zero)
    spline = make_interp_spline(t, points, k=5,
                                bc_type=([(1, v0), (2, a0)], [(1, vf), (2, af)]))
    mid, half = (t[:-1] + t[1:]) / 2, np.diff(t) / 2
    nodes = (mid[:, None] + half[:, None] * _GAUSS_X[None]).ravel()
    jerk2 = np.sum(spline(nodes, 3) ** 2, axis=1).reshape(-1, 3)
    return 0.5 * float(np.sum(jerk2 @ _GAUSS_W * half))


def fd_gradient(h, points, start=None, end=None, rel_step=1e-3):
    """∂J*/∂h_i by the 4-point central difference of `scipy_jstar` (truncation O(step⁴):
    observed error ~5e-11 relative to the mean component, far below 1e-6)."""
    g = np.empty(h.size)
    for i in range(h.size):
        step = rel_step * h[i]
        e = np.zeros(h.size)
        e[i] = step

        def f(k, e=e):
            return scipy_jstar(h + k * e, points, start, end)

        g[i] = (-f(2) + 8 * f(1) - 8 * f(-1) + f(-2)) / (12 * step)
    return g


def spread(g):
    """max |g_i − ḡ| / |ḡ|: the relative spread MJTO_GRADIENT_SPREAD bounds."""
    return float(np.max(np.abs(g - g.mean())) / abs(g.mean()))




def via_error(traj, times, points, extent_of):
    """Largest distance of the trajectory from its via points at their times, relative to
    the extent max |x_i − x_0| of all the via points."""
    extent = np.max(np.abs(extent_of - extent_of[0]))
    return float(np.max(np.abs(traj.eval(times) - points)) / extent)


# ----------------------------------------------------------------- VIA_POINT_ERROR
@pytest.mark.parametrize("offset, scale", [(0.0, 1.0), (10.0, 1.0), (0.0, 1e6),
                                           (1e3, 1e3), (0.0, 1e-6)],
                         ids=["unit", "offset", "large", "offset-large", "small"])
@pytest.mark.parametrize("n", [3, 30, 400])
def test_mjtf_passes_through_its_hard_via_points(rng, n, offset, scale):
    """Banded (hard and soft with some hard points), and for n ≤ 30 Clarabel, OSQP and a
    bounded QP: within VIA_POINT_ERROR of the input points (observed ≤ 8e-14). Via times
    start at 5 s, with neighbouring durations up to 100× apart."""
    h = rng.uniform(0.02, 2.0, size=n - 1)
    times = 5.0 + np.concatenate([[0.0], np.cumsum(h)])
    points = offset + scale * rng.normal(size=(n, 3))
    start = (scale * rng.normal(size=3), scale * rng.normal(size=3))
    found = {"banded": via_error(mjtf(times, points, start=start), times, points, points)}
    weights = 10.0 ** rng.uniform(-1, 3, size=n)
    hard = np.zeros(n, dtype=bool)
    hard[rng.choice(n, size=max(1, n // 2), replace=False)] = True
    weights[hard] = np.inf
    soft = mjtf(times, points, weights=weights)
    found["soft"] = via_error(soft, times[hard], points[hard], points)
    if n <= 30:
        for solver in ("clarabel", "osqp"):
            traj = mjtf(times, points, start=start, solver=solver)
            found[solver] = via_error(traj, times, points, points)
        bounded = mjtf(times, points, velocity_bounds=1e3 * scale)
        found["bounded"] = via_error(bounded, times, points, points)
    worst = max(found, key=found.get)
    assert found[worst] <= VIA_POINT_ERROR, (worst, found)


@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
@pytest.mark.parametrize("method", MJTO_METHODS)
def test_mjto_passes_through_its_via_points(rng, method, rest):
    points, duration, start, end = random_problem(rng, 12, 3, rest)
    points = 5.0 + points
    traj = mjto(points, duration, start=start, end=end, method=method)
    assert via_error(traj, traj.breaks, points, points) <= VIA_POINT_ERROR


# ------------------------------------------------------------ MJTO_GRADIENT_SPREAD
def test_finite_difference_gradient_is_a_sharp_reference(rng):
    """The reference can tell: at chord times (not optimal) its spread is O(1), and it
    equals planner.mj's analytic ∂J*/∂h to 1e-9 relative there."""
    points, duration, start, end = random_problem(rng, 8, 3, rest=False)
    h = np.diff(chord_times(points, duration))
    g = fd_gradient(h, points, start, end)
    _, exact, *_ = optimal_cost(h, points, start, end)
    np.testing.assert_allclose(g, exact, rtol=0, atol=1e-9 * np.max(np.abs(exact)))
    assert spread(g) > 1e3 * MJTO_GRADIENT_SPREAD


@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
@pytest.mark.parametrize("method", MJTO_METHODS)
def test_free_gradient_components_agree_at_an_mjto_optimum(rng, method, rest):
    """At the optimum of every method, ∂J*/∂h by finite differences of scipy's J* has a
    relative spread ≤ MJTO_GRADIENT_SPREAD (observed ≤ 1.4e-9: IPOPT), all durations
    being free (well above min_duration); the reported gradient_spread agrees, and the
    reported gradient is the finite-difference one."""
    points, duration, start, end = random_problem(rng, 8, 3, rest)
    traj = mjto(points, duration, start=start, end=end, method=method)
    h = traj.info.durations
    assert h.min() > 10 * 1e-3 * h.mean()  # no duration at its bound: all free
    g = fd_gradient(h, points, start, end)
    assert spread(g) <= MJTO_GRADIENT_SPREAD
    assert traj.info.success and traj.info.gradient_spread <= MJTO_GRADIENT_SPREAD
    np.testing.assert_allclose(traj.info.gradient, g, rtol=0,
                               atol=1e-9 * np.max(np.abs(g)))


# -------------------------------------------------------------- MJTO_SOLVERS_AGREE
@pytest.mark.parametrize("n, rest", [(30, True), (30, False), (60, True)],
                         ids=["rest-30", "moving-ends-30", "rest-60"])
def test_mjto_methods_reach_the_same_cost(rng, n, rest):
    """SNOPT, IPOPT, the dense Newton method and the banded default reach one J* within
    MJTO_SOLVERS_AGREE (relative; observed ≤ 2e-15), each J* being scipy's at that
    method's own via times (so the costs compared are those of the trajectories)."""
    points, duration, start, end = random_problem(rng, n, 3, rest)
    costs = {}
    for method in MJTO_METHODS:
        traj = mjto(points, duration, start=start, end=end, method=method)
        assert traj.info.success, method
        reference = scipy_jstar(traj.info.durations, points, start, end)
        np.testing.assert_allclose(traj.info.cost, reference, rtol=1e-12, err_msg=method)
        costs[method] = reference
    best = min(costs.values())
    worst = max(costs, key=costs.get)
    assert costs[worst] <= best * (1 + MJTO_SOLVERS_AGREE), costs
