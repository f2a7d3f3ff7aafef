"""The fast forms of the shared kinematics against their plain matrix forms: the analytic
IK's entry-by-entry solve against the stacked-3×3-product solve it replaced (kept here as
the reference), on random poses, near and at the wrist singularity, with and without a
shoulder restriction."""

import functools

import numpy as np
import pytest

from planner import robots
from planner.robots.kinematics.ik import wrap_angle
from planner.tolerances import REACH_TOL, SHOULDER_SINGULAR_TOL, WRIST_SINGULAR_TOL

NAMES = ["abb_irb120", "fanuc_lrmate200ic"]


@functools.cache
def robot(name):
    return robots.load(name)


def reference_solve(geometry, X_B6, q_ref):
    """The closed-form IK written with stacked 3×3 matrix products (all 8 branches)."""
    dh = geometry.dh
    off = dh.theta_offset
    R = X_B6[:, :3, :3]
    z5 = R @ np.array([0.0, np.sin(dh.alpha[5]), np.cos(dh.alpha[5])])
    p = X_B6[:, :3, 3] - dh.d[5] * z5
    px, py, pz = p[:, 0], p[:, 1], p[:, 2]
    phi = np.where(np.hypot(px, py) > SHOULDER_SINGULAR_TOL, np.arctan2(py, px),
                   q_ref[:, 0] + off[0])
    r = np.cos(phi) * px + np.sin(phi) * py
    theta1 = np.stack([phi, phi + np.pi], axis=1)
    r = np.stack([r, -r], axis=1)
    a1, d1, a2, a3 = dh.a[0], dh.d[0], dh.a[1], dh.a[2]
    x = r - a1
    y = np.sin(dh.alpha[0]) * (pz - d1)[:, None] * np.ones((1, 2))
    cos_e = (x**2 + y**2 - a2**2 - geometry.rho**2) / (2.0 * a2 * geometry.rho)
    reachable = np.abs(cos_e) <= 1.0 + REACH_TOL
    gamma = np.arccos(np.clip(cos_e, -1.0, 1.0))
    up = geometry.elbow_up_sign * np.array([1.0, -1.0])
    sign = np.stack([up, -up], axis=1)[None]
    theta3 = sign * gamma[:, :, None] - geometry.beta
    u = a3 * np.cos(theta3) - geometry.d4p * np.sin(theta3)
    v = a3 * np.sin(theta3) + geometry.d4p * np.cos(theta3)
    theta2 = np.arctan2(y, x)[:, :, None] - np.arctan2(np.cos(dh.alpha[1]) * v, a2 + u)
    theta1 = np.broadcast_to(theta1[:, :, None], theta2.shape)

    def rot(theta, alpha):
        ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
        M = np.zeros(theta.shape + (3, 3))
        M[..., 0, :] = np.stack([ct, -st * ca, st * sa * np.ones_like(ct)], -1)
        M[..., 1, :] = np.stack([st, ct * ca, -ct * sa], -1)
        M[..., 2, 1], M[..., 2, 2] = sa, ca
        return M

    R03 = rot(theta1, dh.alpha[0]) @ rot(theta2, dh.alpha[1]) @ rot(theta3, dh.alpha[2])
    ca6, sa6 = np.cos(dh.alpha[5]), np.sin(dh.alpha[5])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, ca6, sa6], [0.0, -sa6, ca6]])
    Q = np.swapaxes(R03, -1, -2) @ (R @ Rx)[:, None, None]
    k = -np.sin(dh.alpha[3])
    singular = np.hypot(Q[..., 0, 2], Q[..., 1, 2]) <= WRIST_SINGULAR_TOL
    t4 = np.where(singular, (q_ref[:, 3] + off[3])[:, None, None],
                  np.arctan2(k * Q[..., 1, 2], k * Q[..., 0, 2]))
    theta4 = np.stack([t4, np.where(singular, t4, t4 + np.pi)], axis=-1)
    c4, s4 = np.cos(theta4), np.sin(theta4)
    Qe = Q[..., None, :, :]
    theta5 = k * np.arctan2(c4 * Qe[..., 0, 2] + s4 * Qe[..., 1, 2],
                            np.broadcast_to(Qe[..., 2, 2], c4.shape))
    theta6 = np.arctan2(-s4 * Qe[..., 0, 0] + c4 * Qe[..., 1, 0],
                        -s4 * Qe[..., 0, 1] + c4 * Qe[..., 1, 1])
    q = np.stack([np.broadcast_to(theta1[..., None], c4.shape),
                  np.broadcast_to(theta2[..., None], c4.shape),
                  np.broadcast_to(theta3[..., None], c4.shape), theta4, theta5, theta6],
                 axis=-1) - off
    q = wrap_angle(q)
    q[~np.broadcast_to(reachable[:, :, None, None], c4.shape)] = np.nan
    return q.reshape(-1, 8, 6)


def angle_gap(a, b):
    """|a − b| modulo 2π (solutions at ±π may wrap to either end)."""
    return np.abs(wrap_angle(a - b))


def poses_near_and_at_the_wrist_singularity(r, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = r.joint_limits
    q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi), (n, 6))
    q[: n // 4, 4] = rng.choice([0.0, 1e-9, -1e-6, 1e-4], n // 4)
    q[n // 4: n // 4 + 5] = 0.0                                  # the zero pose
    return q, r.fk(q), q + rng.normal(scale=0.2, size=q.shape)


@pytest.mark.parametrize("name", NAMES)
def test_solve_equals_the_matrix_form(name):
    r = robot(name)
    geometry = r._require_ik()
    q, X, ref = poses_near_and_at_the_wrist_singularity(r, 4000, seed=3)
    fast = geometry.solve(X, ref)
    slow = reference_solve(geometry, X, ref)
    np.testing.assert_array_equal(np.isnan(fast), np.isnan(slow))
    gap = np.where(np.isnan(fast), 0.0, angle_gap(fast, slow))
    # q1–q3, q5 to rounding; q4 and q6 to rounding amplified by 1/|sin q5|: the IK's own
    # conditioning near the wrist singularity.
    sin5 = np.abs(np.sin(np.where(np.isnan(fast[..., 4]), 1.0, fast[..., 4])))
    assert gap[..., [0, 1, 2, 4]].max() < 1e-12
    assert (gap[..., [3, 5]] < (1e-12 + 1e-15 / sin5)[..., None]).all()
    # Both are the same poses.
    ok = ~np.isnan(fast[..., 0])
    np.testing.assert_allclose(r.fk(fast[ok]), r.fk(slow[ok]), rtol=0, atol=1e-12)
    s, t = np.where(np.isnan(fast), 0.0, fast), np.where(np.isnan(slow), 0.0, slow)
    # At the singularity itself q4 is the reference's in both.
    exact = np.abs(sin5) < 1e-13
    assert exact.any()
    np.testing.assert_allclose(np.where(exact, s[..., 3], 0), np.where(exact, t[..., 3], 0),
                               atol=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_shoulder_restricted_solve_is_the_full_solve_s_half(name):
    r = robot(name)
    geometry = r._require_ik()
    q, X, ref = poses_near_and_at_the_wrist_singularity(r, 1000, seed=4)
    shoulder = np.random.default_rng(5).integers(0, 2, q.shape[0])
    full = geometry.solve(X, ref)
    half = geometry.solve(X, ref, shoulder)
    rows = np.arange(q.shape[0])[:, None]
    np.testing.assert_array_equal(half, full[rows, 4 * shoulder[:, None] + np.arange(4)])


def jacobians_near_and_at_singularities(r, n, seed):
    """TCP Jacobians (N, 6, 6) of random joints, a quarter of them near the wrist
    singularity (q5 → 0), some at the elbow's (stretched) and some exactly singular."""
    from planner.robots.kinematics.fk import Kinematics

    rng = np.random.default_rng(seed)
    lo, hi = r.joint_limits
    q = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi), (n, 6))
    q[: n // 4, 4] = np.geomspace(1e-9, 0.5, n // 4)
    q[n // 4: n // 4 + 5, 4] = 0.0
    return q, Kinematics.of(r).jacobian(q)


@pytest.mark.parametrize("name", NAMES)
def test_condition_number_equals_svd(name):
    """ω_cond of resolve_rates (extreme eigenvalues of JᵀJ) against numpy's SVD of J:
    to 1e-9 relative up to ω_cond = 1e3 (the damping threshold), to ~eps·ω_cond² beyond
    (σ_min² resolved to eps·σ_max²); +inf only beyond 1e7."""
    from planner.robots.kinematics.fk import gram_condition

    r = robot(name).with_tcp(np.array([[1.0, 0, 0, 0.01], [0, 1, 0, -0.02], [0, 0, 1, 0.15],
                                       [0, 0, 0, 1]]))
    _, J = jacobians_near_and_at_singularities(r, 3000, seed=7)
    s = np.linalg.svd(J, compute_uv=False)
    exact = s[:, 0] / s[:, -1]
    c = gram_condition(np.moveaxis(J, 0, -1))
    finite = np.isfinite(c)
    assert (exact[~finite] > 1e7).all()
    rel = np.abs(c[finite] / exact[finite] - 1)
    assert rel[exact[finite] <= 1e3].max() < 1e-9
    assert (rel < 1e-9 + 1e-14 * exact[finite] ** 2).all()
    assert (exact > 1e3).sum() > 50 and (exact <= 100).sum() > 1000


@pytest.mark.parametrize("name", NAMES)
def test_resolve_rates_wrist_solve_equals_lu(name):
    """q̇ = J⁻¹V and q̈ = J⁻¹(A − J̇q̇) by the spherical wrist's two 3×3 solves equal LU's
    (numpy.linalg.solve) to rounding times ω_cond; NaN exactly where ω_cond > the limit."""
    from planner.robots.kinematics.fk import Kinematics

    r = robot(name).with_tcp(np.array([[0.0, -1, 0, 0.01], [1, 0, 0, -0.02],
                                       [0, 0, 1, 0.15], [0, 0, 0, 1]]))
    kin = Kinematics.of(r)
    assert kin._spherical_wrist
    q, J = jacobians_near_and_at_singularities(r, 3000, seed=8)
    rng = np.random.default_rng(9)
    V, A, qd_rand = (rng.normal(size=(3000, 6)) for _ in range(3))
    X, cond, qd, qdd = kin.resolve_rates(q, V, A, max_condition=1e6)
    ok = cond <= 1e6
    assert (~ok).sum() > 10 and np.isnan(qd[~ok]).all() and np.isnan(qdd[~ok]).all()
    qd_lu = np.linalg.solve(J[ok], V[ok][:, :, None])[:, :, 0]
    bias = kin.bias_acceleration(q[ok], qd_lu)
    qdd_lu = np.linalg.solve(J[ok], (A[ok] - bias)[:, :, None])[:, :, 0]
    c = cond[ok]
    for fast, lu in ((qd[ok], qd_lu), (qdd[ok], qdd_lu)):
        rel = np.linalg.norm(fast - lu, axis=1) / np.linalg.norm(lu, axis=1)
        assert (rel < 1e-14 * c**2).all() and rel[c <= 1e3].max() < 1e-12
    np.testing.assert_allclose(X, r.fk(q), atol=1e-15)


def test_joint_torques_read_the_chain_once_per_robot(monkeypatch):
    """The chain's rigid-body data is read from the plant once per robot, not per call;
    the torques stay Drake's."""
    from planner.robots.dynamics import ChainDynamics
    from planner.robots.mapping.map import joint_torques

    calls = []
    real = ChainDynamics.from_robot.__func__
    monkeypatch.setattr(ChainDynamics, "from_robot",
                        classmethod(lambda cls, r: calls.append(r) or real(cls, r)))
    r = robots.load("abb_irb120")
    rng = np.random.default_rng(12)
    q, qd, qdd = (rng.uniform(-2, 2, (40, 6)) for _ in range(3))
    first = joint_torques(r, q, qd, qdd)
    second = joint_torques(r, q, qd, qdd, payload=(0.5, np.array([0.0, 0.0, 0.1])))
    np.testing.assert_array_equal(joint_torques(r, q, qd, qdd), first)
    assert len(calls) == 1
    ref = r.inverse_dynamics(q, qd, qdd)
    assert np.abs(first - ref).max() <= 1e-12 * np.abs(ref).max()
    assert np.abs(second - first).max() > 1e-3


def test_pose_check_measures_equal_the_matrix_forms():
    """The rigid-pose check's orthonormality error and determinant (elementwise) equal
    ‖RᵀR − I‖_max and det R by matrix products and LAPACK; bad poses are still refused."""
    from planner.errors import InputError
    from planner.robots import validate

    rng = np.random.default_rng(13)
    R, _ = np.linalg.qr(rng.normal(size=(500, 3, 3)))
    R = R * np.sign(np.linalg.det(R))[:, None, None]
    R = R + rng.normal(scale=1e-9, size=R.shape) * (rng.random(500) < 0.5)[:, None, None]
    ortho, det = validate._orthonormality(R)
    ref = np.abs(np.einsum("nji,njk->nik", R, R) - np.eye(3)).max(axis=(1, 2))
    np.testing.assert_allclose(ortho, ref, rtol=0, atol=1e-15)
    np.testing.assert_allclose(det, np.abs(np.linalg.det(R) - 1.0), rtol=0, atol=1e-15)
    X = np.tile(np.eye(4), (3, 1, 1))
    X[1, :3, :3] = np.diag([1.0, 1.0, -1.0])
    with pytest.raises(InputError, match="reflection"):
        validate.poses(X)
    X[1, :3, :3] = np.eye(3) * 1.01
    with pytest.raises(InputError, match="orthonormal"):
        validate.poses(X)
    X[1, :3, :3] = np.eye(3)
    X[2, 3, 2] = 1e-300
    with pytest.raises(InputError, match="last row"):
        validate.poses(X)


@pytest.mark.parametrize("name", NAMES)
def test_reachability_per_column_equals_the_full_array(name):
    """`Robot.reachability` takes each joint's nearest representative on the solve's
    distinct values (solve_columns): bit for bit the values of taking it on all 8
    branches, with and without a shoulder restriction."""
    from planner.robots.kinematics.ik import nearest_representative

    r = robot(name)
    q, X, ref = poses_near_and_at_the_wrist_singularity(r, 2000, seed=14)
    shoulder = np.random.default_rng(15).integers(0, 2, q.shape[0])
    for s in (None, shoulder):
        raw = r._require_ik().solve(X, ref, s)
        full = nearest_representative(raw, ref[:, None, :], r.limits.lower, r.limits.upper)
        np.testing.assert_array_equal(r.reachability(X, q_ref=ref, shoulder=s).q, full)


@pytest.mark.parametrize("name", NAMES)
def test_one_pose_at_a_time_equals_the_batch(name):
    """A pose solved alone (the tracking's and the choice's single-pose calls) gets the
    same bits as in a batch."""
    r = robot(name)
    q, X, ref = poses_near_and_at_the_wrist_singularity(r, 200, seed=16)
    batch = r.reachability(X, q_ref=ref).q
    for i in range(0, 200, 7):
        np.testing.assert_array_equal(r.reachability(X[i], q_ref=ref[i]).q[0], batch[i])
