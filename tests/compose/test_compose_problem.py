"""The composition as a built, inspectable problem (`build_problem`) and its solve
(`solve_problem`): compose() is the two in a row."""

from __future__ import annotations

import numpy as np
import pytest
from compose_shapes import line, loop

from planner.compose import (
    METHODS,
    CompositionProblem,
    Item,
    Placement,
    Transition,
    build_problem,
    compose,
    solve_problem,
)


def show_items():
    """Four items: an optimized transition, a fixed one, an approximated one."""
    return [
        Item(primitive=line(), label="a"),
        Item(primitive=loop(), placement=Placement(translation=[0.3, 0.1, 0.0]), label="b"),
        Item(primitive=line(), placement=Placement(translation=[0.1, 0.3, 0.05]),
             transition=Transition(mode="fixed", duration=0.6), label="c"),
        Item(primitive=loop(), placement=Placement(translation=[-0.2, 0.2, 0.0]),
             transition=Transition(mode="approximated"), label="d"),
    ]


def test_a_built_problem_says_what_is_free_and_fixed():
    problem = build_problem(show_items(), method="optimized")
    assert isinstance(problem, CompositionProblem)
    assert problem.modes == ("optimized", "fixed", "approximated")
    assert problem.free.tolist() == [True, False, False]
    assert problem.free_count == sum(m == "optimized" for m in problem.modes) == 1
    assert problem.labels == ("a", "b", "c", "d")
    n = problem.via_points.shape[0]
    assert problem.durations.shape == problem.segment_kind.shape == (n - 1,)
    # Each transition's duration is its segment's; the fixed one as given.
    seg = problem.transition_segment
    np.testing.assert_array_equal(problem.durations[seg], problem.transition_durations)
    assert problem.transition_durations[1] == 0.6
    assert all(problem.segment_kind[seg] == "transition")
    with pytest.raises(ValueError):
        problem.via_points[0, 0] = 1.0  # read-only: the problem is not changed by a solve


@pytest.mark.parametrize("method", ["assembly", "approximated"])
def test_methods_without_optimization_free_nothing(method):
    problem = build_problem(show_items(), method=method)
    assert problem.free_count == 0
    assert "optimized" not in problem.modes


@pytest.mark.parametrize("method", METHODS)
def test_solving_the_built_problem_is_compose(method):
    items = show_items()
    problem = build_problem(items, method=method)
    a, b = solve_problem(problem), compose(items, method=method)
    np.testing.assert_array_equal(a.trajectory.breaks, b.trajectory.breaks)
    np.testing.assert_array_equal(a.trajectory.coefficients, b.trajectory.coefficients)
    np.testing.assert_array_equal(a.via_points, b.via_points)
    np.testing.assert_array_equal(a.transition_durations, b.transition_durations)
    assert a.jerk_cost == b.jerk_cost
    # The problem is unchanged by its solve, so it solves again to the same result.
    c = solve_problem(problem)
    np.testing.assert_array_equal(c.trajectory.coefficients, a.trajectory.coefficients)


def test_optimized_durations_are_the_free_ones():
    problem = build_problem(show_items(), method="optimized")
    result = solve_problem(problem)
    tdur = result.transition_durations
    fixed = ~problem.free
    np.testing.assert_allclose(tdur[fixed], problem.transition_durations[fixed], rtol=1e-12)
    assert tdur[0] != problem.transition_durations[0]
    assert result.info["success"]


def test_the_solve_lowers_the_problems_objective_to_the_reported_criterion():
    problem = build_problem(show_items(), method="optimized")
    result = solve_problem(problem)
    start = problem.objective()
    solved = problem.objective(result.transition_durations)
    assert result.info["initial_criterion"] == pytest.approx(start, rel=1e-12)
    assert result.info["criterion"] == pytest.approx(solved, rel=1e-12)
    assert solved < start
