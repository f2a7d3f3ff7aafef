"""A payload (a point mass in the flange frame) in the torques of `map_trajectory`:
τ_with − τ_without = J_v(q)ᵀ m (a_P − g), the force a point mass needs, through the
linear Jacobian of the point (an independent reference: the TCP Jacobian of a robot whose
TCP is the payload's point, and its J̇q̇)."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner import robots
from planner.errors import InputError
from planner.robots.mapping.map import _torques


@pytest.mark.parametrize("name", ["fanuc_lrmate200ic", "abb_irb120"])
def test_payload_torques_are_those_of_a_point_mass(name):
    rng = np.random.default_rng(7)
    robot = robots.load(name)
    lower, upper = robot.joint_limits
    q = rng.uniform(lower * 0.5, upper * 0.5, size=(20, 6))
    qd = rng.uniform(-1, 1, size=(20, 6))
    qdd = rng.uniform(-3, 3, size=(20, 6))
    mass, p_FP = 0.7, np.array([0.01, -0.02, 0.08])
    tau0 = _torques(robot, q, qd, qdd)
    tau1 = _torques(robot, q, qd, qdd, (mass, p_FP))
    X_FP = np.eye(4)
    X_FP[:3, 3] = p_FP
    at_p = robot.with_tcp(X_FP)
    J = at_p.jacobian(q)[:, 3:, :]                       # (N, 3, 6), m/rad
    a = np.einsum("nij,nj->ni", J, qdd) + at_p.bias_acceleration(q, qd)[:, 3:]
    g = np.array([0.0, 0.0, -9.81])
    expected = np.einsum("nij,ni->nj", J, mass * (a - g))
    assert_allclose(tau1 - tau0, expected, rtol=1e-9, atol=1e-9)
    assert np.abs(expected).max() > 0.1


def test_zero_payload_is_none_and_bad_payloads_are_refused():
    robot = robots.load("fanuc_lrmate200ic")
    q = np.zeros((2, 6))
    assert_allclose(_torques(robot, q, q, q, (0.0, [0, 0, 0.1])), _torques(robot, q, q, q))
    with pytest.raises(InputError, match="payload"):
        _torques(robot, q, q, q, (-1.0, [0, 0, 0.1]))
    with pytest.raises(InputError, match="payload"):
        _torques(robot, q, q, q, (1.0, [0, 0]))
