"""MJTO (§3.3–3.4): optimized via times.

References: the three optimizers against each other and against the seed's alternation
(SCP), the symmetric 1-D case of §3.4, the Flash & Hogan (1985) one-via-point optimality
polynomial, planted problems whose optimum is known, and the first-order conditions.

Tolerances: J*(h) is flat at the optimum, so a cost accurate to ~1e-13 relative only pins
the times to ~1e-7·T; costs are compared at 1e-10 relative, times at 1e-6·T (observed:
costs 1e-14, times 1e-8).
"""

from __future__ import annotations

import numpy as np
import pytest
from _mj_problems import random_problem
from numpy.testing import assert_allclose
from scipy.optimize import brentq

from planner.errors import SolverError
from planner.mj import MjtoStallWarning, chord_times, mjtf, mjto, optimal_cost, point_to_point
from planner.tolerances import MJTO_GRADIENT_SPREAD, MJTO_PREDICTED_DECREASE

NLP_METHODS = ["banded", "snopt", "ipopt", "newton"]
RTOL_COST = 1e-10
ATOL_TIME = 1e-6  # times T




# ------------------------------------------------------------- methods agree
@pytest.mark.parametrize("n", [3, 4, 6, 9, 14])
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_snopt_ipopt_newton_agree(rng, n, rest):
    points, duration, start, end = random_problem(rng, n, 3, rest)
    results = {m: mjto(points, duration, start=start, end=end, method=m)
               for m in NLP_METHODS}
    ref = results["newton"]
    for method, traj in results.items():
        assert traj.info.method in (method, f"{method}+newton")
        assert traj.info.success
        assert_allclose(traj.info.cost, ref.info.cost, rtol=RTOL_COST, err_msg=method)
        assert_allclose(traj.breaks, ref.breaks, rtol=0, atol=ATOL_TIME * duration,
                        err_msg=method)
        assert traj.breaks[0] == 0.0 and traj.breaks[-1] == duration
        assert_allclose(traj.info.durations.sum(), duration, rtol=1e-14)
        assert_allclose(traj.jerk_cost(), traj.info.cost, rtol=1e-12)


@pytest.mark.parametrize("n", [4, 5])
def test_scp_reference_reaches_a_cost_at_least_theirs_and_close(rng, n):
    """The seed's alternation decreases J monotonically and slowly; it cannot beat the
    optimum, and ends within 1e-6 of it (slow: small n, tolerance 1e-8)."""
    points, duration, start, end = random_problem(rng, n, 2, rest=True)
    best = mjto(points, duration, method="newton")
    with pytest.warns(MjtoStallWarning, match="stalled"):
        scp = mjto(points, duration, method="scp", tolerance=1e-8)
    assert scp.info.method == "scp" and not scp.info.success
    assert scp.info.cost >= best.info.cost * (1 - 1e-13)
    assert scp.info.cost <= best.info.cost * (1 + 1e-6)
    history = scp.info.cost_history
    assert np.all(np.diff(history) <= 1e-12 * history[0]), "SCP must never increase J"
    assert_allclose(scp.breaks, best.breaks, rtol=0, atol=1e-3 * duration)


# ----------------------------------------------------------------- §3.4 facts
@pytest.mark.parametrize("method", NLP_METHODS)
@pytest.mark.parametrize("duration", [1.0, 2.5])
def test_symmetric_1d_via_point_has_optimal_time_half(method, duration):
    traj = mjto([0.0, 0.5, 1.0], duration, method=method)
    assert_allclose(traj.breaks, [0.0, duration / 2, duration], rtol=0, atol=1e-9 * duration)
    # And then the MJTO is the rest-to-rest point to point motion through its midpoint.
    assert_allclose(traj.info.cost, 360.0 / duration**5, rtol=1e-12)


# Flash & Hogan (1985), one via point, rest to rest over [0, 1], x0 = 0 (x → x − x0,
# t → t/T): the optimal normalized via time τ is a root in (0, 1) of
#     Σ_k (p_k P + q_k Q + r_k R) τ^k = 0,   P = ‖x1‖², Q = x1·xf, R = ‖xf‖²,
# with (p_k, q_k, r_k) below (highest power first). Derived by tools/derive_flash_hogan.py
# with sympy: two quintic segments in physical time, J minimized over the via point's
# velocity and acceleration gives J*(τ) = A(τ)P + B(τ)Q + C(τ)R (per axis, summed over
# axes), and this is the numerator of dJ*/dτ with the factor 50(τ − 1)⁴ removed:
#     −6Rτ⁹ + 27Rτ⁸ − 40Rτ⁷ + (20R − 12Q)τ⁶ + 36Qτ⁵ − 34Qτ⁴ + 8Qτ³ + 2Pτ − P = 0.
FLASH_HOGAN = np.array([
    (0, 0, -6), (0, 0, 27), (0, 0, -40), (0, -12, 20), (0, 36, 0), (0, -34, 0),
    (0, 8, 0), (0, 0, 0), (2, 0, 0), (-1, 0, 0),
], dtype=float)


def flash_hogan_jstar(tau, p, q, r):
    """J*(τ) over [0, 1] from the same derivation: A P + B Q + C R."""
    a = 10 / (tau**5 * (1 - tau) ** 5)
    b = -20 * (6 * tau**2 - 15 * tau + 10) / (tau**2 * (1 - tau) ** 5)
    c = -10 * (15 * tau**3 - 60 * tau**2 + 80 * tau - 36) / (1 - tau) ** 5
    return a * p + b * q + c * r


def flash_hogan_tau(x0, x1, xf):
    a, b = np.subtract(x1, x0), np.subtract(xf, x0)
    p, q, r = a @ a, a @ b, b @ b
    roots = np.roots(FLASH_HOGAN @ [p, q, r])
    inside = [z.real for z in roots if abs(z.imag) < 1e-9 and 0 < z.real < 1]
    assert len(inside) == 1, f"expected one root in (0, 1), got {inside}"
    return inside[0], flash_hogan_jstar(inside[0], p, q, r)


def test_flash_hogan_closed_form_is_consistent():
    """Sanity of the transcription: symmetric case τ = ½, and a via point lying on the
    rest-to-rest motion at τ costs exactly the point to point 360‖xf‖²."""
    tau, jstar = flash_hogan_tau([0.0], [0.5], [1.0])
    assert_allclose(tau, 0.5, rtol=1e-14)
    assert_allclose(jstar, 360.0, rtol=1e-13)
    xf = np.array([1.0, -2.0, 0.5])
    for s in (0.2, 0.37, 0.8):
        x1 = xf * (10 * s**3 - 15 * s**4 + 6 * s**5)
        tau, jstar = flash_hogan_tau(np.zeros(3), x1, xf)
        assert_allclose(tau, s, rtol=1e-10)
        assert_allclose(jstar, 360 * xf @ xf, rtol=1e-12)


@pytest.mark.parametrize("method", NLP_METHODS)
@pytest.mark.parametrize(
    "x1",
    [[0.2], [0.75], [0.3, 0.8], [1.5, -0.4], [0.2, -0.4, 1.0], [-0.3, 0.9, 0.1]],
    ids=["1d-0.2", "1d-0.75", "2d-a", "2d-b", "3d-a", "3d-b"],
)
def test_mjto_matches_flash_hogan_root(rng, method, x1):
    d = len(x1)
    x0 = rng.normal(size=d)
    xf = x0 + (1.0 if d == 1 else rng.normal(size=d))
    x1 = x0 + np.asarray(x1)
    duration = rng.uniform(0.5, 3.0)
    tau, jstar = flash_hogan_tau(x0, x1, xf)
    traj = mjto(np.stack([x0, x1, xf]), duration, method=method)
    assert_allclose(traj.breaks[1] / duration, tau, rtol=0, atol=1e-7)
    assert_allclose(traj.info.cost, jstar / duration**5, rtol=1e-11)


def test_chord_times_are_eq_3_8(rng):
    """t_i − t_{i−1} ∝ ‖x_i − x_{i−1}‖, from start_time to start_time + T (Eq. 3.8)."""
    points = rng.normal(size=(7, 3))
    times = chord_times(points, 2.5, start_time=4.0)
    dist = np.linalg.norm(np.diff(points, axis=0), axis=1)
    assert times[0] == 4.0
    assert_allclose(times[-1], 6.5, rtol=1e-15)
    assert_allclose(np.diff(times), 2.5 * dist / dist.sum(), rtol=1e-13)


# ------------------------------------------------------ comparisons and KKT
@pytest.mark.parametrize("n", [3, 5, 10, 25])
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_mjto_cost_at_most_mjtf_at_chord_and_uniform_times(rng, n, rest):
    points, duration, start, end = random_problem(rng, n, 3, rest)
    opt = mjto(points, duration, start=start, end=end)
    chord = mjtf(chord_times(points, duration), points, start=start, end=end)
    uniform = mjtf(np.linspace(0, duration, n), points, start=start, end=end)
    assert opt.info.cost <= chord.jerk_cost() * (1 + 1e-13)
    assert opt.info.cost <= uniform.jerk_cost() * (1 + 1e-13)
    # The start is the cheapest guess: uniform, chord or the 1-D time law (rest to rest:
    # each point's share of the path length through 10τ³ − 15τ⁴ + 6τ⁵).
    dist = np.linalg.norm(np.diff(points, axis=0), axis=1)
    share = np.concatenate([[0.0], np.cumsum(dist)]) / dist.sum()
    tau = np.array([brentq(lambda x, s=s: x**3 * (10 - 15 * x + 6 * x**2) - s, 0, 1)
                    for s in share[1:-1]])
    law = mjtf(duration * np.concatenate([[0.0], tau, [1.0]]), points, start=start,
               end=end)
    # Guesses are lifted by h_min (1e-3 of the mean) before use: relative 3e-3. With
    # moving ends a fourth guess (the time law with the end speeds) may be cheaper still.
    cheapest = min(chord.jerk_cost(), uniform.jerk_cost(), law.jerk_cost())
    if rest:
        assert_allclose(opt.info.initial_cost, cheapest, rtol=3e-3)
    else:
        assert opt.info.initial_cost <= cheapest * (1 + 3e-3)


@pytest.mark.parametrize("method", NLP_METHODS)
def test_free_gradient_components_equal_minus_5_j_over_t_at_rest(rng, method):
    """At the optimum every free ∂J*/∂h_i equals the multiplier of Σh = T; rest to rest,
    J* scales as c⁻⁵ under h → c·h (Euler: Σ h_i ∂J*/∂h_i = −5J*), so that value is
    −5J*/T."""
    points, duration, _, _ = random_problem(rng, 8, 3, rest=True)
    traj = mjto(points, duration, method=method)
    g = traj.info.gradient
    assert_allclose(g, np.full_like(g, -5 * traj.info.cost / duration), rtol=1e-5)
    assert traj.info.gradient_spread <= MJTO_GRADIENT_SPREAD
    # Euler's identity holds at any h, optimal or not.
    assert_allclose(traj.info.durations @ g, -5 * traj.info.cost, rtol=1e-10)


@pytest.mark.parametrize("method", NLP_METHODS)
def test_free_gradient_components_equal_with_moving_ends(rng, method):
    """With non-zero end velocity/acceleration the components are still all equal, but
    not to −5J*/T: J*(c·h; v, a) = c⁻⁵ J*(h; c·v, c²·a), the end conditions do not scale
    with the durations. The common value is the directional derivative of J* along h
    (finite differences, central, relative step 1e-6)."""
    points, duration, start, end = random_problem(rng, 8, 3, rest=False)
    traj = mjto(points, duration, start=start, end=end, method=method)
    g, h = traj.info.gradient, traj.info.durations
    assert_allclose(g, np.full_like(g, g.mean()), rtol=1e-5)
    eps = 1e-6
    along = (optimal_cost(h * (1 + eps), points, start, end, derivatives=0)
             - optimal_cost(h * (1 - eps), points, start, end, derivatives=0)) / (2 * eps)
    assert_allclose(h @ g, along, rtol=1e-7)
    assert_allclose(g.mean(), along / duration, rtol=1e-5)
    assert abs(along + 5 * traj.info.cost) > 1e-4 * traj.info.cost


# ---------------------------------------------------------------- planted
def planted(rng, n, rest, duration=2.0):
    """Via points sampled from one point-to-point quintic at well-spread times (segment
    ratios ≤ 3): any trajectory through them meets that quintic's end conditions, so its
    cost is the optimum and the sample times are the optimal via times (unique: the
    quintic visits each sample once). Returns (motion, times, points, start, end)."""
    x0, xf = rng.normal(size=(2, 3))
    start = end = None
    if not rest:
        start = (rng.normal(size=3), rng.normal(size=3))
        end = (rng.normal(size=3), rng.normal(size=3))
    motion = point_to_point(x0, xf, duration, start=start, end=end)
    h = rng.uniform(0.5, 1.5, size=n - 1)
    times = duration * np.concatenate([[0.0], np.cumsum(h)]) / h.sum()
    return motion, times, motion.eval(times), start, end


@pytest.mark.parametrize("method", NLP_METHODS)
@pytest.mark.parametrize(
    "n, rest",
    [(5, True), (20, True), (50, True), (5, False), (20, False)],
    ids=["rest-5", "rest-20", "rest-50", "moving-ends-5", "moving-ends-20"],
)
def test_planted_point_to_point_times_are_recovered(rng, method, n, rest):
    motion, times, points, start, end = planted(rng, n, rest)
    traj = mjto(points, 2.0, start=start, end=end, method=method)
    assert_allclose(traj.info.cost, motion.jerk_cost(), rtol=1e-10)
    assert_allclose(traj.breaks, times, rtol=0, atol=1e-7 * 2.0)


# Planted, moving ends, n = 50: seeds on which a single local solve stops at a local
# minimum. Over seeds 0–39 from the cheapest guess alone, the dense Newton method ended
# above the optimum 16 times, SNOPT 3 times (before the global strategy).
LOCAL_MINIMUM_SEEDS = {"newton": 3, "snopt": 0}  # newton 9.9x, snopt (and newton) 42.9x


def test_moving_ends_j_star_has_strict_local_minima():
    """What a single local solve from chord times stops at is a genuine strict local
    minimum of J*(h) on Σh = T: equal gradient components, positive definite reduced
    Hessian, cost far above the planted optimum. Not a solver bug: the reason for the
    global strategy (several starts) when the ends move."""
    motion, times, points, start, end = planted(
        np.random.default_rng(LOCAL_MINIMUM_SEEDS["newton"]), 50, rest=False)
    traj = mjto(points, 2.0, start=start, end=end, times=chord_times(points, 2.0),
                method="newton",
                starts="given")
    assert traj.info.starts == ("times",)
    h = traj.info.durations
    cost, g, hess = optimal_cost(h, points, start, end, derivatives=2)
    basis = np.linalg.qr(np.column_stack([np.ones(h.size), np.eye(h.size)[:, :-1]]))[0][:, 1:]
    reduced = basis.T @ hess @ basis
    curvature = np.linalg.eigvalsh(reduced)
    assert curvature.min() > 1e-8 * curvature.max()
    # The Newton step on Σh = T from here is negligible, and so is the decrease it
    # predicts: a stationary point, far above the optimum.
    step = basis @ np.linalg.solve(reduced, basis.T @ g)
    assert np.max(np.abs(step)) < 1e-6 * 2.0
    assert 0.5 * abs(g @ step) < 1e-12 * cost
    assert cost > 5 * motion.jerk_cost()


@pytest.mark.parametrize("method", ["banded", "newton", "snopt"])
@pytest.mark.parametrize("seed", sorted(set(LOCAL_MINIMUM_SEEDS.values())))
def test_planted_moving_ends_n50_global_optimum(method, seed):
    _assert_planted_global_optimum(method, seed)


# Seeds where a start from chord (0, 28, 29) or uniform times (31) alone ends 18–44x above.
@pytest.mark.parametrize("seed", [28, 29, 31])
def test_planted_moving_ends_n50_global_optimum_more_seeds(seed):
    _assert_planted_global_optimum("banded", seed)


def _assert_planted_global_optimum(method, seed):
    """The default global strategy (every guess when the ends move) finds the planted
    optimum where one start stopped at a local minimum (failed before the strategy)."""
    motion, times, points, start, end = planted(np.random.default_rng(seed), 50, rest=False)
    traj = mjto(points, 2.0, start=start, end=end, method=method)
    assert traj.info.success and len(traj.info.starts) == 3
    assert_allclose(traj.info.cost, motion.jerk_cost(), rtol=1e-10)
    assert traj.info.cost == min(traj.info.start_costs)


@pytest.mark.parametrize("seed", range(20))
def test_moving_ends_default_is_the_best_of_many_starts(seed):
    """Random moving-end problems at n = 30: the default is within 1e-9 of the best of
    its own guesses and 8 random starts, each solved from that start alone."""
    rng = np.random.default_rng(seed)
    points, duration, start, end = random_problem(rng, 30, 3, rest=False)
    traj = mjto(points, duration, start=start, end=end)
    assert traj.info.success
    best = traj.info.cost
    for _ in range(8):
        t = np.sort(rng.uniform(0, duration, size=28))
        other = mjto(points, duration, start=start, end=end, starts="given",
                     times=np.concatenate([[0.0], t, [duration]]))
        best = min(best, other.info.cost)
    assert traj.info.cost <= best * (1 + 1e-9)


# ------------------------------------------------ coincident consecutive points
def stop_limit_cost(x0, x1, xf, duration):
    """Cost of the limit of MJTO through x0, x1, x1, xf as the repeated segment → 0: a
    stop at x1 (velocity 0, acceleration free and continuous), the stop time optimized.

    Built from point_to_point only: at a fixed stop time τ the cost is a separable
    quadratic in the stop acceleration (exact minimum from three evaluations per axis),
    then τ is found by a bounded scalar search.
    """
    from scipy.optimize import minimize_scalar

    d = len(x0)
    zero = np.zeros(d)

    def cost_at(tau, acc):
        a = point_to_point(x0, x1, tau, end=(zero, acc))
        b = point_to_point(x1, xf, duration - tau, start=(zero, acc))
        return a.jerk_cost() + b.jerk_cost()

    def best_at(tau):
        c0 = cost_at(tau, zero)
        total = c0
        for k in range(d):
            e = np.zeros(d)
            e[k] = 1.0
            cp, cm = cost_at(tau, e), cost_at(tau, -e)
            curv, slope = (cp + cm - 2 * c0) / 2, (cp - cm) / 2
            total -= slope**2 / (4 * curv)  # min of c0 + slope·a + curv·a²
        return total

    res = minimize_scalar(best_at, bounds=(0.05 * duration, 0.95 * duration),
                          method="bounded", options={"xatol": 1e-10})
    return res.fun


@pytest.mark.parametrize(
    "points",
    [[[0.0], [1.0], [1.0], [2.0]], [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.0]]],
    ids=["1d", "2d-corner"],
)
@pytest.mark.parametrize("method", NLP_METHODS)
def test_coincident_consecutive_points_collapse_to_a_stop(points, method):
    """chord_times refuses them; mjto's default guess falls back to uniform times and the
    optimum drives the repeated segment to ``min_duration``: the motion stops at the
    repeated point (velocity → 0 like h), and J converges, as min_duration → 0, to the
    cost of a stop there (velocity 0, acceleration free): a sensible limit."""
    points = np.array(points)
    duration = 2.0
    limit = stop_limit_cost(points[0], points[1], points[3], duration)
    for min_duration in (1e-3, 3e-3):  # 1e-3 of the mean (2/3 s) is the floor
        traj = mjto(points, duration, min_duration=min_duration, method=method)
        # At (Newton: asymptotically, through its softmax, close to) the lower bound.
        assert (1 - 1e-9) * min_duration <= traj.info.durations[1] <= 1.05 * min_duration
        assert np.max(np.abs(traj.eval(traj.breaks[1], 1))) < 10 * min_duration
        assert traj.info.cost >= limit * (1 - 1e-9)
        # Observed: J − J_limit ≈ 2.5·J_limit·min_duration² (s⁻²).
        assert_allclose(traj.info.cost, limit, rtol=10 * min_duration**2 + 1e-9)


def test_scp_on_coincident_points_fails_loudly_or_stays_above_the_optimum():
    """The slow reference does not converge on the 2-D stop within 50 sweeps (observed):
    it must say so — a SolverError, or a stall (not success, with a MjtoStallWarning) —
    never return a cost below the optimum."""
    points = [[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.0]]
    best = mjto(points, 2.0, method="newton")
    try:
        with pytest.warns(MjtoStallWarning):
            scp = mjto(points, 2.0, method="scp", max_iterations=50)
    except SolverError as exc:
        assert "scp" in str(exc)
    else:
        assert not scp.info.success
        assert scp.info.cost >= best.info.cost * (1 - 1e-12)


@pytest.mark.parametrize("method", NLP_METHODS + ["scp"])
def test_two_points_need_no_optimization(rng, method):
    x = rng.normal(size=(2, 3))
    traj = mjto(x, 1.5, method=method)
    assert_allclose(traj.info.cost, 360 * np.sum((x[1] - x[0]) ** 2) / 1.5**5, rtol=1e-13)
    assert traj.info.iterations == 0


def test_scaled_mjto_is_the_mjto_of_the_scaled_duration(rng):
    points, duration, start, end = random_problem(rng, 7, 3, rest=True)
    slow = mjto(points, 2 * duration, method="newton")
    fast = mjto(points, duration, method="newton").scaled(2 * duration)
    assert_allclose(fast.breaks, slow.breaks, rtol=0, atol=ATOL_TIME * duration)
    assert_allclose(fast.jerk_cost(), slow.info.cost, rtol=RTOL_COST)


# ------------------------------------------------------- what success means
def clustered_planted(rng, n, gap=3e-3):
    """Planted rest-to-rest via points whose times cluster: every 10th gap is `gap` of
    the mean (the gradient has no correct digits there; measured: every method stalls
    about 1e-5 above the optimum)."""
    x0, xf = rng.normal(size=(2, 3))
    motion = point_to_point(x0, xf, 2.0)
    h = rng.uniform(0.5, 1.5, size=n - 1)
    h[::10] = gap * h.mean()
    times = 2.0 * np.concatenate([[0.0], np.cumsum(h)]) / h.sum()
    return motion, times, motion.eval(times)


@pytest.mark.parametrize("method", ["banded", "newton", "snopt"])
def test_clustered_via_times_stall_is_reported_not_called_success(rng, method):
    """Before: success=True with gradient_spread ~1e2 against the 1e-6 criterion. Now a
    stall: success False, a 'stalled' status and a MjtoStallWarning; the trajectory is
    still returned and never below the optimum."""
    motion, times, points = clustered_planted(rng, 60)
    with pytest.warns(MjtoStallWarning, match="stalled"):
        traj = mjto(points, 2.0, method=method)
    info = traj.info
    assert not info.success and info.status.startswith("stalled")
    assert info.gradient_spread > MJTO_GRADIENT_SPREAD
    assert info.predicted_decrease > MJTO_PREDICTED_DECREASE
    assert info.cost >= motion.jerk_cost() * (1 - 1e-12)
    assert info.cost <= info.initial_cost


def test_success_by_predicted_decrease_is_at_the_optimum():
    """Planted n = 200: ∂J*/∂h has only ~4 correct digits at the optimum itself (the
    spread test cannot pass), but the exact Newton model certifies it: success, and the
    cost is the planted optimum to 1e-10."""
    rng = np.random.default_rng(200)
    motion, times, points, _, _ = planted(rng, 200, rest=True)
    traj = mjto(points, 2.0)
    assert traj.info.success and traj.info.gradient_spread > MJTO_GRADIENT_SPREAD
    assert traj.info.predicted_decrease <= MJTO_PREDICTED_DECREASE
    assert_allclose(traj.info.cost, motion.jerk_cost(), rtol=MJTO_PREDICTED_DECREASE)


def test_blas_runs_on_one_thread_inside_mjto(monkeypatch):
    """Small dense calls at OpenBLAS's default threads intermittently took 12–15 ms
    instead of 0.18 ms; inside mjto BLAS is pinned to one thread."""
    from threadpoolctl import threadpool_info

    import planner.mj.optimal_times.newton as newton

    seen = []
    original = np.linalg.eigh

    def spy(a):
        seen.append(max(p["num_threads"] for p in threadpool_info()
                        if p["user_api"] == "blas"))
        return original(a)

    monkeypatch.setattr(newton.np.linalg, "eigh", spy)
    mjto(np.random.default_rng(1).normal(size=(8, 3)), 1.0, method="newton")
    assert seen and set(seen) == {1}


def test_default_solves_the_mathematical_program_snopt_solves(rng):
    """The banded method's answer is feasible for the NLP SNOPT/IPOPT solve (`info.nlp()`),
    its cost there is log J*, and SNOPT started from it stays put."""
    from pydrake.solvers import SnoptSolver

    points, duration, start, end = random_problem(rng, 12, 3, rest=False)
    traj = mjto(points, duration, start=start, end=end)
    assert traj.info.method == "banded" and traj.info.program is None
    built = traj.info.nlp()
    prog = built.program
    u = built.initial_guess(traj.info.durations)
    assert all(prog.CheckSatisfied(c, u, 1e-10) for c in prog.GetAllConstraints())
    assert_allclose(sum(c.evaluator().Eval(u)[0] for c in prog.GetAllCosts()),
                    np.log(traj.info.cost), rtol=1e-13)
    result = SnoptSolver().Solve(prog, u)
    assert result.is_success()
    assert_allclose(np.exp(result.get_optimal_cost()), traj.info.cost, rtol=1e-10)
    assert_allclose(result.GetSolution(built.log_durations), u, rtol=0, atol=1e-6)


def test_motionless_via_points_cost_nothing_at_any_times():
    """All via points equal, at rest: J* = 0 for every h, the global minimum; no division
    by J* (log J*, relative gradients) may turn it into NaN or an error."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        traj = mjto(np.ones((5, 3)), 1.0)
    assert traj.info.success and traj.info.cost == 0.0
    assert_allclose(traj.eval(np.linspace(0, 1, 11)), np.ones((11, 3)), rtol=0, atol=1e-15)


def test_an_nlp_stopped_at_its_iteration_limit_where_mjto_certifies_is_a_success(
        rng, monkeypatch):
    """IPOPT/SNOPT can stop at their iteration limit at a point MJTO's certification
    accepts only through the Newton model (predicted decrease at working precision, the
    gradient spread above its tolerance): that point is certified, so the solve is a
    success, not a SolverError (seen with IPOPT on planted moving ends, n = 20). A fake
    solver returns the optimum with kIterationLimit; the gradient-spread test is switched
    off so that only the Newton model certifies."""
    import pydrake.solvers as solvers

    import planner.mj.optimal_times.strategy as strategy

    points, duration, start, end = random_problem(rng, 12, 3, rest=False)
    best = mjto(points, duration, start=start, end=end)
    real = solvers.IpoptSolver()
    optimum = np.log(best.info.durations / (duration / (len(points) - 1)))  # u = log(h/unit)

    class Result:
        def GetSolution(self, variables):
            return optimum

        def get_solution_result(self):
            return "SolutionResult.kIterationLimit"

        def is_success(self):
            return False

    class StopsAtItsLimit:
        def solver_id(self):
            return real.solver_id()

        def available(self):
            return True

        def Solve(self, program, x0, options):
            return Result()

    monkeypatch.setattr(solvers, "IpoptSolver", StopsAtItsLimit)
    monkeypatch.setattr(strategy, "GRADIENT_SPREAD_TOLERANCE", 0.0)
    traj = mjto(points, duration, start=start, end=end, times=chord_times(points, duration),
                starts="given", method="ipopt")
    assert traj.info.method == "ipopt" and traj.info.success, traj.info.status
    assert traj.info.status.startswith("kIterationLimit (optimality certified")
    assert_allclose(traj.breaks, best.breaks, rtol=0, atol=1e-12 * duration)
