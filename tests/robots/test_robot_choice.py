"""Solution choice along a path (§5.1.3): online keeps the configuration and saturates,
tracking q_free (Fig. 5.3); offline picks the branch of least e_i (Eq. 5.3)."""

import functools

import numpy as np
import pytest

from planner import robots
from planner.errors import InputError, LimitError, UnreachableError
from planner.robots.mapping.choice import choose_offline, choose_online

DEG = np.pi / 180


@functools.cache
def robot(name):
    return robots.load(name)


def j1_sweep(n=201):
    """FANUC path whose J1 goes 150 → 190 → 150 deg (limit 170); q2 < 0 leans the arm
    back, so this is a back-shoulder configuration (the wrist centre is behind the J1 axis)."""
    t = np.linspace(0.0, 1.0, n)
    q = np.tile([0.0, -0.5, 0.9, 0.3, 0.6, 0.2], (n, 1))
    q[:, 0] = (150 + 40 * np.sin(np.pi * t)) * DEG
    return t, q


def test_online_keeps_the_configuration_and_saturates_j1():
    r = robot("fanuc_lrmate200ic")
    t, q_true = j1_sweep()
    X = r.fk(q_true)
    sol = choose_online(r, t, X, q_start=q_true[0])
    np.testing.assert_allclose(sol.q_free, q_true, atol=1e-9)  # tracks q_free through 190°
    assert np.all(sol.branch == sol.branch[0]) and not sol.switches
    over = q_true[:, 0] > 170 * DEG
    np.testing.assert_allclose(sol.q[over, 0], 170 * DEG, atol=0)
    np.testing.assert_allclose(sol.q[~over], q_true[~over], atol=1e-9)
    np.testing.assert_array_equal(sol.saturated[:, 0], over)
    assert not sol.saturated[:, 1:].any()
    (ev,) = sol.events
    assert (ev.joint, ev.joint_name, ev.bound) == (1, "joint_1", "upper")
    assert ev.t_start == pytest.approx(t[over][0]) and ev.t_end == pytest.approx(t[over][-1])
    assert ev.max_excess == pytest.approx(20 * DEG, abs=1e-9)
    # Another configuration was within limits meanwhile: the online rule did not jump to it.
    assert r.reachability(X[over]).mask.any(axis=1).all()
    assert "saturated J1" in sol.summary()


def test_offline_picks_the_branch_with_the_least_error():
    r = robot("fanuc_lrmate200ic")
    t, q_true = j1_sweep()
    sol = choose_offline(r, t, r.fk(q_true), q_start=q_true[0])
    assert sol.method == "offline" and sol.errors.shape == (8,)
    assert sol.start_branch == int(np.argmin(sol.errors))
    assert sol.errors[sol.start_branch] == 0.0 and not sol.any_saturated
    np.testing.assert_allclose(r.fk(sol.q), r.fk(q_true), atol=1e-9)
    # The branch the path was made on: e = ½ ∫ |q1 − 170°| dt where q1 > 170°.
    made_on = int(np.nanargmin(np.abs(r.ik(r.fk(q_true[0])) - q_true[0]).max(axis=1)))
    assert made_on >> 2 == 1 and sol.start_branch >> 2 == 0  # front shoulder: q1 −30…10°
    excess = np.maximum(q_true[:, 0] - 170 * DEG, 0.0)
    expected = 0.5 * np.sum(0.5 * (excess[1:] + excess[:-1]) * np.diff(t))
    assert sol.errors[made_on] == pytest.approx(expected, rel=1e-9)
    assert expected > 0


def test_coupled_j3_limit_is_saturated_and_reported():
    r = robot("fanuc_lrmate200ic")
    t = np.linspace(0, 1, 101)
    q_true = np.tile([0.1, -55 * DEG, 160 * DEG, 0.3, 0.6, 0.2], (101, 1))
    q_true[:, 2] = (160 + 20 * np.sin(np.pi * t)) * DEG  # q3 − q2 reaches 235° > 230°
    sol = choose_online(r, t, r.fk(q_true), q_start=q_true[0])
    np.testing.assert_allclose(sol.q_free, q_true, atol=1e-9)
    j3c = sol.q[:, 2] - sol.q[:, 1]
    assert j3c.max() <= 230 * DEG + 1e-12
    np.testing.assert_allclose(sol.q[:, 1], q_true[:, 1], atol=1e-12)  # q2 untouched
    (ev,) = sol.events
    assert (ev.joint, ev.bound) == (3, "J3_controller")
    assert ev.max_excess == pytest.approx(5 * DEG, abs=1e-6)


@pytest.mark.parametrize("name, q6_from, q6_to, saturates", [
    ("fanuc_lrmate200ic", 340, 380, True),  # limit 360°: saturated, not wrapped to −340°
    ("abb_irb120", 350, 395, False),  # limit 400°: followed past 2π
])
def test_joint6_is_compared_modulo_2pi(name, q6_from, q6_to, saturates):
    r = robot(name)
    t = np.linspace(0, 2, 81)
    q_true = np.tile([0.2, 0.3, -0.1, 0.4, 0.7, 0.0], (81, 1))
    q_true[:, 5] = np.linspace(q6_from, q6_to, 81) * DEG
    sol = choose_online(r, t, r.fk(q_true), q_start=q_true[0])
    np.testing.assert_allclose(sol.q_free, q_true, atol=1e-9)
    assert sol.any_saturated == saturates
    if saturates:
        assert sol.q[:, 5].max() == pytest.approx(2 * np.pi)
        assert [(e.joint, e.bound) for e in sol.events] == [(6, "upper")]


@pytest.mark.parametrize("name, base", [
    ("abb_irb120", [0.3, 0.2, -0.3, 0.9, 0.0, -0.5]),
    ("fanuc_lrmate200ic", [0.3, 0.2, -0.3, 0.9, 0.0, -0.5]),
    ("fanuc_lrmate200ic", [0.0, 0.8, 0.0, 0.9, 0.0, -0.5]),  # back shoulder out of reach
])
def test_wrist_singularity_crossing_is_continuous(name, base):
    r = robot(name)
    t = np.linspace(0, 1, 61)  # q5 passes exactly through 0 at the middle sample
    q_true = np.tile(base, (61, 1))
    q_true[:, 4] = np.linspace(0.4, -0.4, 61)
    sol = choose_online(r, t, r.fk(q_true), q_start=q_true[0])
    np.testing.assert_allclose(sol.q_free, q_true, atol=1e-9)
    assert sol.switches and not any(s.jump for s in sol.switches)
    assert {(s.from_branch & 1, s.to_branch & 1) for s in sol.switches} == {(0, 1)}
    off = choose_offline(r, t, r.fk(q_true), q_start=q_true[0])
    assert np.isfinite(off.errors).any()
    np.testing.assert_allclose(r.fk(off.q), r.fk(q_true), atol=1e-9)


def test_raise_policy_and_unreachable_path():
    r = robot("fanuc_lrmate200ic")
    t, q_true = j1_sweep(51)
    X = r.fk(q_true)
    with pytest.raises(LimitError) as info:
        choose_online(r, t, X, q_start=q_true[0], on_limit="raise")
    assert info.value.joint == 1 and t[0] < info.value.time < 0.5
    X_far = X.copy()
    X_far[30, :3, 3] = [3.0, 0.0, 0.0]
    with pytest.raises(UnreachableError) as info:
        choose_offline(r, t, X_far)
    assert info.value.time == pytest.approx(t[30])


def test_malformed_path_inputs():
    r = robot("abb_irb120")
    X = r.fk(np.zeros((3, 6)))
    with pytest.raises(InputError, match="must increase strictly"):
        choose_online(r, [0.0, 1.0, 1.0], X)
    with pytest.raises(InputError, match="times"):
        choose_online(r, [0.0, 1.0], X)
    with pytest.raises(InputError, match="on_limit"):
        choose_offline(r, [0.0, 1.0, 2.0], X, on_limit="clip")
    with pytest.raises(InputError, match="q_start"):
        choose_online(r, [0.0, 1.0, 2.0], X, q_start=np.zeros((2, 6)))
