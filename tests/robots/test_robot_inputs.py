"""Malformed inputs give InputError naming the argument, index and value."""

import functools

import numpy as np
import pytest

from planner import robots
from planner.errors import InputError


@functools.cache
def robot():
    return robots.load("fanuc_lrmate200ic")


@pytest.mark.parametrize("q, match", [
    (np.zeros(5), r"q: must have shape \(6,\)"),
    (np.zeros((2, 7)), "q: must have shape"),
    (np.zeros((2, 3, 6)), "q: must have shape"),
    ([0, 0, np.nan, 0, 0, 0], r"q\[0, 2\]: must be finite \(got nan\)"),
    (["a"] * 6, "q: not numeric"),
])
def test_bad_joint_vectors(q, match):
    with pytest.raises(InputError, match=match):
        robot().fk(q)


def rot_z(a):
    X = np.eye(4)
    X[:2, :2] = [[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]]
    return X


@pytest.mark.parametrize("make, match", [
    (lambda X: X[:3], r"must have shape \(4, 4\)"),
    (lambda X: X * np.r_[1.01, 1, 1, 1][:, None], "not orthonormal"),
    (lambda X: X @ np.diag([1.0, 1.0, -1.0, 1.0]), "reflection"),
    (lambda X: X + np.r_[0, 0, 0, 1][:, None] * np.r_[0.1, 0, 0, 0], r"last row"),
    (lambda X: X * np.where(np.eye(4) == 1, np.nan, 1), "must be finite"),
])
def test_bad_poses(make, match):
    X = rot_z(0.3)
    X[:3, 3] = [0.4, 0.1, 0.5]
    with pytest.raises(InputError, match=match):
        robot().ik(make(X))


def test_bad_pose_in_a_stack_names_its_index():
    X = np.tile(np.eye(4), (4, 1, 1))
    X[:, :3, 3] = [0.4, 0.0, 0.5]
    X[2, 0, 0] = 2.0
    with pytest.raises(InputError, match=r"X_BT\[2\]: rotation part is not orthonormal") as e:
        robot().reachability(X)
    assert e.value.index == 2


def test_mismatched_dynamics_inputs_and_reference():
    r = robot()
    with pytest.raises(InputError, match="qd: must have the same shape"):
        r.inverse_dynamics(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6)))
    with pytest.raises(InputError, match="q_ref: must have one row per pose"):
        r.ik(np.tile(r.fk(np.zeros(6)), (3, 1, 1)), q_ref=np.zeros((2, 6)))
    with pytest.raises(InputError, match="X_FT"):
        r.with_tcp(np.zeros((4, 4)))


def test_unknown_model_names_the_valid_ones():
    with pytest.raises(InputError, match=r"fanuc_lrmate200ic") as e:
        robots.load("kuka_kr6")
    assert e.value.value == "kuka_kr6"


@pytest.mark.parametrize("name", ["fanuc_lrmate200ic", "abb_irb120"])
def test_float32_poses_are_accepted_and_solved_to_their_precision(name):
    """A float32 pose is orthonormal only to ~1e-7; it is accepted (re-orthonormalized)
    and its IK solutions reproduce it to float32 precision."""
    r = robots.load(name)
    q = np.array([0.2, 0.3, -0.4, 0.5, -0.8, 0.6])
    X32 = r.fk(q).astype(np.float32)
    solutions = r.ik(X32)
    ok = np.isfinite(solutions).all(axis=1)
    assert ok.any()
    X_back = r.fk(solutions[ok])
    np.testing.assert_allclose(X_back, np.broadcast_to(X32, X_back.shape), atol=2e-6)


def test_a_float64_pose_off_by_float32_noise_is_still_refused():
    r = robots.load("abb_irb120")
    X = r.fk(np.zeros(6))
    X[:3, :3] *= 1 + 1e-7  # float32-sized error in a float64 input: not rigid to 1e-9
    with pytest.raises(InputError, match="not orthonormal"):
        r.ik(X)
