"""Numerical weak spots: very short segments next to long ones, 10,000 via points, large
coordinates with small steps, one axis against six, extreme time scales."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.interpolate import make_interp_spline

from planner.errors import InputError
from planner.mj import mjtf, mjto
from planner.mj.banded import MIN_DURATION_RATIO
from planner.tolerances import MJTF_EXACT_COST, MJTF_EXACT_STATES

REST_3D = ([(1, np.zeros(3)), (2, np.zeros(3))], [(1, np.zeros(3)), (2, np.zeros(3))])


# ------------------------------------------------------ short next to long
def short_segment_case(rng, ratio, position=2):
    """Five segments of ~1 s, segment `position` `ratio` times as long as its longer
    neighbour and moving ~ratio (smooth)."""
    h = rng.uniform(0.7, 1.3, size=5)
    neighbours = [h[i] for i in (position - 1, position + 1) if 0 <= i < h.size]
    h[position] = ratio * max(neighbours)
    times = np.concatenate([[0.0], np.cumsum(h)])
    x = rng.normal(size=6)
    x[position + 1] = x[position] + ratio * rng.normal()
    return times, x


# The banded solve over via-point states loses precision like ε/ratio² when a segment
# with both ends interior is `ratio` times shorter than its neighbours (measured worst
# relative state error over draws: 8e-11, 2e-8, 2e-6, 2e-4 at 1e-3 … 1e-6; at the first
# or last segment nothing is lost). MIN_DURATION_RATIO refuses below 1e-4, where the
# guarantee MJTF_EXACT_STATES (1e-7) still holds; J*, second order in the state error,
# keeps MJTF_EXACT_COST (1e-10).
@pytest.mark.parametrize("ratio", [1e-1, 1e-2, 1e-3, MIN_DURATION_RATIO * (1 + 1e-9)])
@pytest.mark.parametrize("position", [0, 2, 4], ids=["first", "interior", "last"])
def test_short_segment_states_and_cost_against_exact_arithmetic(rng, exact, ratio,
                                                                position):
    """Over the whole accepted range of neighbouring-duration ratios: states to 1e-7 of
    their largest value and J* to 1e-10, relative, against exact rational arithmetic
    (eight random draws each)."""
    for _ in range(8):
        times, x = short_segment_case(rng, ratio, position)
        velocities, accelerations, cost = exact(times, x)
        traj = mjtf(times, x)
        assert_allclose(traj.info.velocities[:, 0], velocities, rtol=0,
                        atol=MJTF_EXACT_STATES * np.max(np.abs(velocities)))
        assert_allclose(traj.info.accelerations[:, 0], accelerations, rtol=0,
                        atol=MJTF_EXACT_STATES * np.max(np.abs(accelerations)))
        assert_allclose(traj.jerk_cost(), cost, rtol=MJTF_EXACT_COST)


def test_ratios_where_the_guarantee_fails_are_refused(rng, exact):
    """Just below the limit the interior state error is already ~1e-7 (measured 2e-6 at
    1e-5): mjtf refuses rather than return it."""
    times, x = short_segment_case(rng, MIN_DURATION_RATIO * 0.5)
    with pytest.raises(InputError, match="ratio"):
        mjtf(times, x)


# --------------------------------------------------------- many via points
def test_ten_thousand_via_points_equal_to_scipy(rng):
    """At n = 10,000 the banded solve still equals scipy (its speed is measured by
    tools/bench_mj.py, not asserted here)."""
    n = 10_000
    times = np.concatenate([[0.0], np.cumsum(rng.uniform(0.01, 0.03, size=n - 1))])
    points = np.cumsum(0.01 * rng.normal(size=(n, 3)), axis=0)
    traj = mjtf(times, points)
    ref = make_interp_spline(times, points, k=5, bc_type=REST_3D)
    pick = rng.choice(n - 1, size=500, replace=False)
    t = times[pick] + rng.uniform(0, 1, size=500) * np.diff(times)[pick]
    for r in range(6):
        expected = ref(t, r)
        assert_allclose(traj.eval(t, r), expected, rtol=0,
                        atol=1e-10 * np.max(np.abs(expected)), err_msg=f"derivative {r}")
    assert_allclose(traj.eval(times), points, rtol=0, atol=1e-13)


# --------------------------------------------- large coordinates, small steps
@pytest.mark.parametrize("offset", [1e3, 1e6], ids=["1e3", "1e6"])
def test_large_coordinates_small_steps_are_translation_invariant(rng, offset):
    """Our solve and cost use only position differences, so shifting by a large offset
    (x − offset exact by Sterbenz's lemma) changes nothing but c0. scipy works with
    absolute positions and loses ~log10(offset/step) digits (2e-6 at 1e6/1e-4): we compare
    it on the shifted data."""
    n = 50
    times = 0.01 * np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.0, size=n - 1))])
    points = offset + np.cumsum(1e-4 * rng.normal(size=(n, 3)), axis=0)
    local = points - offset
    far, near = mjtf(times, points), mjtf(times, local)
    assert np.array_equal(far.coefficients[:, 1:], near.coefficients[:, 1:])
    assert np.array_equal(far.info.velocities, near.info.velocities)
    assert far.jerk_cost() == near.jerk_cost()
    assert_allclose(far.eval(times), points, rtol=0, atol=4 * np.spacing(offset))
    ref = make_interp_spline(times, local, k=5, bc_type=REST_3D)
    t = np.linspace(times[0], times[-1], 999)
    for r in range(1, 6):
        expected = ref(t, r)
        assert_allclose(far.eval(t, r), expected, rtol=0,
                        atol=1e-10 * np.max(np.abs(expected)), err_msg=f"derivative {r}")
    # MJTO too: the optimal times do not see the offset.
    assert_allclose(mjto(points[:8], 0.1, method="newton").breaks,
                    mjto(local[:8], 0.1, method="newton").breaks, rtol=0, atol=1e-12)


# ------------------------------------------------------------ d = 1 against 6
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
@pytest.mark.parametrize("solver", ["banded", "clarabel"])
def test_six_axes_solve_as_six_independent_axes(make_case, rest, solver):
    case = make_case(20, 6, rest=rest)
    joint = mjtf(case.times, case.points, start=case.start, end=case.end, solver=solver)
    (v0, a0), (vf, af) = case.ends()
    for k in range(6):
        single = mjtf(case.times, case.points[:, k], start=(v0[k], a0[k]),
                      end=(vf[k], af[k]), solver=solver)
        assert_allclose(joint.coefficients[:, :, k], single.coefficients[:, :, 0], rtol=0,
                        atol=1e-9 * np.max(np.abs(single.coefficients)))
    costs = [mjtf(case.times, case.points[:, k], start=(v0[k], a0[k]), end=(vf[k], af[k]))
             .jerk_cost() for k in range(6)]
    assert_allclose(joint.jerk_cost(), sum(costs), rtol=1e-12)


# ------------------------------------------------------- extreme time scales
@pytest.mark.parametrize("unit", [1e-4, 1e-2, 1e2, 1e4], ids=lambda u: f"T*{u:g}")
def test_extreme_time_units(make_case, unit):
    """Everything is homogeneous in time: derivatives scale as unit⁻ʳ and J as unit⁻⁵,
    with no loss of relative precision (normalized coefficients)."""
    case = make_case(12, 3, rest=True)
    base = mjtf(case.times, case.points)
    traj = mjtf(case.times * unit, case.points)
    assert_allclose(traj.coefficients, base.coefficients, rtol=0,
                    atol=1e-12 * np.max(np.abs(base.coefficients)))
    assert_allclose(traj.jerk_cost(), base.jerk_cost() * unit**-5, rtol=1e-12)
    opt = mjto(case.points, unit * 2.0, method="newton")
    ref = mjto(case.points, 2.0, method="newton")
    assert_allclose(opt.breaks / unit, ref.breaks, rtol=0, atol=1e-9)
    assert_allclose(opt.info.cost * unit**5, ref.info.cost, rtol=1e-10)
