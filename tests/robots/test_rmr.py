"""Resolved Motion Rate (§5.2, Eq. 5.4): exact tracking, behaviour near a wrist singularity,
null-space criteria (Annexe D) that move the joints without moving the task."""

import numpy as np
import pytest
from _paths import near_singular_line, robot

from planner.errors import InputError
from planner.robots.kinematics.fk import Kinematics
from planner.robots.kinematics.so3 import log_so3
from planner.robots.mapping import rmr


def smooth_path(n=1001, duration=1.0):
    t = np.linspace(0, duration, n)
    q = np.stack([0.5 * np.sin(t), 0.3 + 0.2 * np.sin(1.3 * t), 0.2 * np.cos(0.7 * t),
                  0.3 + 0.4 * t, 0.9 + 0.2 * np.sin(t), 0.5 * t], axis=1)
    return t, q


def speeds(t, q):
    return np.abs(np.gradient(q, t, axis=0)).max(axis=0)


@pytest.mark.parametrize("name", ["abb_irb120", "fanuc_lrmate200ic"])
def test_full_task_tracks_exactly_and_equals_the_analytic_solution(name):
    r = robot(name)
    t, q = smooth_path()
    X = r.fk(q)
    res = rmr.track(r, t, X, q[0] + 0.01)  # start off the path: corrected at t0
    assert res.converged.all()
    assert res.position_error.max() <= rmr.RMR_TOLERANCE
    assert res.rotation_error.max() <= rmr.RMR_TOLERANCE
    np.testing.assert_allclose(res.q, q, atol=1e-8)
    assert res.iterations[1:].max() <= 3  # the step and one or two corrections
    assert not res.damped.any()
    seed = rmr.track(r, t, X, q[0] + 0.01, formulation="seed")  # the same for T = I
    np.testing.assert_allclose(seed.q, res.q, atol=1e-12)


def test_straight_line_through_a_near_singular_wrist_without_blow_up():
    r = robot("fanuc_lrmate200ic")
    t, X, analytic = near_singular_line()
    v_an = speeds(t, analytic)
    assert np.abs(analytic[:, 4]).min() < 2e-3
    assert v_an[3] > 100 and v_an[5] > 100  # q4, q6 of the analytic IK blow up (rad/s)
    # Position exact, orientation redundant (projected RMR): bounded speeds, exact position.
    res = rmr.track(r, t, X, analytic[0], task="position")
    v = speeds(t, res.q)
    assert (v < 0.5).all() and (v < r.velocity_limits).all()
    assert res.position_error.max() <= 1e-9 and res.converged.all()
    assert res.rotation_error.max() > 1e-3  # the orientation was given up, as allowed
    assert np.abs(res.q[:, 4]).min() > 0.05  # and the wrist stayed away from q5 = 0
    # The seed's Eq. 5.4 holds the orientation (J†T with an invertible J): only the damped
    # least squares keep it bounded, far below the analytic blow-up.
    seed = rmr.track(r, t, X, analytic[0], task="position", formulation="seed")
    v_seed = speeds(t, seed.q)
    assert seed.damped.any()
    assert v_seed.max() < 0.05 * v_an.max()
    assert seed.position_error.max() < 1e-4


def test_full_task_with_a_speed_cap_is_bounded_and_reports_the_deviation():
    r = robot("fanuc_lrmate200ic")
    t, X, analytic = near_singular_line()
    cap = r.velocity_limits
    res = rmr.track(r, t, X, analytic[0], max_joint_speed=cap)
    step = np.abs(np.diff(res.q, axis=0)).max(axis=0) / np.diff(t).min()
    assert (step <= cap * (1 + 1e-9)).all()
    assert res.speed_limited.any() and not res.converged[res.speed_limited].all()
    # Once the wrist is past the singularity the pose is tracked exactly again.
    assert res.converged[-100:].all()
    assert res.rotation_error[~res.converged].max() > 1e-5  # the deviation is on record


@pytest.mark.parametrize("formulation", rmr.FORMULATIONS)
def test_null_space_criteria_move_the_joints_not_the_task(formulation):
    """Stationary target pose, T = position: joint-limit avoidance moves q through the
    orientation freedom; the position does not move. The projected form's orthogonal
    projection is a descent direction of z_joint (Eq. D.1), so q approaches the middle of
    the ranges; the seed's oblique J†(I − T)J h is not (here z grows): only the task
    invariance is asserted for it."""
    r = robot("abb_irb120")
    q0 = np.array([0.2, 0.5, -0.4, 1.2, 0.9, -1.0])
    t = np.linspace(0, 2, 2001)
    X = np.repeat(r.fk(q0)[None], t.size, axis=0)
    lo, hi = r.joint_limits
    crit = rmr.JointLimitAvoidance.of(r, gain=2.0)
    res = rmr.track(r, t, X, q0, task="position", criteria=[crit], formulation=formulation)
    mid = 0.5 * (lo + hi)
    assert np.abs(res.q[-1] - q0).max() > 0.1
    if formulation == "projected":
        assert np.linalg.norm(res.q[-1] - mid) < 0.8 * np.linalg.norm(q0 - mid)
    assert res.position_error.max() <= 1e-9
    assert res.rotation_error[-1] > 0.1  # the redundant orientation moved
    # T = orientation: now the position is free and the orientation is held.
    res_o = rmr.track(r, t, X, q0, task="orientation", criteria=[crit],
                      formulation=formulation)
    assert res_o.rotation_error.max() <= 1e-9 and res_o.position_error[-1] > 1e-3
    # Target tracking: toward another configuration with the same TCP position.
    target = np.tile(res.q[-1], (t.size, 1))
    res_t = rmr.track(r, t, X, q0, task="position",
                      criteria=[rmr.TargetTracking(target, gain=3.0)], formulation=formulation)
    assert np.abs(res_t.q[-1] - target[-1]).max() < 0.05
    assert res_t.position_error.max() <= 1e-9


def test_projected_null_space_step_is_orthogonal_to_the_task_rows():
    """One RMR step from rest on a fixed pose: the null-space motion's task velocity
    J_v Δq is second order (here below 1e-6 of ‖Δq‖)."""
    r = robot("fanuc_lrmate200ic")
    q0 = np.array([0.1, 0.4, -0.3, 0.8, 1.0, 0.2])
    t = np.array([0.0, 1e-3])
    X = np.repeat(r.fk(q0)[None], 2, axis=0)
    h = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0])
    stepper = rmr.Stepper(kin=Kinematics.of(r), times=t, X=X,
                          T=rmr.task_projector("position"), max_iterations=1,
                          criteria=(rmr.TargetTracking(np.tile(q0 + h, (2, 1)), gain=1.0),))
    stepper.start(0, q0)
    q1 = stepper.solve(1)
    dq = q1 - q0
    Jv = r.jacobian(q0)[3:]
    assert np.linalg.norm(dq) > 1e-4
    assert np.linalg.norm(Jv @ dq) < 1e-6 * np.linalg.norm(dq)


def test_singularity_avoidance_latches_q_ts():
    crit = rmr.SingularityAvoidance(gain=0.1, omega_ps_max=50.0)
    h = crit.start(np.zeros(6))
    q1, q2, q3 = np.full(6, 0.1), np.full(6, 0.2), np.full(6, 0.3)
    np.testing.assert_array_equal(h(0, q1, 40.0), 0.0)
    np.testing.assert_array_equal(h(1, q2, 49.0), 0.0)  # q_TS ← q2 (last below threshold)
    np.testing.assert_allclose(h(2, q3, 100.0), 0.1 * 100.0 * (q2 - q3))
    np.testing.assert_allclose(h(3, q1, 200.0), 0.1 * 200.0 * (q2 - q1))  # still latched
    np.testing.assert_array_equal(h(4, q1, 10.0), 0.0)
    # Fresh state for each run.
    np.testing.assert_allclose(crit.start(q3)(0, q1, 60.0), 0.1 * 60.0 * (q3 - q1))


def test_singularity_avoidance_keeps_the_wrist_away_on_the_seed_formulation():
    r = robot("fanuc_lrmate200ic")
    t, X, analytic = near_singular_line()
    plain = rmr.track(r, t, X, analytic[0], task="position", formulation="seed")
    avoid = rmr.track(r, t, X, analytic[0], task="position", formulation="seed",
                      criteria=[rmr.SingularityAvoidance(gain=0.05)])
    assert np.abs(avoid.q[:, 4]).min() > 10 * np.abs(plain.q[:, 4]).min()
    assert avoid.omega_ps.max() < 0.1 * plain.omega_ps.max()
    assert avoid.converged.all() and avoid.position_error.max() <= 1e-9


def test_task_projectors_and_bad_inputs():
    np.testing.assert_array_equal(np.diag(rmr.task_projector("position")), [0, 0, 0, 1, 1, 1])
    np.testing.assert_array_equal(rmr.task_projector([1, 0, 0, 1, 1, 1]),
                                  np.diag([1, 0, 0, 1, 1, 1]))
    u = np.array([1.0, 1.0, 0, 0, 0, 0]) / np.sqrt(2)
    P = np.eye(6) - np.outer(u, u)
    np.testing.assert_array_equal(rmr.task_projector(P), P)
    with pytest.raises(InputError, match="unknown task"):
        rmr.task_projector("pose")
    with pytest.raises(InputError, match="0 or 1"):
        rmr.task_projector([1, 0.5, 0, 1, 1, 1])
    with pytest.raises(InputError, match="idempotent"):
        rmr.task_projector(2 * np.eye(6))
    r = robot("abb_irb120")
    t, q = smooth_path(11)
    X = r.fk(q)
    with pytest.raises(InputError, match="q_start"):
        rmr.track(r, t, X, q[:2])
    with pytest.raises(InputError, match="formulation"):
        rmr.track(r, t, X, q[0], formulation="liegeois")
    with pytest.raises(InputError, match="tolerance"):
        rmr.track(r, t, X, q[0], tolerance=0)
    with pytest.raises(InputError, match="max_iterations"):
        rmr.track(r, t, X, q[0], max_iterations=0)
    with pytest.raises(InputError, match="gain"):
        rmr.JointLimitAvoidance.of(r, gain=-1)
    with pytest.raises(InputError, match="rate"):
        rmr.TargetTracking(q, rate=q[:3])


def test_rotation_error_of_the_result_is_the_pose_difference():
    r = robot("fanuc_lrmate200ic")
    t, q = smooth_path(101)
    X = r.fk(q)
    res = rmr.track(r, t, X, q[0], task="position",
                    criteria=[rmr.JointLimitAvoidance.of(r, 1.0)])
    Xq = r.fk(res.q)
    ang = np.linalg.norm(log_so3(X[:, :3, :3] @ np.swapaxes(Xq[:, :3, :3], 1, 2)), axis=1)
    np.testing.assert_allclose(res.rotation_error, ang, atol=1e-12)
