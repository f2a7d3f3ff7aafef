"""MJTF against an implementation we did not write: scipy's quintic interpolating spline.

The MJTF optimum is the C⁴ quintic spline through the via points with the given end
velocity and acceleration (§3.2 of the seed): scipy builds it from B-splines by
collocation, a formulation that shares nothing with our banded solve over via-point
states.

Tolerance: both are backward-stable O(n) solves; with segment-duration ratios up to 10
the systems' condition numbers stay below ~1e5, so the forward error bound is
≲ 1e5·eps ≈ 2e-11 relative to each derivative's magnitude. We assert MJTF_MATCHES_SCIPY
(1e-10; observed:
≤ 3e-14).
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy.interpolate import make_interp_spline

from planner.mj import mjtf
from planner.tolerances import MJTF_MATCHES_SCIPY


def scipy_spline(case):
    (v0, a0), (vf, af) = case.ends()
    return make_interp_spline(case.times, case.points, k=5,
                              bc_type=([(1, v0), (2, a0)], [(1, vf), (2, af)]))


def dense_grid(times, per_segment=40):
    """Points strictly inside the segments (the 5th derivative is one-sided at breaks)."""
    s = (np.arange(per_segment) + 0.5) / per_segment
    return (times[:-1, None] + np.diff(times)[:, None] * s[None, :]).ravel()


@pytest.mark.parametrize("n", [3, 4, 7, 25, 120, 500])
@pytest.mark.parametrize("d", [1, 3])
@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_mjtf_equals_scipy_quintic_spline(make_case, n, d, rest):
    case = make_case(n, d, rest=rest, t0=0.7)
    ours = mjtf(case.times, case.points, start=case.start, end=case.end)
    ref = scipy_spline(case)
    grid = np.concatenate([dense_grid(case.times), case.times])
    for r in range(6):
        t = grid if r < 5 else dense_grid(case.times)
        expected = ref(t, r)
        scale = np.max(np.abs(expected))
        assert_allclose(ours.eval(t, r), expected, rtol=0, atol=MJTF_MATCHES_SCIPY * scale,
                        err_msg=f"derivative {r}")


@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_via_points_and_end_conditions_hold(make_case, rest):
    case = make_case(12, 3, rest=rest)
    traj = mjtf(case.times, case.points, start=case.start, end=case.end)
    scale = np.max(np.abs(case.points))
    assert_allclose(traj.eval(case.times), case.points, rtol=0, atol=1e-13 * scale)
    (v0, a0), (vf, af) = case.ends()
    assert_allclose(traj.eval(case.times[0], 1)[0], v0, rtol=0, atol=1e-12)
    assert_allclose(traj.eval(case.times[0], 2)[0], a0, rtol=0, atol=1e-12)
    assert_allclose(traj.eval(case.times[-1], 1)[0], vf, rtol=0, atol=1e-12)
    assert_allclose(traj.eval(case.times[-1], 2)[0], af, rtol=0, atol=1e-12)


def one_sided_derivatives(traj, i, r):
    """Derivative r at break i from the left (segment i-1 at s=1) and the right (segment i
    at s=0), computed from the normalized coefficients, not through `eval`."""
    h = traj.durations
    left_c = traj.coefficients[i - 1]
    right_c = traj.coefficients[i]
    falling = np.array([np.prod(np.arange(j - r + 1, j + 1)) if j >= r else 0.0
                        for j in range(6)])
    left = (falling[:, None] * left_c).sum(axis=0) / h[i - 1] ** r
    right = right_c[r] * np.prod(np.arange(1, r + 1)) / h[i] ** r
    return left, right


@pytest.mark.parametrize("rest", [True, False], ids=["rest", "moving-ends"])
def test_c4_at_interior_via_points_and_fifth_derivative_jumps(make_case, rest):
    case = make_case(9, 3, rest=rest)
    traj = mjtf(case.times, case.points, start=case.start, end=case.end)
    grid = dense_grid(case.times)
    jumps = []
    for r in range(6):
        scale = np.max(np.abs(traj.eval(grid, r)))
        for i in range(1, case.n - 1):
            left, right = one_sided_derivatives(traj, i, r)
            if r < 5:
                # Continuity up to the 4th derivative: the optimality conditions of MJTF.
                assert_allclose(left, right, rtol=0, atol=1e-9 * scale,
                                err_msg=f"derivative {r} at via point {i}")
            else:
                jumps.append(np.max(np.abs(left - right)) / scale)
    # The 5th derivative is piecewise constant and generically jumps at every via point.
    assert min(jumps) > 1e-3
