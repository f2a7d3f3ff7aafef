"""Inputs the minimum-jerk functions refuse instead of returning NaN, empty arrays or a
bound silently dropped (each case was accepted before)."""

import numpy as np
import pytest

from planner.errors import InputError
from planner.mj import Trajectory, chord_times, mjtf, point_to_point
from planner.mj.trajectory import MAX_SAMPLES


@pytest.fixture
def traj():
    return mjtf([0.0, 1.0, 2.0], [[0.0, 0.0], [1.0, 2.0], [0.0, 1.0]])


def test_chord_times_refuses_a_nan_start_time():
    with pytest.raises(InputError, match="^start_time: must be finite"):
        chord_times([[0, 0], [1, 1], [2, 0]], 2.0, start_time=np.nan)


def test_bounds_with_no_sample_times_are_refused():
    with pytest.raises(InputError, match="^sample_times: bounds need at least one"):
        mjtf([0, 1, 2], [0.0, 1.0, 0.0], velocity_bounds=0.1, sample_times=[])


def test_bounds_at_given_sample_times_still_bind():
    """The guard above must not break real bounds: a tight bound at one sample holds."""
    free = mjtf([0, 1, 2], [0.0, 1.0, 0.0], solver="clarabel")
    speed = abs(free.eval(0.5, 1)[0, 0])
    bounded = mjtf([0, 1, 2], [0.0, 1.0, 0.0], velocity_bounds=0.5 * speed,
                   sample_times=[0.5])
    assert abs(bounded.eval(0.5, 1)[0, 0]) <= 0.5 * speed * (1 + 1e-6)


@pytest.mark.parametrize("field, value", [
    ("coefficients", np.nan), ("coefficients", np.inf), ("breaks", np.inf),
], ids=["nan-coefficient", "inf-coefficient", "inf-break"])
def test_trajectory_refuses_non_finite_data(traj, field, value):
    breaks = np.array(traj.breaks)
    coefficients = np.array(traj.coefficients)
    if field == "breaks":
        breaks[-1] = value
    else:
        coefficients[1, 2, 0] = value
    with pytest.raises(InputError, match=f"^{field}.*must be finite"):
        Trajectory(breaks, coefficients)


@pytest.mark.parametrize("derivatives", [-1, 6, 1.5, True], ids=str)
def test_sample_refuses_a_bad_derivative_order(traj, derivatives):
    with pytest.raises(InputError, match="^derivatives: derivative order out of range"):
        traj.sample(0.1, derivatives=derivatives)


@pytest.mark.parametrize("bad", ["0.5", 0.5 + 1j, [0.5, "x"], b"1"], ids=repr)
def test_eval_refuses_strings_and_complex_times(traj, bad):
    with pytest.raises(InputError, match="^t: not"):
        traj.eval(bad)


@pytest.mark.parametrize("call", [
    lambda tr: tr.sample("0.1"), lambda tr: tr.sample(1j), lambda tr: tr.scaled("2"),
    lambda tr: tr.scaled(np.nan), lambda tr: tr.shifted("1"),
], ids=["sample-str", "sample-complex", "scaled-str", "scaled-nan", "shifted-str"])
def test_sampling_and_scaling_refuse_non_numbers(traj, call):
    with pytest.raises(InputError):
        call(traj)


@pytest.mark.parametrize("x0, xf, duration", [
    ("0", 1.0, 1.0), (0.0, 1 + 2j, 1.0), (0.0, 1.0, "1"), ([0, 0], [1, np.nan], 1.0),
], ids=["x0-str", "xf-complex", "duration-str", "xf-nan"])
def test_point_to_point_uses_the_shared_checks(x0, xf, duration):
    with pytest.raises(InputError):
        point_to_point(x0, xf, duration)


def test_sampling_count_is_capped_with_a_clear_error(traj):
    with pytest.raises(InputError, match=rf"needs .* samples.*at most {MAX_SAMPLES:,}"):
        traj.sample(1e-9)
    t, values = traj.sample(traj.duration / (MAX_SAMPLES // 100))  # well below the cap
    assert t.size == MAX_SAMPLES // 100 + 1 and values.shape == (1, t.size, 2)
