"""The Trajectory type: evaluation, sampling, Drake conversion, refinement, concatenation,
immutability."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner.errors import InputError
from planner.mj import Trajectory, concatenate, mjtf, point_to_point, refine


@pytest.fixture
def traj(make_case):
    case = make_case(6, 3, rest=False, t0=1.5)
    return mjtf(case.times, case.points, start=case.start, end=case.end)


# ---------------------------------------------------------------- evaluation
@pytest.mark.parametrize("r", range(6))
def test_eval_shapes(traj, r):
    assert traj.eval(2.0, r).shape == (1, 3)
    assert traj.eval([2.0], r).shape == (1, 3)
    assert traj.eval(np.array(2.0), r).shape == (1, 3)
    assert traj.eval(np.linspace(traj.start_time, traj.end_time, 17), r).shape == (17, 3)
    assert traj.eval(np.array([]), r).shape == (0, 3)
    assert_allclose(traj(2.0, r), traj.eval(2.0, r), rtol=0, atol=0)


@pytest.mark.parametrize("degree", [1, 3, 5, 7])
def test_sampled_values_are_horner_on_the_derivative_matrix_exactly(rng, degree):
    """Sampling takes row j of the derivative's coefficients D c as D[j, j + r] c[j + r]
    (D has one nonzero per row) and skips the zero rows: the same numbers as Horner's
    scheme on D c in full, to the last bit, for every order up to 5 (zero above the
    degree), at many samples per segment and at a few times."""
    from planner.mj import basis

    breaks = np.cumsum(np.r_[0.3, rng.uniform(0.05, 0.5, 40)])
    coefficients = rng.normal(0.0, 1.0, (40, degree + 1, 3)) * 10.0 ** rng.integers(
        -3, 3, (40, degree + 1, 1))
    traj = Trajectory(breaks, coefficients)
    for t in (np.linspace(traj.start_time, traj.end_time, 5001),
              np.array([traj.start_time, 1.0, traj.end_time])):
        seg = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, 39)
        h = traj.durations[seg]
        s = np.clip((t - breaks[seg]) / h, 0.0, 1.0)[:, None]
        values = traj._values(t, tuple(range(6)))
        for r in range(6):
            c = np.einsum("jk,tkd->tjd", basis.derivative_matrix(degree, r),
                          coefficients[seg])
            expected = c[:, -1, :].copy()
            for j in range(degree - 1, -1, -1):
                expected = expected * s + c[:, j, :]
            expected = expected / (h ** r)[:, None] if r else expected
            np.testing.assert_array_equal(values[r], expected)
            np.testing.assert_array_equal(traj.eval(t, r), expected)


@pytest.mark.parametrize("r", range(1, 6))
def test_eval_derivatives_equal_finite_differences_of_the_previous_order(traj, r):
    """Inside the segments, derivative r is the central difference of derivative r-1
    (step 1e-6 s; truncation ~1e-12·x^(r+2), rounding ~1e-10 relative)."""
    s = (np.arange(10) + 0.5) / 10
    t = (traj.breaks[:-1, None] + traj.durations[:, None] * s).ravel()
    dt = 1e-6
    fd = (traj.eval(t + dt, r - 1) - traj.eval(t - dt, r - 1)) / (2 * dt)
    expected = traj.eval(t, r)
    assert_allclose(fd, expected, rtol=0, atol=1e-6 * np.max(np.abs(expected)))


@pytest.mark.parametrize(
    "t",
    [0.0, 1.5 - 1e-6, 1e9, np.nan, np.inf, -np.inf],
    ids=["before", "just-before", "far-after", "nan", "inf", "-inf"],
)
def test_times_outside_the_trajectory_raise_naming_index_and_value(traj, t):
    times = np.array([traj.start_time, t])
    with pytest.raises(InputError, match=r"t\[1\]: time outside the trajectory") as info:
        traj.eval(times)
    assert info.value.index == 1
    assert (np.isnan(info.value.value) and np.isnan(t)) or info.value.value == t


def test_end_times_evaluate_and_tiny_overshoot_is_tolerated(traj):
    assert_allclose(traj.eval(traj.end_time + 1e-12), traj.eval(traj.end_time), atol=1e-12)
    assert_allclose(traj.eval(traj.start_time), traj.eval(traj.start_time + 0.0))


@pytest.mark.parametrize("bad", [-1, 6, 2.5, 1j], ids=["negative", "six", "fraction",
                                                       "complex"])
def test_bad_derivative_orders_raise(traj, bad):
    with pytest.raises((InputError, TypeError)):
        traj.eval(2.0, bad)


# -------------------------------------------------------------------- sample
@pytest.mark.parametrize("dt", [0.1, 0.01, 0.3, 0.7, 1e-3, 0.123456, 100.0])
def test_sample_includes_both_ends_and_steps_by_dt(traj, dt):
    t, values = traj.sample(dt, derivatives=2)
    assert t[0] == traj.start_time
    assert t[-1] == traj.end_time
    assert values.shape == (3, t.size, 3)
    steps = np.diff(t)
    assert np.all(steps > 0)
    assert_allclose(steps[:-1], dt, rtol=1e-9)
    assert steps[-1] <= dt * (1 + 1e-9)
    for r in range(3):
        assert_allclose(values[r], traj.eval(t, r), rtol=0, atol=0)


@pytest.mark.parametrize("dt", [0.0, -0.1, np.nan, np.inf])
def test_sample_rejects_bad_steps(traj, dt):
    with pytest.raises(InputError, match=r"dt"):
        traj.sample(dt)


def test_sample_when_the_duration_is_a_multiple_of_dt():
    traj = point_to_point(0.0, 1.0, 0.3)
    t, _ = traj.sample(0.1)
    assert t.size == 4 and t[-1] == 0.3
    assert_allclose(t, [0.0, 0.1, 0.2, 0.3], rtol=1e-12)


# ------------------------------------------------------------------ to_drake
def test_to_drake_values_and_derivatives_equal_ours(traj):
    pp = traj.to_drake()
    assert pp.get_number_of_segments() == traj.num_segments
    assert (pp.rows(), pp.cols()) == (3, 1)
    assert_allclose(pp.start_time(), traj.start_time, rtol=0, atol=0)
    assert_allclose(pp.end_time(), traj.end_time, rtol=0, atol=0)
    t = np.linspace(traj.start_time, traj.end_time, 401)
    for r in range(6):
        ours = traj.eval(t, r)
        theirs = np.array([pp.EvalDerivative(s, r)[:, 0] for s in t])
        assert_allclose(theirs, ours, rtol=0, atol=1e-11 * np.max(np.abs(ours)),
                        err_msg=f"derivative {r}")


# -------------------------------------------------------------------- refine
def test_refine_preserves_values_and_cost(traj, rng):
    extra = rng.uniform(traj.start_time, traj.end_time, size=12)
    fine = refine(traj, np.sort(np.concatenate([traj.breaks, extra])))
    assert fine.num_segments == traj.num_segments + 12
    t = np.linspace(traj.start_time, traj.end_time, 777)
    for r in range(6):
        expected = traj.eval(t, r)
        assert_allclose(fine.eval(t, r), expected, rtol=0,
                        atol=1e-11 * np.max(np.abs(expected)), err_msg=f"derivative {r}")
    assert_allclose(fine.jerk_cost(), traj.jerk_cost(), rtol=1e-12)


def test_refine_rejects_break_sets_that_drop_or_extend(traj):
    with pytest.raises(InputError, match=r"contain every existing break"):
        refine(traj, np.delete(traj.breaks, 2))
    with pytest.raises(InputError, match=r"cover the same interval"):
        refine(traj, np.append(traj.breaks, traj.end_time + 1))


# --------------------------------------------------------------- concatenate
def test_concatenate_shifts_and_joins(rng):
    x = rng.normal(size=(3, 2))
    a = point_to_point(x[0], x[1], 1.0)
    b = mjtf([5.0, 5.5, 7.0], np.stack([x[1], x[2], x[0]]))
    joined = concatenate([a, b])
    assert_allclose(joined.breaks, [0.0, 1.0, 1.5, 3.0], rtol=1e-15)
    assert_allclose(joined.jerk_cost(), a.jerk_cost() + b.jerk_cost(), rtol=1e-13)
    assert_allclose(joined.eval(2.0), b.eval(6.0), rtol=0, atol=1e-14)
    # Different degrees are padded to the highest.
    assert concatenate([a.with_degree(6), b]).degree == 6


def test_concatenate_gap_names_the_index_and_gap(rng):
    a = point_to_point([0.0, 0.0], [1.0, 0.0], 1.0)
    b = point_to_point([1.0, 0.5], [2.0, 0.0], 1.0)
    with pytest.raises(InputError, match=r"trajectories\[1\].*got 0\.5") as info:
        concatenate([a, b])
    assert info.value.index == 1
    c = point_to_point([1.0, 0.0], [1.0, 0.25], 1.0)
    with pytest.raises(InputError, match=r"trajectories\[2\].*got 0\.25"):
        concatenate([a, c, b])
    with pytest.raises(InputError, match=r"trajectories\[1\].*dimension"):
        concatenate([a, point_to_point(1.0, 2.0, 1.0)])
    with pytest.raises(InputError, match=r"nothing to concatenate"):
        concatenate([])


# -------------------------------------------------------------- immutability
def test_trajectory_is_immutable(traj):
    with pytest.raises(ValueError, match="read-only"):
        traj.breaks[0] = 0.0
    with pytest.raises(ValueError, match="read-only"):
        traj.coefficients[0, 0, 0] = 0.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        traj.breaks = np.zeros(3)


def test_construction_copies_and_leaves_the_callers_arrays_writable(rng):
    """Regression: the caller's float arrays were frozen (and aliased) by the constructor."""
    breaks = np.array([0.0, 1.0, 2.0])
    coefficients = rng.normal(size=(2, 6, 1))
    base = np.array([0.0, 1.0, 2.0, 3.0])
    view = base[:3]
    t1 = Trajectory(breaks, coefficients)
    t2 = Trajectory(view, coefficients)
    breaks[0] = -1.0  # the caller's arrays stay writable ...
    coefficients[0, 0, 0] = 99.0
    base[1] = 0.5  # ... and changing them (or a view's base) changes no trajectory
    assert t1.breaks[0] == 0.0 and t1.coefficients[0, 0, 0] != 99.0
    assert t2.breaks[1] == 1.0
    times = np.array([0.0, 1.0, 3.0])
    mjtf(times, [0.0, 1.0, 0.0])
    times[0] = -1.0  # mjtf no longer freezes the caller's times


@pytest.mark.parametrize(
    "breaks, coefficients, match",
    [
        ([0.0], np.zeros((0, 6, 1)), r"breaks.*at least two"),
        ([0.0, 1.0, 1.0], np.zeros((2, 6, 1)), r"breaks\[2\].*increase strictly"),
        ([0.0, 1.0], np.zeros((2, 6, 1)), r"coefficients.*shape"),
        ([0.0, 1.0], np.zeros((1, 6)), r"coefficients.*shape"),
    ],
    ids=["one-break", "repeated-break", "too-many-segments", "2-d-coefficients"],
)
def test_bad_construction_raises(breaks, coefficients, match):
    with pytest.raises(InputError, match=match):
        Trajectory(breaks, coefficients)


def test_properties(traj):
    assert traj.dim == 3 and traj.degree == 5 and traj.num_segments == 5
    assert_allclose(traj.duration, traj.end_time - traj.start_time)
    assert_allclose(traj.durations.sum(), traj.duration, rtol=1e-14)
    assert_allclose(traj.segment_jerk_costs().sum(), traj.jerk_cost(), rtol=1e-14)
    shifted = traj.shifted(-4.0)
    assert shifted.start_time == -4.0
    assert_allclose(shifted.eval(-4.0), traj.eval(traj.start_time), rtol=0, atol=0)
    with pytest.raises(InputError, match=r"lower the degree"):
        traj.with_degree(4)


@pytest.mark.parametrize("excess", [1e-10, 1e-8, 0.3], ids=["sliver", "tiny", "part"])
def test_sample_never_ends_with_a_sliver_of_a_step(excess):
    from planner.mj import point_to_point

    dt = 0.01
    traj = point_to_point(0.0, 1.0, 4.0 + excess * dt)
    t, _ = traj.sample(dt)
    assert t[-1] == traj.end_time
    assert np.min(np.diff(t)) >= min(dt, excess * dt) * (1 - 1e-9)
    assert np.min(np.diff(t)) > 1e-6 * dt
