"""MJTO's global strategy at the level of its parts: a later start that joins an earlier
start's optimum, and the time-law starting guess.

References: the full descent from the same start without the join (it must end at the
optimum the join assumed), the planted optimum (a strict local minimum elsewhere must not
be taken for it), and the guess's own durations against the mean.
"""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner.mj import chord_times, mjto, point_to_point
from planner.mj.optimal_times import structured
from planner.mj.optimal_times.strategy import Problem, initial_guesses

#: Planted moving ends, n = 50: from chord times alone the banded descent stops at a
#: strict local minimum 44× above the optimum (test_mjto.py lists seeds 28, 29, 31).
LOCAL_MINIMUM_SEED = 28


def planted(rng, n, duration=2.0):
    """Samples of one moving-ends point-to-point quintic (as in test_mjto.py): the
    sample times are the optimal via times. Returns (motion, times, points, start, end)."""
    x0, xf = rng.normal(size=(2, 3))
    start = (rng.normal(size=3), rng.normal(size=3))
    end = (rng.normal(size=3), rng.normal(size=3))
    motion = point_to_point(x0, xf, duration, start=start, end=end)
    h = rng.uniform(0.5, 1.5, size=n - 1)
    times = duration * np.concatenate([[0.0], np.cumsum(h)]) / h.sum()
    return motion, times, motion.eval(times), start, end


def _problem(points, duration, start, end):
    m = points.shape[0] - 1
    return Problem(points - points[0], start, end, duration, duration / m * 1e-3)


def _moving_walk(seed, n):
    rng = np.random.default_rng(seed)
    points = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    ends = [(rng.normal(size=3), rng.normal(size=3)) for _ in range(2)]
    return _problem(points, 0.25 * n, *ends)


def test_a_start_that_joins_an_optimum_ends_where_its_full_descent_ends():
    """Moving ends, n = 200: uniform and chord starts reach the same optimum; the chord
    start told about the uniform one's stops early, within JOIN_COST of it, at durations
    within JOIN_DURATION of where its own full descent ends."""
    problem = _moving_walk(1, 200)
    guesses = {name: h for name, h, _ in initial_guesses(problem)}
    first = structured.solve(problem, guesses["uniform"], 1e-9, 2000)
    alone = structured.solve(problem, guesses["chord"], 1e-9, 2000)
    assert first.converged and alone.converged
    c_first = problem.cost(first.h, derivatives=0)
    assert_allclose(problem.cost(alone.h, derivatives=0), c_first, rtol=1e-12)
    joined = structured.solve(problem, guesses["chord"], 1e-9, 2000,
                               known=[(first.h, c_first)])
    assert joined.joined and not joined.converged
    assert joined.iterations < alone.iterations
    cost = problem.cost(joined.h, derivatives=0)
    assert c_first < cost <= c_first * (1 + structured.JOIN_COST)
    assert np.max(np.abs(joined.h / alone.h - 1)) <= 2 * structured.JOIN_DURATION


def test_a_strict_local_minimum_does_not_join_the_global_optimum():
    """Planted moving ends, n = 50 (a seed where a start from chord times stops at a
    strict local minimum): told the planted optimum, that descent still ends at its own
    local minimum (never 'joined'), and mjto's default still returns the optimum."""
    motion, times, points, start, end = planted(
        np.random.default_rng(LOCAL_MINIMUM_SEED), 50)
    problem = _problem(points, 2.0, start, end)
    h_opt = np.diff(times)
    c_opt = problem.cost(h_opt, derivatives=0)
    h0 = np.diff(chord_times(points, 2.0))
    alone = structured.solve(problem, h0, 1e-9, 2000)
    told = structured.solve(problem, h0, 1e-9, 2000, known=[(h_opt, c_opt)])
    assert not told.joined
    assert problem.cost(told.h, derivatives=0) > 5 * c_opt
    assert_allclose(told.h, alone.h, rtol=0, atol=1e-12)
    traj = mjto(points, 2.0, start=start, end=end)
    assert traj.info.success
    assert_allclose(traj.info.cost, motion.jerk_cost(), rtol=1e-10)


@pytest.mark.parametrize("seed", [1, 2, 10])
def test_time_law_guess_stays_near_the_mean_with_large_end_accelerations(seed):
    """Random walk n = 2,000 over 500 s with N(0, 1) end velocities and accelerations:
    in the law's normalized units the accelerations are in the hundreds. The guess keeps
    every duration within 100× the mean and J* within 20× the uniform guess's (with the
    raw end terms, on these seeds: 749–1,060× the mean and 65–169× the uniform J*)."""
    rng = np.random.default_rng(seed)
    n = 2000
    points = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    ends = [(rng.normal(size=3), rng.normal(size=3)) for _ in range(2)]
    problem = _problem(points, 0.25 * n, *ends)
    guesses = {name: (h, c) for name, h, c in initial_guesses(problem)}
    h, cost = guesses["time law with end speeds"]
    mean = problem.duration / (n - 1)
    assert_allclose(h.sum(), problem.duration, rtol=1e-12)
    assert h.max() < 100 * mean
    assert cost < 20 * guesses["uniform"][1]
