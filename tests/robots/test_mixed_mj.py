"""Mixed Cartesian/joint minimum jerk (§5.4): the Cartesian position is followed exactly,
so the Cartesian jerk is unchanged (Eq. 5.10), and J_a* ≤ J_a[q] ≤ J_a[q_c] (Eq. 5.11) on
the four-via-point example of Fig. 5.11's kind, for both arms."""

import functools

import numpy as np
import pytest
from _paths import robot
from pydrake.math import RollPitchYaw

from planner.errors import InputError
from planner.mj import mjtf, point_to_point
from planner.robots.mapping.mixed_mj import mixed_minimum_jerk, sampled_jerk_cost

TIMES = np.array([0.0, 1.0, 2.2, 3.0])
POINTS = {"fanuc_lrmate200ic": np.array([[0.45, -0.15, 0.30], [0.40, 0.10, 0.45],
                                         [0.30, 0.20, 0.25], [0.45, 0.05, 0.20]])}
POINTS["abb_irb120"] = POINTS["fanuc_lrmate200ic"] * [0.9, 1.0, 1.0] + [0.0, 0.0, 0.05]
TOOL_FORWARD = RollPitchYaw(0.0, np.pi / 2, 0.0).ToRotationMatrix()


@functools.cache
def example(name, alpha, gain=20.0):
    return mixed_minimum_jerk(robot(name), TIMES, POINTS[name], TOOL_FORWARD, alpha=alpha,
                              gain=gain, dt=2e-3)


def test_sampled_jerk_cost_matches_the_exact_cost():
    p2p = point_to_point([0.0, 0.1, -0.2], [0.3, -0.1, 0.1], 1.5)
    t = np.linspace(0, 1.5, 1501)
    assert sampled_jerk_cost(t, p2p.eval(t)) == pytest.approx(p2p.jerk_cost(), rel=1e-5)
    assert sampled_jerk_cost(t, p2p.eval(t), stride=10) == pytest.approx(p2p.jerk_cost(),
                                                                         rel=5e-4)
    rng = np.random.default_rng(0)
    traj = mjtf(np.linspace(0, 3, 7), rng.normal(size=(7, 2)))
    t = np.linspace(0, 3, 3001)
    for stride, rel in ((1, 5e-5), (10, 5e-3)):  # O(h²); x⁽⁵⁾ jumps at the via points
        assert sampled_jerk_cost(t, traj.eval(t), stride=stride) == pytest.approx(
            traj.jerk_cost(), rel=rel)
    with pytest.raises(InputError, match="uniformly"):
        sampled_jerk_cost(np.r_[t[:-1], t[-1] + 0.1], traj.eval(t))
    with pytest.raises(InputError, match="5 samples"):
        sampled_jerk_cost(t[:4], traj.eval(t[:4]))


@pytest.mark.parametrize("name", ["abb_irb120", "fanuc_lrmate200ic"])
def test_cartesian_position_and_jerk_unchanged_joint_jerk_in_between(name):
    res = example(name, 0.0)
    # The position of q is the Cartesian MJ's, to the RMR tolerance.
    assert res.position_error.max() <= 1e-11
    np.testing.assert_allclose(robot(name).fk(res.q)[:, :3, 3], res.cartesian.eval(res.times),
                               atol=1e-11)
    # Eq. 5.10: the same Cartesian jerk — equal to the sampled cost of x_c itself with the
    # same scheme (1e-8), and to the exact J_c* within the scheme's accuracy (1e-4).
    stride = int(round(0.01 / (res.times[1] - res.times[0])))
    sampled_c = sampled_jerk_cost(res.times, res.cartesian.eval(res.times), stride=stride)
    assert res.cartesian_jerk["q"] == pytest.approx(sampled_c, rel=1e-8)
    assert res.cartesian_jerk["q"] == pytest.approx(res.cartesian_jerk["x_c"], rel=1e-4)
    # Eq. 5.5: the joint MJ is worse in Cartesian jerk.
    assert res.cartesian_jerk["q_a"] > 1.2 * res.cartesian_jerk["x_c"]
    # Eq. 5.11: J_a* ≤ J_a[q] ≤ J_a[q_c], with margins well above the sampling error.
    a = res.joint_jerk
    assert a["q_a"] == pytest.approx(a["q_a*"], rel=1e-4)
    assert a["q_a*"] * 1.05 < a["q"] < 0.75 * a["q_c"]
    # The redundancy used: the orientation moved away from q_c's by several degrees.
    assert np.degrees(res.orientation_change.max()) > 5
    assert "joint jerk" in res.summary()


def test_alpha_moves_the_joint_jerk_from_joint_mj_toward_cartesian_mj():
    costs = [example("fanuc_lrmate200ic", a).joint_jerk["q"] for a in (0.0, 0.5, 1.0)]
    q_c = example("fanuc_lrmate200ic", 0.0).joint_jerk["q_c"]
    assert costs[0] < costs[1] < costs[2] <= q_c
    change = [example("fanuc_lrmate200ic", a).orientation_change.max() for a in (0.0, 1.0)]
    assert change[1] < 0.3 * change[0]


def test_via_configurations_are_the_ik_of_the_via_poses_on_q_c():
    r = robot("fanuc_lrmate200ic")
    res = example("fanuc_lrmate200ic", 0.0)
    X = r.fk(res.via_joints)
    np.testing.assert_allclose(X[:, :3, 3], POINTS["fanuc_lrmate200ic"], atol=1e-12)
    np.testing.assert_allclose(X[:, :3, :3], np.broadcast_to(TOOL_FORWARD.matrix(), (4, 3, 3)),
                               atol=1e-12)
    k = np.round(TIMES / (res.times[1] - res.times[0])).astype(int)
    np.testing.assert_allclose(res.q_c[k], res.via_joints, atol=1e-9)
    np.testing.assert_allclose(res.q_a[k], res.via_joints, atol=1e-12)
    assert res.q[0] == pytest.approx(res.q_c[0])


def test_bad_weights_and_gains():
    r = robot("abb_irb120")
    with pytest.raises(InputError, match="alpha"):
        mixed_minimum_jerk(r, TIMES, POINTS["abb_irb120"], TOOL_FORWARD, alpha=1.5)
    with pytest.raises(InputError, match="gain"):
        mixed_minimum_jerk(r, TIMES, POINTS["abb_irb120"], TOOL_FORWARD, gain=2000.0)
    with pytest.raises(InputError, match="3-D"):
        mixed_minimum_jerk(r, TIMES, POINTS["abb_irb120"][:, :2], TOOL_FORWARD)
