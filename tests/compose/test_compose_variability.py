"""Variability of repeats (§1.2): seeded, bounded, times kept increasing and on the beat."""

from __future__ import annotations

import numpy as np
import pytest
from compose_shapes import line, loop

from planner.compose import Item, Placement, Transition, Variability, compose


def items():
    return [Item(primitive=line()),
            Item(primitive=loop(), placement=Placement(translation=[0.3, 0.05, 0.0]),
                 transition=Transition(mode="fixed", duration=0.5)),
            Item(primitive=line(), placement=Placement(translation=[0.5, 0.0, 0.0]))]


VAR = Variability(points=0.002, times=0.1)


@pytest.mark.parametrize("method", ["approximated", "optimized", "assembly"])
def test_same_seed_same_show_other_seed_other_show(method):
    a = compose(items(), method=method, variability=VAR, seed=7)
    b = compose(items(), method=method, variability=VAR, seed=7)
    c = compose(items(), method=method, variability=VAR, seed=8)
    np.testing.assert_array_equal(a.via_points, b.via_points)
    np.testing.assert_array_equal(a.via_times, b.via_times)
    np.testing.assert_array_equal(a.trajectory.coefficients, b.trajectory.coefficients)
    assert np.max(np.abs(a.via_points - c.via_points)) > 1e-4
    assert np.max(np.abs(a.via_times - c.via_times)) > 1e-4


def test_perturbations_stay_within_the_tolerance():
    base = compose(items(), method="approximated")
    for seed in range(20):
        v = compose(items(), method="approximated", variability=VAR, seed=seed)
        moved = np.linalg.norm(v.via_points - base.via_points, axis=1)
        assert np.all(moved <= VAR.points * (1 + 1e-12))
        assert moved[0] <= VAR.points and moved[-1] <= VAR.points  # the show's ends too
        assert np.all(np.diff(v.via_times) > 0)
        # Inside an item each duration varies within the fraction (renormalized), and the
        # item's total duration is kept: the show stays on the beat.
        for (t0, t1), (s0, s1) in zip(v.item_spans, base.item_spans, strict=True):
            assert t1 - t0 == pytest.approx(s1 - s0, rel=1e-12)
        prim = np.flatnonzero(v.segment_kind == "primitive")
        ratio = np.diff(v.via_times)[prim] / np.diff(base.via_times)[prim]
        f = VAR.times
        assert np.all(ratio >= (1 - f) / (1 + f)) and np.all(ratio <= (1 + f) / (1 - f))
        assert v.transition_durations[0] == pytest.approx(0.5, rel=1e-12)  # fixed stays


def test_no_variability_is_the_plain_show():
    base = compose(items(), method="approximated")
    zero = compose(items(), method="approximated", variability=Variability(), seed=3)
    np.testing.assert_array_equal(base.via_points, zero.via_points)
    np.testing.assert_array_equal(base.via_times, zero.via_times)


def test_points_fill_the_ball_uniformly():
    # Uniform in a ball: P(|δ| <= r/2) = 1/8; the mean of |δ| is 3r/4.
    v = Variability(points=1.0)
    moved = []
    for seed in range(40):
        a = compose(items(), method="approximated", variability=v, seed=seed)
        moved.append(a.via_points)
    base = compose(items(), method="approximated").via_points
    d = np.linalg.norm(np.array(moved) - base, axis=2).ravel()
    assert np.mean(d) == pytest.approx(0.75, abs=0.03)
    assert np.mean(d <= 0.5) == pytest.approx(0.125, abs=0.03)


@pytest.mark.parametrize("method", ["assembly", "approximated", "optimized"])
def test_a_join_stays_one_via_point_under_variability(method):
    # Joins are found on the nominal placement: the varied via point is shared, so the
    # primitives still run into each other (no gap of up to twice the radius to bridge).
    a = line()
    joined = [Item(primitive=a), Item(primitive=a, placement=Placement(
        translation=a.points[-1] - a.anchor))]
    c = compose(joined, method=method, variability=VAR, seed=3)
    assert c.transitions[0].shape == "join"
    assert c.via_points.shape[0] == 2 * a.num_via_points - 1
    t = c.via_times
    np.testing.assert_allclose(c.trajectory.eval(t), c.via_points, atol=1e-12)
    if method == "assembly":  # the two own trajectories meet at the shared point
        k = a.num_via_points - 1
        np.testing.assert_allclose(c.trajectory.eval(t[k] - 1e-9)[0], c.via_points[k],
                                   atol=1e-9)
