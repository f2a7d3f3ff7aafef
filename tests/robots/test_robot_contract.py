"""The robots side of the numerical contract (planner/tolerances.py): the thresholds the
code compares with, each tested on both sides of its bound (0.5× accepted, 10× refused),
with the geometry measured independently (the matrices themselves, DH frames from FK).

* RIGID_TOL: a pose / rotation off by 0.5·RIGID_TOL is accepted, by 10·RIGID_TOL refused
  (orthonormality and, separately, the determinant), and the last row must be exact;
* LIMIT_TOL: a joint (or a coupled combination) 0.5·LIMIT_TOL beyond its limit is within
  limits, 10·LIMIT_TOL beyond is a violation (Limits, Robot, check_limits);
* REACH_TOL: a fully stretched arm whose elbow cosine exceeds 1 by 0.5·REACH_TOL is solved
  (FK of the solution is the pose), by 10·REACH_TOL it is out of reach;
* WRIST_SINGULAR_TOL: sin q5 at 0.5·tol (and 0): q4 is the reference's; at 10·tol: q4 is
  the pose's own;
* SHOULDER_SINGULAR_TOL: the wrist centre 0.5·tol from the J1 axis: q1 is the reference's;
  at 10·tol: q1 points at the wrist centre.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from _paths import rotation_angle

from planner import robots
from planner.errors import InputError
from planner.robots import KeyOrientations, Limits, check_limits
from planner.tolerances import (
    IK_POSITION_TOL,
    IK_ROTATION_TOL,
    LIMIT_TOL,
    REACH_TOL,
    RIGID_TOL,
    SHOULDER_SINGULAR_TOL,
    WRIST_SINGULAR_TOL,
)

NAMES = ["abb_irb120", "fanuc_lrmate200ic"]
INSIDE, OUTSIDE = 0.5, 10.0  # multiples of each tolerance on either side of it


@functools.cache
def robot(name):
    return robots.load(name)


def angle_diff(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - b))))




def assert_round_trip(r, sol, X):
    """Every finite solution's FK is the pose X (IK_POSITION_TOL, IK_ROTATION_TOL)."""
    ok = ~np.isnan(sol[:, 0])
    assert ok.any()
    Xs = r.fk(sol[ok])
    assert np.linalg.norm(Xs[:, :3, 3] - X[:3, 3], axis=1).max() <= IK_POSITION_TOL
    assert rotation_angle(Xs[:, :3, :3], X[:3, :3]).max() <= IK_ROTATION_TOL


# ---------------------------------------------------------------------- RIGID_TOL
def rigidity(R):
    """(‖RᵀR − I‖∞, |det R − 1|), measured here."""
    return (float(np.abs(R.T @ R - np.eye(3)).max()), float(abs(np.linalg.det(R) - 1.0)))


def sheared(R, eps):
    """R (I + εS), S symmetric with S01 = S10 = 1: ‖·ᵀ· − I‖∞ = 2ε, det − 1 = −ε²."""
    S = np.zeros((3, 3))
    S[0, 1] = S[1, 0] = 1.0
    return R @ (np.eye(3) + eps * S)


def scaled(R, eps):
    """(1 + ε) R: ‖·ᵀ· − I‖∞ ≈ 2ε, |det − 1| ≈ 3ε."""
    return (1.0 + eps) * R


def accepts_pose(r, X):
    try:
        sol = r.ik(X)
    except InputError as exc:
        assert "rigid" in str(exc) or "orthonormal" in str(exc), exc
        return False
    assert np.isfinite(sol).any()
    return True


def accepts_rotation(R):
    try:
        KeyOrientations([0.0], [R])
    except InputError as exc:
        assert "rotation" in str(exc), exc
        return False
    return True


def abb_pose():
    """A reachable pose of the ABB arm, whose rotation the rigidity tests perturb."""
    return robot("abb_irb120").fk(np.array([0.3, 0.2, -0.4, 0.5, 0.7, -0.2]))


def checker(accepts):
    """R ↦ whether ``accepts`` takes R: as a rotation, or as the rotation of `abb_pose`."""
    def check(R):
        if accepts is accepts_pose:
            Y = abb_pose()
            Y[:3, :3] = R
            return accepts(robot("abb_irb120"), Y)
        return accepts(R)
    return check


@pytest.mark.parametrize("accepts", [accepts_pose, accepts_rotation], ids=["pose", "rotation"])
def test_rigid_tol_orthonormality_boundary(accepts):
    X = abb_pose()
    check = checker(accepts)

    inside = sheared(X[:3, :3], INSIDE * RIGID_TOL / 2)
    outside = sheared(X[:3, :3], OUTSIDE * RIGID_TOL / 2)
    ortho_in, det_in = rigidity(inside)
    ortho_out, _ = rigidity(outside)
    assert 0.45 * RIGID_TOL < ortho_in < 0.55 * RIGID_TOL and det_in < 1e-3 * RIGID_TOL
    assert ortho_out > 9 * RIGID_TOL
    assert check(inside)
    assert not check(outside)


@pytest.mark.parametrize("accepts", [accepts_pose, accepts_rotation], ids=["pose", "rotation"])
def test_rigid_tol_determinant_boundary(accepts):
    """A uniform scale: |det − 1| = 1.5× the orthonormality error, so at ε = 0.45·RIGID_TOL
    the orthonormality test passes (0.9·RIGID_TOL) and only |det − 1| ≤ RIGID_TOL refuses."""
    X = abb_pose()
    check = checker(accepts)

    inside, det_only = scaled(X[:3, :3], 0.15 * RIGID_TOL), scaled(X[:3, :3], 0.45 * RIGID_TOL)
    assert max(rigidity(inside)) < 0.5 * RIGID_TOL
    ortho, det = rigidity(det_only)
    assert ortho < RIGID_TOL < det
    assert check(inside)
    assert not check(det_only)


def test_rigid_tol_last_row_must_be_exact():
    r = robot("abb_irb120")
    X = abb_pose()
    assert accepts_pose(r, X)
    for index, value in (((3, 0), 1e-300), ((3, 3), 1.0 + 2.0**-52)):
        Y = X.copy()
        Y[index] = value
        with pytest.raises(InputError, match=r"last row"):
            r.ik(Y)


# ---------------------------------------------------------------------- LIMIT_TOL
@pytest.mark.parametrize("name", NAMES)
def test_limit_tol_per_joint_boundary(name):
    r = robot(name)
    limits = r.limits
    for j in range(6):
        for bound, sign in ((limits.upper[j], 1.0), (limits.lower[j], -1.0)):
            q_in, q_out = np.zeros(6), np.zeros(6)
            q_in[j] = bound + sign * INSIDE * LIMIT_TOL
            q_out[j] = bound + sign * OUTSIDE * LIMIT_TOL
            assert sign * (q_in[j] - bound) > 0.4 * LIMIT_TOL  # really beyond, by 0.5·tol
            assert r.within_limits(q_in) and not limits.violations(q_in).any(), (j, sign)
            assert not r.within_limits(q_out), (j, sign)
            assert np.flatnonzero(limits.violations(q_out)).tolist() == [j]
            t = np.array([0.0, 1.0])
            assert check_limits(r, t, np.stack([q_in, q_in]), limits=limits).ok
            report = check_limits(r, t, np.stack([q_out, q_out]), limits=limits)
            assert [(v.kind, v.joint) for v in report.violations] == [("position", j + 1)]  # J1…J6


def test_limit_tol_coupled_boundary():
    """FANUC's controller J3 (q3 − q2) with q2 and q3 each well within their own limits."""
    r = robot("fanuc_lrmate200ic")
    limits = Limits.of(r)
    (c,) = limits.coupled
    assert c.adjust == 2 and c.coefficients.tolist() == [0, -1, 1, 0, 0, 0]
    for q2, bound, sign in ((-1.0, c.upper, 1.0), (2.0, c.lower, -1.0)):
        def at(k, q2=q2, bound=bound, sign=sign):
            q = np.zeros(6)
            q[1], q[2] = q2, bound + q2 + sign * k * LIMIT_TOL
            return q

        q_in, q_out = at(INSIDE), at(OUTSIDE)
        assert sign * (q_in[2] - q_in[1] - bound) > 0.4 * LIMIT_TOL
        assert np.all((q_out >= limits.lower) & (q_out <= limits.upper))  # own limits hold
        assert r.within_limits(q_in) and not limits.violations(q_in).any()
        assert not r.within_limits(q_out)
        assert np.flatnonzero(limits.violations(q_out)).tolist() == [2]
        t = np.array([0.0, 1.0])
        assert check_limits(r, t, np.stack([q_in, q_in]), limits=limits).ok
        report = check_limits(r, t, np.stack([q_out, q_out]), limits=limits)
        assert [v.joint for v in report.violations] == [3]  # J3, 1-based


# ---------------------------------------------------------------------- REACH_TOL
def stretched(r):
    """A joint vector with the arm fully stretched (θ3 + β = 0: J2, J3 and the wrist
    centre collinear), and the elbow cosine of a pose, measured from the DH frames: the
    distances J2–J3 (a2), J3–wrist centre (ρ) and J2–wrist centre (D),
    cos = (D² − a2² − ρ²)/(2 a2 ρ)."""
    dh = r.dh
    beta = np.arctan2(-np.sin(dh.alpha[2]) * dh.d[3], dh.a[2])
    q = np.array([0.3, 0.4, -beta - dh.theta_offset[2], 0.5, 0.8, -0.2])
    frames = dh.frames(q[None])[0]
    j2, j3, wrist = frames[1, :3, 3], frames[2, :3, 3], frames[4, :3, 3]
    a2, rho = np.linalg.norm(j3 - j2), np.linalg.norm(wrist - j3)

    def cosine(w):
        D = np.linalg.norm(w - j2)
        return (D * D - a2 * a2 - rho * rho) / (2 * a2 * rho)

    return q, j2, wrist, cosine, (a2 + rho) / (a2 * rho)


@pytest.mark.parametrize("name", NAMES)
def test_reach_tol_stretched_arm_boundary(name):
    r = robot(name)
    q, j2, wrist, cosine, slope = stretched(r)
    assert abs(cosine(wrist) - 1.0) < 1e-14  # fully stretched
    u = (wrist - j2) / np.linalg.norm(wrist - j2)
    X0 = r.fk(q)
    solutions = {}
    for k in (INSIDE, OUTSIDE):
        delta = k * REACH_TOL / slope  # d cos/dD = D/(a2 ρ) at D = a2 + ρ
        X = X0.copy()
        X[:3, 3] += delta * u  # the wrist centre moves by δ away from J2
        excess = cosine(wrist + delta * u) - 1.0
        assert (k - 0.1) * REACH_TOL < excess < (k + 0.1) * REACH_TOL
        solutions[k] = X, r.ik(X)
    X, sol = solutions[INSIDE]
    assert (~np.isnan(sol[:, 0])).sum() >= 4  # the front shoulder's four branches
    assert_round_trip(r, sol, X)
    d = angle_diff(sol, q).max(axis=1)
    assert np.nanmin(d) < 1e-6  # the stretched joint vector itself
    X, sol = solutions[OUTSIDE]
    assert np.isnan(sol).all()
    assert (r.reachability(X).status == robots.model.robot.UNREACHABLE).all()


# -------------------------------------------------------------- WRIST_SINGULAR_TOL
@pytest.mark.parametrize("name", NAMES)
def test_wrist_singular_tol_boundary(name):
    r = robot(name)
    q4, q6, q4_ref = 0.7, -1.1, -2.0
    ref = np.array([0, 0, 0, q4_ref, 0, 0])
    for q5 in (0.0, INSIDE * WRIST_SINGULAR_TOL, -INSIDE * WRIST_SINGULAR_TOL,
               OUTSIDE * WRIST_SINGULAR_TOL):
        q = np.array([0.4, 0.3, -0.2, q4, q5, q6])
        X = r.fk(q)
        sol = r.ik(X, q_ref=ref)
        assert_round_trip(r, sol, X)
        b = int(np.nanargmin(angle_diff(sol[:, :3], q[:3]).max(axis=1)))
        # sin q5 of the solution is the pose's, to the ~5e-14 of FK's rounding
        assert np.abs(np.sin(sol[b, 4])) == pytest.approx(abs(q5),
                                                          abs=0.2 * WRIST_SINGULAR_TOL)
        if abs(q5) < WRIST_SINGULAR_TOL:
            # q4 is the reference's on both wrist branches; q6 absorbs the rest.
            assert sol[b, 3] == pytest.approx(q4_ref, abs=1e-12), q5
            assert sol[b ^ 1, 3] == pytest.approx(q4_ref, abs=1e-12), q5
            assert angle_diff(sol[b, 3] + sol[b, 5], q4 + q6) < 1e-9
        else:
            # q4 is the pose's own (atan2 of ~1e-11 entries: good to ~1e-5 rad).
            assert angle_diff(sol[b, 3], q4) < 1e-3, q5
            assert angle_diff(sol[b, 5], q6) < 1e-3, q5


# ----------------------------------------------------------- SHOULDER_SINGULAR_TOL
def test_shoulder_singular_tol_boundary():
    """ABB (a1 = 0): the wrist centre moved to distance 0.5·tol / 10·tol from the J1 axis
    in the direction ψ = 1.3 rad, reference q1 = 0.25 rad."""
    r = robot("abb_irb120")
    q = np.zeros(6)
    q[2] = -(np.pi / 2 - np.arctan2(r.dh.a[2], r.dh.d[3]))  # wrist centre above the base
    X0 = r.fk(q)
    wrist = r.dh.frames(q[None])[0, 4, :3, 3]
    assert np.hypot(wrist[0], wrist[1]) < 1e-15
    psi, q1_ref = 1.3, 0.25
    direction = np.array([np.cos(psi), np.sin(psi), 0.0])
    for k in (INSIDE, OUTSIDE):
        target = k * SHOULDER_SINGULAR_TOL * direction
        X = X0.copy()
        X[:3, 3] += target - np.array([wrist[0], wrist[1], 0.0])
        moved = wrist + X[:3, 3] - X0[:3, 3]
        assert np.hypot(moved[0], moved[1]) == pytest.approx(k * SHOULDER_SINGULAR_TOL,
                                                             rel=1e-3)
        sol = r.ik(X, q_ref=[q1_ref, 0, 0, 0, 0, 0])
        assert_round_trip(r, sol, X)
        q1 = sol[~np.isnan(sol[:, 0]), 0]
        to_ref = np.minimum(angle_diff(q1, q1_ref), angle_diff(q1, q1_ref + np.pi))
        to_wrist = np.minimum(angle_diff(q1, psi), angle_diff(q1, psi + np.pi))
        if k < 1:
            assert to_ref.max() < 1e-12  # the reference's q1 (front and back)
        else:
            assert to_wrist.max() < 1e-3 and to_ref.min() > 0.5  # the wrist centre's
