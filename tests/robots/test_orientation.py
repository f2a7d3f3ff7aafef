"""Orientation paths (Annexe F with Drake's rotation types): SLERP against Drake's
PiecewiseQuaternionSlerp, minimum-jerk rotations against finite differences, conversions
against Drake, input validation."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
from pydrake.math import RollPitchYaw, RotationMatrix

from planner.errors import InputError
from planner.robots.kinematics.orientation import (
    ConstantOrientation,
    FunctionOrientation,
    KeyOrientations,
    as_orientation,
    rotation_matrices,
)
from planner.robots.kinematics.so3 import (
    exp_so3,
    log_so3,
    matrix_to_quaternion,
    pose,
    right_jacobian_apply,
    rotation_rpy,
)

TIMES = np.array([0.0, 1.0, 2.5, 3.0, 4.2])
KEYS = [RollPitchYaw(0.1, 0.2, 0.3), RollPitchYaw(1.0, -0.5, 2.0),
        RollPitchYaw(-0.3, 0.4, -2.5), RollPitchYaw(0.5, 0.5, 0.5),
        RollPitchYaw(2.9, -1.2, 0.1)]
KEY_R = np.stack([RotationMatrix(k).matrix() for k in KEYS])


def fd_rates(path, t, h=1e-5):
    """ω by central differences of R (in B) and α by central differences of ω."""
    Rp, Rm = path.eval(t + h).R, path.eval(t - h).R
    w = log_so3(Rp @ np.swapaxes(Rm, 1, 2)) / (2 * h)
    a = (path.eval(t + h).angular_velocity - path.eval(t - h).angular_velocity) / (2 * h)
    return w, a


def interior(t, h=1e-5):
    return np.min(np.abs(t[:, None] - TIMES[None]), axis=1) > 3 * h


def test_slerp_equals_drake_piecewise_quaternion_slerp():
    path = KeyOrientations(TIMES, KEYS, interpolation="slerp")
    drake = path.to_drake()
    t = np.linspace(0, TIMES[-1], 997)
    s = path.eval(t)
    R_d = np.stack([drake.orientation(ti).rotation() for ti in t])
    w_d = np.stack([np.ravel(drake.angular_velocity(ti)) for ti in t])
    a_d = np.stack([np.ravel(drake.angular_acceleration(ti)) for ti in t])
    np.testing.assert_allclose(s.R, R_d, atol=1e-14)
    m = interior(t)
    np.testing.assert_allclose(s.angular_velocity[m], w_d[m], atol=1e-13)
    np.testing.assert_allclose(s.angular_acceleration[m], a_d[m], atol=0)
    # Quaternions (w, x, y, z), continuous, equal to Drake's up to the sign convention.
    q = s.quaternions()
    q_d = np.stack([drake.orientation(ti).wxyz() for ti in t])
    np.testing.assert_allclose(np.abs(np.einsum("ni,ni->n", q, q_d)), 1.0, atol=1e-13)
    assert (np.einsum("ni,ni->n", q[1:], q[:-1]) > 0).all()


@pytest.mark.parametrize("mode", ["slerp", "minimum_jerk", "spline"])
def test_keys_are_reached_and_rates_match_finite_differences(mode):
    path = KeyOrientations(TIMES, KEYS, interpolation=mode)
    np.testing.assert_allclose(path.eval(TIMES).R, KEY_R, atol=1e-13)
    t = np.linspace(1e-3, TIMES[-1] - 1e-3, 1500)
    s = path.eval(t)
    w, a = fd_rates(path, t)
    m = interior(t)
    scale_w = np.abs(s.angular_velocity).max()
    scale_a = max(np.abs(s.angular_acceleration).max(), 1.0)
    np.testing.assert_allclose(s.angular_velocity[m], w[m], atol=1e-8 * scale_w)
    np.testing.assert_allclose(s.angular_acceleration[m], a[m], atol=1e-6 * scale_a)
    # Rotation matrices stay orthonormal.
    RtR = np.einsum("nji,njk->nik", s.R, s.R)
    np.testing.assert_allclose(RtR, np.broadcast_to(np.eye(3), RtR.shape), atol=1e-13)


def test_minimum_jerk_follows_the_slerp_geodesic_with_the_quintic_profile():
    mj = KeyOrientations(TIMES, KEYS)
    assert mj.interpolation == "minimum_jerk"
    sl = KeyOrientations(TIMES, KEYS, interpolation="slerp")
    k = 1
    h = TIMES[k + 1] - TIMES[k]
    tau = np.linspace(0, 1, 41)
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    np.testing.assert_allclose(mj.eval(TIMES[k] + tau * h).R, sl.eval(TIMES[k] + s * h).R,
                               atol=1e-13)
    # At rest (ω = α = 0) at every key, continuous across them.
    s_keys = mj.eval(TIMES)
    np.testing.assert_allclose(s_keys.angular_velocity, 0, atol=1e-14)
    np.testing.assert_allclose(s_keys.angular_acceleration, 0, atol=1e-12)
    eps = 1e-7
    left, right = mj.eval(TIMES[1:-1] - eps), mj.eval(TIMES[1:-1] + eps)
    np.testing.assert_allclose(left.angular_velocity, right.angular_velocity, atol=1e-5)
    # Angular jerk along one segment equals the quintic's: ½∫‖ω̈‖² = 360 θ²/h⁵ (Eq. 3.5).
    theta = np.linalg.norm(log_so3(KEY_R[k].T @ KEY_R[k + 1]))
    t = TIMES[k] + np.linspace(0, h, 20001)
    a = mj.eval(t).angular_acceleration
    jerk = np.gradient(a, t, axis=0)
    cost = 0.5 * np.trapezoid(np.einsum("ni,ni->n", jerk, jerk), t)
    assert cost == pytest.approx(360 * theta**2 / h**5, rel=1e-4)


def test_spline_passes_keys_without_stopping_and_is_smooth():
    sp = KeyOrientations(TIMES, KEYS, interpolation="spline")
    w = sp.eval(TIMES).angular_velocity
    np.testing.assert_allclose(w[[0, -1]], 0, atol=1e-12)  # rest at both ends
    assert (np.linalg.norm(w[1:-1], axis=1) > 0.1).all()  # moving through the keys
    eps = 1e-7
    left, right = sp.eval(TIMES[1:-1] - eps), sp.eval(TIMES[1:-1] + eps)
    np.testing.assert_allclose(left.angular_acceleration, right.angular_acceleration,
                               atol=1e-4)


def test_spline_unwraps_rotation_vectors_past_pi():
    """Keys turning 0, 170°, 340° about z: the rotation vector must continue past π."""
    ts = np.array([0.0, 1.0, 2.0])
    keys = [RotationMatrix.MakeZRotation(np.radians(a)) for a in (0, 170, 340)]
    sp = KeyOrientations(ts, keys, interpolation="spline")
    t = np.linspace(0, 2, 401)
    w = sp.eval(t).angular_velocity
    assert (w[1:-1, 2] > 0).all() and np.abs(w[:, :2]).max() < 1e-12  # never turns back
    np.testing.assert_allclose(sp.eval(ts).R, np.stack([k.matrix() for k in keys]),
                               atol=1e-13)


def test_function_orientation_by_finite_differences_matches_closed_form():
    axis = np.array([1.0, 2.0, 2.0]) / 3.0

    def angle(t):
        return 0.7 * np.sin(1.3 * t)

    path = FunctionOrientation(lambda t: exp_so3(angle(t)[:, None] * axis))
    t = np.linspace(0, 3, 50)
    s = path.eval(t)
    np.testing.assert_allclose(s.angular_velocity, (0.7 * 1.3 * np.cos(1.3 * t))[:, None]
                               * axis, atol=1e-6)
    np.testing.assert_allclose(s.angular_acceleration,
                               (-0.7 * 1.3**2 * np.sin(1.3 * t))[:, None] * axis, atol=1e-5)
    given = FunctionOrientation(lambda t: exp_so3(angle(t)[:, None] * axis),
                                angular_velocity=lambda t: np.zeros((t.size, 3)),
                                angular_acceleration=lambda t: np.ones((t.size, 3)))
    assert (given.eval(t).angular_acceleration == 1).all()


def test_conversions_agree_with_drake():
    rng = np.random.default_rng(5)
    R = np.stack([RotationMatrix(RollPitchYaw(rng.uniform(-3, 3, 3))).matrix()
                  for _ in range(300)])
    q = matrix_to_quaternion(R)
    q_d = np.stack([RotationMatrix(Ri).ToQuaternion().wxyz() for Ri in R])
    q_d *= np.sign(q_d[:, :1])
    np.testing.assert_allclose(q, q_d, atol=1e-14)
    for spec in (RotationMatrix(R[0]), Quaternion(q_d[0]), RollPitchYaw(RotationMatrix(R[0])),
                 AngleAxis(RotationMatrix(R[0]).ToAngleAxis()), R[0], q_d[0]):
        Rs, single = rotation_matrices(spec)
        assert single
        np.testing.assert_allclose(Rs[0], R[0], atol=1e-14)
    np.testing.assert_allclose(rotation_matrices([RotationMatrix(x) for x in R[:3]])[0],
                               R[:3], atol=1e-15)


@pytest.mark.parametrize("angle", [0.0, 1e-9, 1e-5, 0.3, 3.0, np.pi - 1e-5, np.pi - 1e-9,
                                   np.pi])
def test_log_exp_round_trip_including_near_pi(angle):
    u = np.random.default_rng(6).normal(size=(20, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    R = exp_so3(angle * u)
    r = log_so3(R)
    np.testing.assert_allclose(exp_so3(r), R, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), angle, atol=1e-14)


def test_right_jacobian_maps_rotation_vector_rates_to_body_rates():
    rng = np.random.default_rng(7)
    r = rng.normal(size=(30, 3)) * 1.5
    r[:3] *= 1e-6  # the series branch
    rd = rng.normal(size=(30, 3))
    h = 1e-6
    body = log_so3(np.swapaxes(exp_so3(r - h * rd), 1, 2) @ exp_so3(r + h * rd)) / (2 * h)
    np.testing.assert_allclose(right_jacobian_apply(r, rd), body, atol=1e-8)


def test_constant_and_coercion():
    c = as_orientation(RollPitchYaw(0.1, 0.2, 0.3))
    assert isinstance(c, ConstantOrientation)
    s = c.eval(np.array([0.0, 1.0]))
    assert (s.angular_velocity == 0).all() and s.R.shape == (2, 3, 3)
    assert isinstance(as_orientation((TIMES, KEYS)), KeyOrientations)
    assert isinstance(as_orientation(lambda t: np.broadcast_to(np.eye(3), (t.size, 3, 3))),
                      FunctionOrientation)


def test_malformed_orientations_are_named():
    with pytest.raises(InputError, match="orthonormal"):
        rotation_matrices(np.diag([1.0, 1.0, 1.1]))
    with pytest.raises(InputError, match="det"):
        rotation_matrices(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(InputError, match="unit norm"):
        rotation_matrices([1.0, 0.1, 0.0, 0.0])
    with pytest.raises(InputError, match="must increase strictly"):
        KeyOrientations([0.0, 1.0, 1.0], KEYS[:3])
    with pytest.raises(InputError, match="one time per key"):
        KeyOrientations([0.0, 1.0], KEYS[:3])
    with pytest.raises(InputError, match="not numeric"):
        KeyOrientations(["0", "1", "2"], KEYS[:3])
    with pytest.raises(InputError, match="one time per key"):
        KeyOrientations([], quaternions=np.zeros((0, 4)))
    with pytest.raises(InputError, match="two key orientations or more"):
        KeyOrientations([0.5], KEYS[:1]).to_drake()
    with pytest.raises(InputError, match="interpolation"):
        KeyOrientations(TIMES, KEYS, interpolation="cubic")
    with pytest.raises(InputError, match="outside"):
        KeyOrientations(TIMES, KEYS).eval([5.0])
    with pytest.raises(InputError, match="callable"):
        FunctionOrientation(3.0)
    with pytest.raises(InputError, match="one rotation"):
        ConstantOrientation(KEY_R)


def test_rotation_rpy_is_drakes_roll_pitch_yaw_and_pose_places_it():
    rng = np.random.default_rng(3)
    for rpy in rng.uniform(-np.pi, np.pi, (20, 3)):
        np.testing.assert_array_equal(rotation_rpy(rpy),
                                      RollPitchYaw(*rpy).ToRotationMatrix().matrix())
        deg = np.degrees(rpy)
        np.testing.assert_array_equal(rotation_rpy(deg, degrees=True),
                                      RotationMatrix(RollPitchYaw(*np.radians(deg))).matrix())
    # R = Rz(yaw) Ry(pitch) Rx(roll): a quarter turn in yaw maps x onto y.
    np.testing.assert_allclose(rotation_rpy([0, 0, 90], degrees=True) @ [1, 0, 0],
                               [0, 1, 0], atol=1e-15)
    X = pose([0.1, 0.2, 0.3], [180, 0, 0], degrees=True)
    assert not X.flags.writeable
    np.testing.assert_array_equal(X[:3, 3], [0.1, 0.2, 0.3])
    np.testing.assert_array_equal(X[3], [0, 0, 0, 1])
    np.testing.assert_array_equal(X[:3, :3], rotation_rpy([np.pi, 0, 0]))



def test_key_orientations_from_quaternions_keep_them_and_a_single_key_is_constant():
    q = matrix_to_quaternion(KEY_R) * 1.0000001  # within the unit-norm tolerance
    keys = KeyOrientations(TIMES, quaternions=q)
    np.testing.assert_array_equal(keys.quaternions, q / np.linalg.norm(q, axis=1)[:, None])
    np.testing.assert_allclose(keys.rotations, KEY_R, atol=1e-12)
    derived = KeyOrientations(TIMES, KEY_R).quaternions  # signs continuous along the keys
    np.testing.assert_allclose(np.abs(np.einsum("ni,ni->n", derived, keys.quaternions)), 1.0,
                               atol=1e-12)
    assert (np.einsum("ni,ni->n", derived[1:], derived[:-1]) >= 0).all()
    one = KeyOrientations([0.5], quaternions=q[:1])
    assert one.start_time is None and one.end_time is None
    s = one.eval([-1.0, 0.5, 7.0])
    np.testing.assert_allclose(s.R, np.broadcast_to(KEY_R[0], (3, 3, 3)), atol=1e-12)
    assert not s.angular_velocity.any() and not s.angular_acceleration.any()
    with pytest.raises(InputError, match="orientations.times") as info:
        KeyOrientations([0.0, 0.0], quaternions=q[:2], name="orientations")
    assert "must increase strictly" in str(info.value)
    with pytest.raises(InputError, match="orientations.quaternions"):
        KeyOrientations([0.0, 1.0], quaternions=[[1.0, 1.0, 0, 0], [1.0, 0, 0, 0]],
                        name="orientations")
    with pytest.raises(InputError, match="one of the two"):
        KeyOrientations(TIMES, KEY_R, quaternions=q)
