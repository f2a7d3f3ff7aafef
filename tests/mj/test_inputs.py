"""Every bad input is an InputError naming the argument, the index and the value.

The cases are data: (call, expected name, expected index, regex the message must match).
"""

from __future__ import annotations

import numpy as np
import pytest

from planner.errors import InputError, PlannerError
from planner.mj import (
    chord_times,
    hessian_product,
    mjtf,
    mjto,
    optimal_cost,
    point_to_point,
)

P = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [2.0, 1.0]])
T = np.array([0.0, 1.0, 2.0, 3.0])
REPEAT = np.array([[0.0, 0.0], [1.0, 1.0], [1.0, 1.0], [2.0, 0.0]])
REST2 = (np.zeros(2), np.zeros(2))


def with_nan(arr, index, value=np.nan):
    out = np.array(arr, dtype=float)
    out[index] = value
    return out


CASES = [
    # (id, call, name, index, message regex)
    ("chord-coincident", lambda: chord_times(REPEAT, 2.0), "points", 2,
     r"points\[2\]: via points 1 and 2 coincide.*got \[1\. 1\.\]"),
    ("points-nan", lambda: mjtf(T, with_nan(P, (1, 1))), "points", (1, 1),
     r"points\[1, 1\]: must be finite \(got nan\)"),
    ("points-inf-mjto", lambda: mjto(with_nan(P, (2, 0), np.inf), 1.0), "points", (2, 0),
     r"points\[2, 0\]: must be finite \(got inf\)"),
    ("points-nan-1d", lambda: mjtf([0, 1, 2], [0.0, np.nan, 1.0]), "points", (1, 0),
     r"points\[1, 0\].*nan"),
    ("times-nan", lambda: mjtf(with_nan(T, 2), P), "times", 2,
     r"times\[2\]: must be finite \(got nan\)"),
    ("times-inf", lambda: mjtf(with_nan(T, 3, np.inf), P), "times", 3,
     r"times\[3\].*inf"),
    ("times-repeated", lambda: mjtf([0, 1, 1, 3], P), "times", 2,
     r"times\[2\]: must increase strictly \(got 1\); valid: > 1 s \(times\[1\]\)"),
    ("times-decreasing", lambda: mjtf([0, 2, 1, 3], P), "times", 2,
     r"times\[2\]: must increase strictly \(got 1\); valid: > 2"),
    ("one-point-mjtf", lambda: mjtf([0.0], [[1.0, 2.0]]), "points", None,
     r"points: need at least 2 via points \(got 1\)"),
    ("one-point-mjto", lambda: mjto([[1.0, 2.0]], 1.0), "points", None,
     r"points: need at least 2 via points \(got 1\)"),
    ("one-point-chord", lambda: chord_times([3.0], 1.0), "points", None,
     r"need at least 2 via points \(got 1\)"),
    ("times-vs-points", lambda: mjtf([0, 1, 2], P), "times", None,
     r"times: must have one time per via point \(got 3\); valid: 4 times"),
    ("times-2d", lambda: mjtf(np.zeros((4, 1)), P), "times", None, r"times.*1-D"),
    ("points-3d", lambda: mjtf(T, np.zeros((4, 2, 2))), "points", None,
     r"points: must have shape \(n, d\)"),
    ("points-text", lambda: mjtf(T, "abcd"), "points", None, r"points: not numeric"),
    ("start-velocity-length", lambda: mjtf(T, P, start=([1, 2, 3], [0, 0])),
     "start velocity", None, r"start velocity: must have length 2 \(got \(3,\)\)"),
    ("end-acceleration-length", lambda: mjtf(T, P, end=([1, 2], [0, 0, 0])),
     "end acceleration", None, r"end acceleration: must have length 2"),
    ("start-not-a-pair", lambda: mjtf(T, P, start=5.0), "start", None,
     r"start: must be None \(rest\) or a \(velocity, acceleration\) pair \(got 5\)"),
    ("start-nan", lambda: mjto(P, 1.0, start=([np.nan, 0], [0, 0])), "start velocity", 0,
     r"start velocity\[0\]: must be finite \(got nan\)"),
    ("end-inf", lambda: mjtf(T, P, end=([0, 0], [0, np.inf])), "end acceleration", 1,
     r"end acceleration\[1\].*inf"),
    ("duration-zero-mjto", lambda: mjto(P, 0.0), "duration", None,
     r"duration: must be positive and finite \(got 0"),
    ("duration-negative-chord", lambda: chord_times(P, -1.0), "duration", None,
     r"duration.*got -1"),
    ("duration-nan-p2p", lambda: point_to_point(0, 1, np.nan), "duration", None,
     r"duration.*got nan"),
    ("duration-inf-p2p", lambda: point_to_point(0, 1, np.inf), "duration", None,
     r"duration.*got inf"),
    ("p2p-shapes", lambda: point_to_point([0, 0], [1, 1, 1], 1.0), "xf", None,
     r"xf: .*\(got \(3,\)\); valid: shape \(2,\)"),
    ("p2p-start-length", lambda: point_to_point([0, 0], [1, 1], 1.0, start=([1], [1, 2])),
     "start velocity", None, r"start velocity: must have length 2"),
    ("method", lambda: mjto(P, 1.0, method="bfgs"), "method", None,
     r"method: unknown method \(got 'bfgs'\); valid: 'banded', 'snopt', 'ipopt', 'newton', 'scp'"),
    ("solver", lambda: mjtf(T, P, solver="gurobi"), "solver", None,
     r"solver: unknown solver \(got 'gurobi'\)"),
    ("min-duration-too-large", lambda: mjto(P, 1.0, min_duration=0.34), "min_duration",
     None, r"min_duration: .*leaves no freedom \(got 0\.34\); valid: < duration/\(n-1\)"),
    ("min-duration-negative", lambda: mjto(P, 1.0, min_duration=-0.1), "min_duration",
     None, r"min_duration.*got -0\.1"),
    ("min-duration-below-floor", lambda: mjto(P, 1.0, min_duration=1e-4), "min_duration",
     None, r"min_duration: below this fraction of the mean segment duration J\* and its "
     r"gradient lose their digits \(got 0\.0001\); valid: >= 0\.001 × duration/\(n-1\)"),
    ("starts", lambda: mjto(P, 1.0, starts="random"), "starts", None,
     r"starts: unknown global strategy \(got 'random'\); valid: 'auto', 'best', 'all', "
     r"'given'"),
    ("starts-given-without-times", lambda: mjto(P, 1.0, starts="given"), "times", None,
     r"times: starts='given' needs times"),
    ("hessian-product-rows", lambda: hessian_product([1, 1, 1], P, vectors=np.ones(2)),
     "vectors", None, r"vectors: need one row per segment"),
    ("groups-labels", lambda: optimal_cost([1, 1, 1], P, derivatives=2, groups=[0, -1, 1]),
     "groups", None, r"groups: labels must be m non-negative integers"),
    ("mjto-guess-not-increasing", lambda: mjto(P, 1.0, times=[0, 0.5, 0.2, 1]), "times", 2,
     r"times\[2\]: must increase strictly \(got 0\.2\)"),
    ("mjto-guess-wrong-span", lambda: mjto(P, 1.0, times=[0, 0.5, 0.7, 2]), "times", None,
     r"times: the initial guess must run from 0 to the duration"),
    ("weights-negative", lambda: mjtf(T, P, weights=[1, -1, 1, 1]), "weights", 1,
     r"weights\[1\]: must be >= 0.*\(got -1"),
    ("weights-nan", lambda: mjtf(T, P, weights=[1, 1, np.nan, 1]), "weights", 2,
     r"weights\[2\].*nan"),
    ("weights-shape", lambda: mjtf(T, P, weights=[1, 1, 1]), "weights", None,
     r"weights: need one weight per via point"),
    ("weights-all-zero", lambda: mjtf(T, P, weights=0.0), "weights", None,
     r"weights: at least one weight must be positive"),
    ("optimal-cost-negative-h", lambda: optimal_cost([0.5, -0.5, 1.0], P), "h", 1,
     r"h\[1\]: durations must be positive \(got -0\.5\)"),
    ("optimal-cost-nan-h", lambda: optimal_cost([0.5, np.nan, 1.0], P), "h", 1,
     r"h\[1\]: must be finite"),
    ("optimal-cost-h-shape", lambda: optimal_cost([0.5, 0.5], P), "h", None,
     r"h: need one duration per segment \(got \(2,\)\); valid: shape \(3,\)"),
    ("optimal-cost-points-nan", lambda: optimal_cost([1, 1, 1], with_nan(P, (3, 1))),
     "points", (3, 1), r"points\[3, 1\].*nan"),
    ("optimal-cost-derivatives", lambda: optimal_cost([1, 1, 1], P, derivatives=3),
     "derivatives", None, r"derivatives.*got 3"),
    ("optimal-cost-end-length", lambda: optimal_cost([1, 1, 1], P, end=([1], [1])),
     "end velocity", None, r"end velocity: must have length 2"),
]


@pytest.mark.parametrize("call, name, index, pattern", [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])
def test_bad_input_is_an_input_error_naming_argument_index_and_value(call, name, index,
                                                                     pattern):
    with pytest.raises(InputError, match=pattern) as info:
        call()
    err = info.value
    assert err.name == name
    assert err.index == index
    assert isinstance(err, ValueError) and isinstance(err, PlannerError)


def test_messages_carry_the_index_and_the_value_as_text():
    with pytest.raises(InputError) as info:
        mjtf([0.0, 1.0, 0.5, 3.0], P)
    text = str(info.value)
    assert "[2]" in text and "0.5" in text


def test_coincident_points_with_given_times_are_fine_for_mjtf():
    """Fixed times make a repeated point well posed (the motion leaves and returns)."""
    traj = mjtf(T, REPEAT)
    np.testing.assert_allclose(traj.eval(T), REPEAT, rtol=0, atol=1e-14)


def test_coincident_points_mjto_default_guess_falls_back_to_uniform():
    """chord_times refuses coincident consecutive points; mjto's guesses then leave the
    chord out (uniform and the time law remain), and it solves (see test_mjto for what
    the solution is)."""
    from planner.mj.optimal_times.strategy import Problem, initial_guesses

    traj = mjto(REPEAT, 2.0, starts="all")
    problem = Problem(np.asarray(REPEAT, float), (np.zeros(2),) * 2, (np.zeros(2),) * 2,
                       2.0, 1e-3 * 2.0 / 3)
    assert [g[0] for g in initial_guesses(problem)] == ["uniform", "time law"]
    assert set(traj.info.starts) == {"uniform", "time law"}
    uniform = mjtf(np.linspace(0, 2.0, 4), REPEAT)
    assert traj.info.initial_cost <= uniform.jerk_cost()
    assert traj.info.cost < traj.info.initial_cost


def test_extreme_neighbouring_duration_ratio_is_refused():
    """Below MIN_DURATION_RATIO the banded solve would return meaningless states
    (tests/test_numerics.py measures the loss), so mjtf says so instead."""
    from planner.mj.banded import MIN_DURATION_RATIO

    times = [0.0, 1.0, 1.0 + 0.1 * MIN_DURATION_RATIO, 2.0]
    with pytest.raises(InputError, match=r"times\[1\]: segments 0 and 1 last 1 s"):
        mjtf(times, [0.0, 1.0, 2.0, 3.0])
    mjtf([0.0, 1.0, 1.0 + 10 * MIN_DURATION_RATIO, 2.0], [0.0, 1.0, 2.0, 3.0])
