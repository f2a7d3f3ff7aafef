"""Closed-form Jacobian and J̇q̇ (planner.robots.kinematics.fk) against Drake's plant and finite
differences; vectorized RNEA (planner.robots.dynamics) against Drake's inverse dynamics."""

import functools

import numpy as np
import pytest

from planner import robots
from planner.errors import InputError
from planner.robots.dynamics import ChainDynamics
from planner.robots.kinematics.fk import Kinematics
from planner.robots.kinematics.so3 import log_so3
from planner.tolerances import BIAS_RTOL, JACOBIAN_TOL, RNEA_RTOL

NAMES = ["abb_irb120", "fanuc_lrmate200ic"]


@functools.cache
def robot(name, tcp=False):
    r = robots.load(name)
    if tcp:
        X_FT = np.eye(4)
        X_FT[:3, :3] = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        X_FT[:3, 3] = [0.01, -0.02, 0.15]
        r = r.with_tcp(X_FT)
    return r


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(-np.pi, np.pi, (n, 6)), rng.uniform(-3, 3, (n, 6)),
            rng.uniform(-10, 10, (n, 6)))


@pytest.mark.parametrize("tcp", [False, True], ids=["flange", "tcp"])
@pytest.mark.parametrize("name", NAMES)
def test_jacobian_and_bias_equal_drake(name, tcp):
    r = robot(name, tcp)
    kin = Kinematics.of(r)
    q, qd, _ = random_states(200, seed=1)
    X, J = kin.pose_and_jacobian(q)
    np.testing.assert_allclose(X, r.fk(q), rtol=0, atol=1e-14)
    np.testing.assert_allclose(J, r.jacobian(q), rtol=0, atol=JACOBIAN_TOL)
    bias = kin.bias_acceleration(q, qd)
    scale = (np.linalg.norm(qd, axis=1) ** 2)[:, None]
    np.testing.assert_array_less(np.abs(bias - r.bias_acceleration(q, qd)) / scale, BIAS_RTOL)
    # One sample at a time (the RMR path) gives the same numbers.
    single = kin.single()
    for i in range(0, 200, 37):
        Xi, Ji = single(q[i])
        np.testing.assert_allclose(Xi, X[i], atol=1e-15)
        np.testing.assert_allclose(Ji, J[i], atol=1e-15)


@pytest.mark.parametrize("name", NAMES)
def test_jacobian_and_bias_match_finite_differences(name):
    """V = J q̇ from differences of FK along q(t) = q0 + q̇ t, and J̇q̇ = d/dt (J q̇)."""
    r = robot(name, True)
    kin = Kinematics.of(r)
    q, qd, _ = random_states(20, seed=2)
    h = 1e-6
    Xp, Xm = kin.pose(q + h * qd), kin.pose(q - h * qd)
    v_fd = (Xp[:, :3, 3] - Xm[:, :3, 3]) / (2 * h)
    w_fd = log_so3(Xp[:, :3, :3] @ np.swapaxes(Xm[:, :3, :3], 1, 2)) / (2 * h)
    V = np.einsum("nij,nj->ni", kin.jacobian(q), qd)
    np.testing.assert_allclose(V[:, :3], w_fd, atol=1e-7)
    np.testing.assert_allclose(V[:, 3:], v_fd, atol=1e-7)
    h = 1e-5
    dV = (np.einsum("nij,nj->ni", kin.jacobian(q + h * qd), qd)
          - np.einsum("nij,nj->ni", kin.jacobian(q - h * qd), qd)) / (2 * h)
    np.testing.assert_allclose(kin.bias_acceleration(q, qd), dV, atol=1e-7)


def test_resolve_rates_inverts_the_jacobian():
    r = robot("fanuc_lrmate200ic", True)
    kin = Kinematics.of(r)
    q, qd, qdd = random_states(300, seed=3)
    X, J = kin.pose_and_jacobian(q)
    V = np.einsum("nij,nj->ni", J, qd)
    A = np.einsum("nij,nj->ni", J, qdd) + kin.bias_acceleration(q, qd)
    X2, cond, qd2, qdd2 = kin.resolve_rates(q, V, A)
    np.testing.assert_allclose(X2, X, atol=1e-15)
    s = np.linalg.svd(J, compute_uv=False)
    ok = cond < 1e3
    np.testing.assert_allclose(cond[ok], (s[:, 0] / s[:, -1])[ok], rtol=1e-9)
    np.testing.assert_allclose(qd2[ok], qd[ok], atol=1e-8)
    np.testing.assert_allclose(qdd2[ok], qdd[ok], atol=1e-6)
    # An exactly singular J (wrist straight, q5 = 0) gives NaN rates, never an exception.
    qs = np.array([[0.1, 0.2, 0.3, 0.4, 0.0, 0.5]])
    _, c, a, b = kin.resolve_rates(qs, np.ones((1, 6)), np.ones((1, 6)))
    assert c[0] > 1e7 and np.isnan(a).all() and np.isnan(b).all()


def test_kinematics_needs_a_dh_table_and_matching_shapes():
    r = robot("abb_irb120")
    kin = Kinematics.of(r)
    with pytest.raises(InputError, match="qd"):
        kin.bias_acceleration(np.zeros((3, 6)), np.zeros((2, 6)))
    with pytest.raises(InputError, match="V"):
        kin.resolve_rates(np.zeros((3, 6)), np.zeros((2, 6)), np.zeros((3, 6)))


@pytest.mark.parametrize("name", NAMES)
def test_rnea_equals_drake_inverse_dynamics(name):
    r = robot(name)
    chain = ChainDynamics.from_robot(r)
    q, qd, qdd = random_states(300, seed=4)
    tau = chain.inverse_dynamics(q, qd, qdd)
    ref = r.inverse_dynamics(q, qd, qdd)
    assert np.abs(tau - ref).max() <= RNEA_RTOL * np.abs(ref).max()
    np.testing.assert_allclose(chain.inverse_dynamics(q, 0 * q, 0 * q), r.gravity_torques(q),
                               rtol=0, atol=RNEA_RTOL * np.abs(ref).max())
    # Single sample and across the internal block boundary.
    np.testing.assert_allclose(chain.inverse_dynamics(q[0], qd[0], qdd[0]), ref[0],
                               atol=1e-12)
    big = np.repeat(q[:3], 3000, axis=0)
    tb = chain.inverse_dynamics(big, np.repeat(qd[:3], 3000, 0), np.repeat(qdd[:3], 3000, 0))
    np.testing.assert_allclose(tb[::3000], ref[:3], atol=1e-12)
    np.testing.assert_allclose(tb[8999], ref[2], atol=1e-12)


def test_the_one_angle_wrap_lands_in_minus_pi_exclusive_to_pi():
    from planner.robots.kinematics.ik import wrap_angle

    x = np.concatenate([np.linspace(-20, 20, 4001), [np.pi, -np.pi, 3 * np.pi, -3 * np.pi]])
    w = wrap_angle(x)
    assert (w > -np.pi).all() and (w <= np.pi).all()
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(x), atol=1e-12)
    assert wrap_angle(np.array(-np.pi)) == pytest.approx(np.pi)
