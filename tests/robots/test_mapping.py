"""Cartesian → joint mapping (planner.robots.mapping.map): poses, rates and torques against
independent references (FK, Drake's Jacobian and dynamics, finite differences), the limit
report, and the errors for unreachable and singular paths."""

import functools

import numpy as np
import pytest
from _paths import near_singular_line, robot
from pydrake.math import RollPitchYaw, RotationMatrix

from planner.errors import InputError, LimitError, SingularityError, UnreachableError
from planner.mj import mjtf, point_to_point
from planner.robots.kinematics.orientation import KeyOrientations
from planner.robots.kinematics.so3 import log_so3
from planner.robots.mapping.limits import check_limits
from planner.robots.mapping.map import map_trajectory
from planner.robots.model.limits import Limits
from planner.tolerances import MAPPING_POSE_TOL, MAPPING_RATE_RTOL

NAMES = ["abb_irb120", "fanuc_lrmate200ic"]
CENTRE = {"abb_irb120": np.array([0.35, 0.0, 0.40]),
          "fanuc_lrmate200ic": np.array([0.42, 0.0, 0.35])}


@functools.cache
def show(name, n=8, duration=4.0, seed=0):
    """An MJTF position path through n random via points near the arm's front, and MJ key
    orientations at the via times (tool z roughly forward, tilted by up to 0.3 rad)."""
    rng = np.random.default_rng(seed)
    times = np.linspace(0, duration, n)
    pos = mjtf(times, CENTRE[name] + rng.uniform(-0.08, 0.08, (n, 3)))
    keys = [RollPitchYaw(rng.uniform(-0.3, 0.3), np.pi / 2 + rng.uniform(-0.3, 0.3),
                         rng.uniform(-0.3, 0.3)) for _ in range(n)]
    return pos, KeyOrientations(times, keys)


@functools.cache
def mapped(name):
    pos, ori = show(name)
    return map_trajectory(robot(name), pos, ori)


@pytest.mark.parametrize("name", NAMES)
def test_fk_of_the_joints_is_the_input_pose(name):
    jt = mapped(name)
    pos, ori = show(name)
    assert jt.times.size == 4001 and jt.dt == pytest.approx(1e-3)
    X = robot(name).fk(jt.q)  # Drake-independent DH product of the robot, not the mapping's
    np.testing.assert_allclose(X[:, :3, 3], pos.eval(jt.times), rtol=0, atol=MAPPING_POSE_TOL)
    ang = np.linalg.norm(log_so3(ori.eval(jt.times).R @ np.swapaxes(X[:, :3, :3], 1, 2)),
                         axis=1)
    assert ang.max() <= MAPPING_POSE_TOL
    assert jt.position_error.max() <= MAPPING_POSE_TOL
    assert jt.rotation_error.max() <= MAPPING_POSE_TOL
    assert np.isfinite(jt.q).all() and np.isfinite(jt.tau).all()
    assert np.abs(np.diff(jt.q, axis=0)).max() < 0.01  # continuous


@pytest.mark.parametrize("name", NAMES)
def test_rates_match_finite_differences_of_the_joints(name):
    """Five-point central differences (errors O(h⁴)), away from the via times where the
    minimum-jerk key orientations are only C² (q⃛ jumps there)."""
    jt = mapped(name)
    t, q = jt.times, np.asarray(jt.q)
    h = t[1] - t[0]
    qd_fd = (-q[4:] + 8 * q[3:-1] - 8 * q[1:-3] + q[:-4]) / (12 * h)
    qdd_fd = (-q[4:] + 16 * q[3:-1] - 30 * q[2:-2] + 16 * q[1:-3] - q[:-4]) / (12 * h**2)
    _, ori = show(name)
    away = np.min(np.abs(t[2:-2, None] - ori.times[None]), axis=1) > 3.5 * h
    np.testing.assert_allclose(jt.qd[2:-2][away], qd_fd[away], rtol=0, atol=1e-8)
    np.testing.assert_allclose(jt.qdd[2:-2][away], qdd_fd[away], rtol=0, atol=1e-5)
    assert not jt.derivatives_from_differences.any()


@pytest.mark.parametrize("name", NAMES)
def test_jacobian_relations_hold_with_drakes_jacobian(name):
    """J q̇ = ẋ and J q̈ + J̇q̇ = ẍ, with J and J̇q̇ from Drake's plant (not the mapping's
    closed form), on every 40th sample; the torques equal Drake's inverse dynamics."""
    r = robot(name)
    jt = mapped(name)
    k = slice(0, None, 40)
    q, qd, qdd = jt.q[k], jt.qd[k], jt.qdd[k]
    J = r.jacobian(q)
    V = np.einsum("nij,nj->ni", J, qd)
    np.testing.assert_allclose(V, jt.velocity[k], rtol=0,
                               atol=MAPPING_RATE_RTOL * np.abs(jt.velocity).max())
    A = np.einsum("nij,nj->ni", J, qdd) + r.bias_acceleration(q, qd)
    np.testing.assert_allclose(A, jt.acceleration[k], rtol=0,
                               atol=MAPPING_RATE_RTOL * np.abs(jt.acceleration).max())
    tau = r.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(jt.tau[k], tau, rtol=0, atol=1e-10 * np.abs(tau).max())


def test_a_violated_speed_limit_is_reported_with_its_time_and_joint():
    r = robot("abb_irb120")
    jt = mapped("abb_irb120")
    speed = np.abs(jt.qd[:, 0])
    lim = 0.5 * speed.max()
    limits = Limits.of(r, velocity=[lim, 10, 10, 10, 10, 10])
    report = check_limits(r, jt.times, jt.q, jt.qd, jt.qdd, jt.tau, limits=limits)
    over = speed > lim
    found = report.of_kind("velocity")
    assert {v.joint for v in found} == {1}
    edges = np.flatnonzero(np.diff(np.r_[0, over.astype(int), 0]))
    assert len(found) == len(edges) // 2
    for v, a, e in zip(found, edges[::2], edges[1::2], strict=True):
        assert (v.t_start, v.t_end) == (jt.times[a], jt.times[e - 1])
        k = a + int(np.argmax(speed[a:e]))
        assert v.t_peak == jt.times[k] and v.value == jt.qd[k, 0]
        assert v.limit == pytest.approx(np.copysign(lim, v.value))
        assert (v.joint_name, v.bound, v.unit) == ("joint_1", "max", "rad/s")
    assert "velocity J1 (joint_1)" in report.summary()
    # The same through map_trajectory, and as an error on request.
    pos, ori = show("abb_irb120")
    with pytest.raises(LimitError) as info:
        map_trajectory(r, pos, ori, limits=limits, on_limit="raise")
    assert info.value.joint == 1 and info.value.time == pytest.approx(found[0].t_start)


def test_unpublished_limits_are_reported_unchecked_and_checked_when_given():
    r = robot("fanuc_lrmate200ic")
    jt = mapped("fanuc_lrmate200ic")
    rep = jt.report
    # Joint accelerations: the registry's estimates; the TCP's: 1 g; torques: none.
    assert rep.checked == {"position": "model file", "velocity": "model file",
                           "acceleration": "robot registry",
                           "tcp_acceleration": "default (1 g)"}
    assert set(rep.unchecked) == {"torque"}
    assert "no effort limits" in rep.unchecked["torque"]
    assert "NOT checked torque" in rep.summary()
    unchecked = Limits.of(r, acceleration=False).unchecked()
    assert "disabled by the caller" in unchecked["acceleration"]
    tau_lim = 0.8 * np.abs(jt.tau).max(axis=0)
    acc_lim = 2.0 * np.abs(jt.qdd).max(axis=0)
    limits = Limits.of(r, acceleration=acc_lim, torque=tau_lim)
    full = check_limits(r, jt.times, jt.q, jt.qd, jt.qdd, jt.tau, limits=limits,
                        tcp_acceleration=jt.acceleration[:, 3:])
    assert not full.unchecked and full.checked["torque"] == "user"
    assert {v.joint for v in full.of_kind("torque")} == set(range(1, 7))
    assert not full.of_kind("acceleration")
    np.testing.assert_allclose(full.peak_ratio["acceleration"], 0.5)
    np.testing.assert_allclose(full.peak_ratio["torque"], 1.25)


def test_position_and_coupled_limits_are_reported_not_saturated():
    """FANUC J3 as the controller measures it, q3 − q2 (coupled limit up to 230°)."""
    r = robot("fanuc_lrmate200ic")
    t = np.linspace(0, 1, 101)
    q = np.tile([0.1, -55 * np.pi / 180, 160 * np.pi / 180, 0.3, 0.6, 0.2], (101, 1))
    q[:, 2] = (160 + 20 * np.sin(np.pi * t)) * np.pi / 180  # q3 − q2 peaks at 235°
    rep = check_limits(r, t, q)
    (v,) = rep.violations
    assert (v.kind, v.joint, v.bound) == ("position", 3, "J3_controller upper")
    assert v.value == pytest.approx(np.radians(235)) and v.limit == pytest.approx(
        np.radians(230))
    assert v.t_peak == pytest.approx(0.5)
    assert "velocity" in rep.unchecked  # no q̇ given: said so


def test_unreachable_path_raises_with_the_time_of_the_first_unreachable_pose():
    r = robot("abb_irb120")
    x0 = CENTRE["abb_irb120"]
    pos = point_to_point(x0, x0 + [0.8, 0.0, 0.0], 2.0)
    R = RotationMatrix(RollPitchYaw(0.0, np.pi / 2, 0.0))
    with pytest.raises(UnreachableError) as info:
        map_trajectory(r, pos, R, dt=1e-2)
    t = np.arange(201) * 1e-2
    X = np.zeros((201, 4, 4))
    X[:, :3, :3], X[:, :3, 3], X[:, 3, 3] = R.matrix(), pos.eval(t), 1.0
    first = int(np.argmax(~r.reachability(X).reachable.any(axis=1)))
    assert 0 < first < 200
    assert info.value.time == pytest.approx(t[first])
    np.testing.assert_allclose(info.value.pose, X[first])
    assert "out of the arm's reach" in str(info.value)
    # The whole stretch is reported (here it runs to the end), and the time only once.
    none = ~r.reachability(X).reachable.any(axis=1)
    assert none[first:].all()
    assert info.value.end_time == pytest.approx(t[-1])
    message = str(info.value)
    assert message.startswith(f"t={t[first]:.4f}…{t[-1]:.4f} s: {200 - first + 1} pose(s)")
    assert message.count(f"{t[first]:.4f}") == 1


def test_a_chosen_configuration_leaving_its_reach_raises_with_the_time():
    """FANUC reaching out along x: the back-shoulder configurations (branches 4–7) run out
    of reach at t = 1.31 s while the front ones go on; started on branch 4 the mapping
    cannot continue without a jump, so it raises. The offline choice avoids it."""
    r = robot("fanuc_lrmate200ic")
    R = RotationMatrix(RollPitchYaw(0.0, np.pi / 2, 0.0))
    pos = point_to_point([0.35, 0.0, 0.35], [0.72, 0.0, 0.35], 2.0)
    with pytest.raises(UnreachableError, match="goes out of reach") as info:
        map_trajectory(r, pos, R, dt=1e-2, branch=4)
    t = np.arange(201) * 1e-2
    X = np.zeros((201, 4, 4))
    X[:, :3, :3], X[:, :3, 3], X[:, 3, 3] = R.matrix(), pos.eval(t), 1.0
    gone = int(np.argmax(~r.reachability(X).reachable[:, 4]))
    assert info.value.time == pytest.approx(t[gone])
    assert map_trajectory(r, pos, R, dt=1e-2).start_branch < 4


def near_singular_trajectory():
    t, X, analytic = near_singular_line()
    pos = point_to_point(X[0, :3, 3], X[-1, :3, 3], 1.0)
    return pos, X[0, :3, :3], analytic


def test_singular_configuration_raises_with_the_time_and_pose():
    r = robot("fanuc_lrmate200ic")
    pos, R, analytic = near_singular_trajectory()
    with pytest.raises(SingularityError) as info:
        map_trajectory(r, pos, R, q_start=analytic[0])
    assert 0.3 < info.value.time < 0.7 and info.value.pose.shape == (4, 4)
    # Mixed IK: RMR passes, but its damped deviation exceeds the default tolerance.
    with pytest.raises(SingularityError, match="tracking tolerance"):
        map_trajectory(r, pos, R, q_start=analytic[0], ik="mixed")
    # Accepting the deviation (and capping the speeds): a continuous, finite result whose
    # rates are finite differences where damping acted.
    jt = map_trajectory(r, pos, R, q_start=analytic[0], ik="mixed", tracking_tolerance=1e-2,
                        max_joint_speed=r.velocity_limits)
    assert jt.rmr_active.any() and jt.derivatives_from_differences.any()
    assert np.isfinite(jt.qd).all() and np.isfinite(jt.qdd).all()
    assert jt.position_error.max() < 1e-2
    # Within the speed limits except where the cap starts acting: the last exactly tracked
    # sample's rate J⁻¹ẋ is reported as it is (the analytic IK needs 42× the limit here).
    assert jt.report.peak_ratio["velocity"].max() < 1.05
    # The recorded deviations are the real ones: FK of the joints (the robot's own DH
    # product, not the mapping's kinematics) against the target poses.
    X_q = r.fk(jt.q)
    expected_pos = np.linalg.norm(X_q[:, :3, 3] - jt.X_BT[:, :3, 3], axis=1)
    expected_rot = np.linalg.norm(log_so3(jt.X_BT[:, :3, :3]
                                          @ np.swapaxes(X_q[:, :3, :3], 1, 2)), axis=1)
    assert expected_pos.max() > 1e-5 and expected_rot.max() > 1e-5  # a real deviation
    np.testing.assert_allclose(jt.position_error, expected_pos, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(jt.rotation_error, expected_rot, rtol=1e-6, atol=1e-12)
    # Where the rates are differences of q, they are the differences (q̈ too, not zeros).
    fd = jt.derivatives_from_differences
    qd_fd = np.gradient(jt.q, jt.times, axis=0, edge_order=2)
    qdd_fd = np.gradient(qd_fd, jt.times, axis=0, edge_order=2)
    inner = fd.copy()
    inner[:3] = inner[-3:] = False
    assert inner.sum() > 10
    scale = np.abs(qdd_fd[inner]).max()
    assert scale > 1.0
    np.testing.assert_allclose(jt.qd[inner], qd_fd[inner], atol=1e-3 * np.abs(qd_fd).max())
    np.testing.assert_allclose(jt.qdd[inner], qdd_fd[inner], atol=0.05 * scale)


def test_a_joint_jump_in_the_final_path_is_refused():
    """The last check of map_trajectory: RMR steps are not checked by the IK stages, so a
    damped RMR pass through the wrist singularity (a 0.22 rad step at t = 0.522 s) must be
    caught there when the jump threshold is below it (start branch held fixed)."""
    r = robot("fanuc_lrmate200ic")
    pos, R, analytic = near_singular_trajectory()
    jt = map_trajectory(r, pos, R, q_start=analytic[0], ik="mixed", tracking_tolerance=1e-2)
    steps = np.abs(np.diff(jt.q, axis=0)).max(axis=1)
    k = int(np.argmax(steps))
    with pytest.raises(SingularityError, match="the joints jump by") as info:
        map_trajectory(r, pos, R, q_start=analytic[0], ik="mixed", tracking_tolerance=1e-2,
                       jump_threshold=0.5 * steps[k], branch=jt.start_branch)
    assert info.value.time == pytest.approx(jt.times[k + 1])


def test_mixed_ik_far_from_singularities_maps_like_the_analytic_ik():
    r = robot("abb_irb120")
    pos, ori = show("abb_irb120", duration=2.0, seed=3)
    a = map_trajectory(r, pos, ori, dt=2e-3)
    m = map_trajectory(r, pos, ori, dt=2e-3, ik="mixed")
    np.testing.assert_allclose(m.q, a.q, atol=1e-8)
    np.testing.assert_allclose(m.qd, a.qd, atol=1e-6)
    assert m.position_error.max() < 1e-9


def test_malformed_inputs_are_named():
    r = robot("abb_irb120")
    pos, ori = show("abb_irb120")
    with pytest.raises(InputError, match="3-D"):
        map_trajectory(r, mjtf([0, 1], [[0.0], [1.0]]), ori)
    with pytest.raises(InputError, match="Trajectory"):
        map_trajectory(r, np.zeros((10, 3)), ori)
    with pytest.raises(InputError, match="dt"):
        map_trajectory(r, pos, ori, dt=0)
    with pytest.raises(InputError, match="cover"):
        map_trajectory(r, pos, KeyOrientations([0.0, 1.0], [np.eye(3), np.eye(3)]))
    with pytest.raises(InputError, match="ik"):
        map_trajectory(r, pos, ori, ik="numeric")
    with pytest.raises(InputError, match="on_limit"):
        map_trajectory(r, pos, ori, on_limit="saturate")
    with pytest.raises(InputError, match="branch"):
        map_trajectory(r, pos, ori, branch=9)
    with pytest.raises(InputError, match="acceleration"):
        Limits.of(r, acceleration=[1, 2, 3])
    with pytest.raises(InputError, match="torque"):
        Limits.of(r, torque=-5)


def test_the_tcp_acceleration_is_checked_against_1_g_by_default():
    """The TCP's linear acceleration along the path, |ẍ|, against Limits.tcp_acceleration
    (default 1 g): one violation per stretch beyond it, reported like a joint's."""
    from planner.robots.model.limits import TCP_ACCELERATION

    r = robot("abb_irb120")
    jt = mapped("abb_irb120")
    a = np.linalg.norm(jt.acceleration[:, 3:], axis=1)
    assert jt.report.peak_ratio["tcp_acceleration"] == pytest.approx(
        [a.max() / TCP_ACCELERATION])
    assert "checked tcp_acceleration (default (1 g)), peak |value|/limit" in \
        jt.report.summary()
    low = 0.5 * a.max()
    rep = check_limits(r, jt.times, jt.q, jt.qd, jt.qdd, jt.tau,
                       limits=Limits.of(r, tcp_acceleration=low),
                       tcp_acceleration=jt.acceleration[:, 3:])
    found = rep.of_kind("tcp_acceleration")
    assert found and rep.checked["tcp_acceleration"] == "user"
    k = int(np.argmax(a))
    assert any(v.t_peak == jt.times[k] and v.value == pytest.approx(a[k]) for v in found)
    assert all((v.joint, v.joint_name, v.limit) == (0, "TCP", low) for v in found)
    assert "TCP acceleration: " in rep.summary()
    off = check_limits(r, jt.times, jt.q, limits=Limits.of(r, tcp_acceleration=low))
    assert off.unchecked["tcp_acceleration"] == "no values were given"
    # Through map_trajectory, as an error on request: no joint to blame.
    pos, ori = show("abb_irb120")
    with pytest.raises(LimitError) as info:
        map_trajectory(r, pos, ori, limits=Limits.of(r, velocity=False, acceleration=False,
                                                     tcp_acceleration=1e-3),
                       on_limit="raise")
    assert info.value.joint is None and "TCP acceleration" in str(info.value)
    with pytest.raises(InputError):
        Limits.of(r, tcp_acceleration=-1.0)


def test_the_mapping_runs_blas_at_one_thread_with_the_same_numbers():
    """map_trajectory holds BLAS at one thread while it maps (seen from inside, through the
    orientation it calls), and gives the same numbers, to the last bit, as the mapping run
    at BLAS's own thread count (a path long enough for OpenBLAS to share out its products
    between threads, where there are several)."""
    from threadpoolctl import threadpool_info

    name = "fanuc_lrmate200ic"
    pos, ori = show(name, n=6, duration=10.0)
    seen = []

    def orientation(t):
        seen.append({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})
        return ori.eval(np.clip(t, 0.0, 10.0)).R

    r = robot(name)
    jt = map_trajectory(r, pos, orientation)
    assert seen and all(threads == {1} for threads in seen)
    free = getattr(map_trajectory, "__wrapped__", map_trajectory)(r, pos, orientation)
    for field in ("q", "qd", "qdd", "tau", "position_error", "rotation_error", "condition",
                  "branch", "errors"):
        np.testing.assert_array_equal(getattr(jt, field), getattr(free, field))
