"""Closed-form kinematics of a DH arm, vectorized over samples: pose, Jacobian, J̇q̇.

`Robot.jacobian` and `Robot.bias_acceleration` ask Drake's plant one sample at a time
(≈ 7 µs per sample from Python); a 60 s path at 1 kHz is 60,001 samples. For revolute DH
chains both have exact closed forms in the DH frames (Spong et al. 2006; Annexe B, Alg. 1),
which numpy evaluates for all samples at once. The tests check them against Drake's
`CalcJacobianSpatialVelocity` and `CalcBiasSpatialAcceleration` and against finite
differences.

Conventions (the same as `planner.robots.model.robot.Robot`): B the base frame (DH frame 0),
T the TCP, fixed in the flange frame F (DH frame 6) by X_FT. Rows of the Jacobian are
[ω_BT; v_BT] — angular velocity of T (rad/s) on top, then the velocity of the TCP point
(m/s), both expressed in B — and columns are joints, so V_BT = J q̇. J̇q̇ has the same
layout: the spatial acceleration of T at q̈ = 0, [α; a] (rad/s², m/s²).

Joint i turns about z_{i−1}, the z axis of DH frame i−1, through its origin o_{i−1}:

    J[:, i] = [z_{i−1}; z_{i−1} × (p_T − o_{i−1})].

Differentiating in time with ż_{i−1} = ω_{i−1} × z_{i−1} (ω_{i−1}: angular velocity of the
link carrying axis i, Σ_{k<i} z_{k−1} q̇_k) and ȯ_{i−1} = Σ_{k<i} q̇_k z_{k−1} × (o_{i−1} − o_{k−1})
gives J̇q̇ = Σ_i q̇_i [ż_{i−1}; ż_{i−1} × (p_T − o_{i−1}) + z_{i−1} × (ṗ_T − ȯ_{i−1})].

Pure numpy; no pydrake.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.errors import InputError
from planner.robots import validate
from planner.robots.kinematics.dh import DHTable
from planner.robots.kinematics.so3 import cross

#: Samples per vectorized pass (arrays that stay in cache).
_CHUNK = 8192


def dh_frames(dh: DHTable, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (7, 3, 3, N) and origins (7, 3, N) of the DH frames 0…6 in B at the joints
    q (N, 6), rad (standard DH; samples on the last axis)."""
    theta = np.ascontiguousarray(q.T) + np.asarray(dh.theta_offset)[:, None]
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(dh.alpha), np.sin(dh.alpha)
    N = q.shape[0]
    R = np.empty((7, 3, 3, N))
    p = np.empty((7, 3, N))
    R[0] = np.eye(3)[:, :, None]
    p[0] = 0.0
    for i in range(6):
        x, y, zc = R[i, :, 0], R[i, :, 1], R[i, :, 2]
        c, s = ct[i], st[i]
        u = x * c + y * s  # new x axis
        w = y * c - x * s  # x axis turned by +90° about z, before the twist
        R[i + 1, :, 0] = u
        R[i + 1, :, 1] = w * ca[i] + zc * sa[i]
        R[i + 1, :, 2] = zc * ca[i] - w * sa[i]
        p[i + 1] = p[i] + dh.a[i] * u + dh.d[i] * zc
    return R, p


def gram_condition(Jc: np.ndarray) -> np.ndarray:
    """ω_cond = σ_max/σ_min of Jacobians Jc (6, 6, N) (samples last): the square root of
    the ratio of JᵀJ's extreme eigenvalues (`numpy.linalg.eigvalsh`); +inf where the
    smallest is not positive."""
    J = np.moveaxis(Jc, -1, 0)
    lam = np.linalg.eigvalsh(np.swapaxes(J, 1, 2) @ J)
    with np.errstate(divide="ignore", invalid="ignore"):
        c = np.sqrt(lam[:, -1] / lam[:, 0])
    return np.where(lam[:, 0] > 0, c, np.inf)


@dataclass(frozen=True, eq=False)
class Kinematics:
    """Vectorized closed-form kinematics of a 6-joint DH arm with a TCP.

    Build it with `Kinematics.of(robot)`. All methods take joint vectors q of shape (6,) or
    (N, 6), rad, and return arrays with the same leading shape.

    Attributes:
        dh: the DH table (standard convention, see `planner.robots.kinematics.dh`).
        X_FT: pose of the TCP in the flange frame, (4, 4), m.
    """

    dh: DHTable
    X_FT: np.ndarray

    @classmethod
    def of(cls, robot) -> Kinematics:
        """The closed-form kinematics of a `Robot` (its DH table and TCP).

        Raises:
            InputError: the robot's model has no DH table (``planner:kinematics``).
        """
        if robot.dh is None:
            raise InputError("this model has no planner:kinematics DH table, which the "
                             "closed-form kinematics needs", name="model",
                             value=str(robot.model_path))
        return cls(robot.dh, np.array(robot.X_FT, dtype=float))

    @property
    def _spherical_wrist(self) -> bool:
        """Whether the last three joint axes meet at one point, the wrist centre (DH a4 =
        a5 = 0 and d5 = 0: frames 4 and 5 share their origin, on the axis of joint 4)."""
        dh = self.dh
        return dh.n == 6 and dh.a[3] == 0 and dh.a[4] == 0 and dh.d[4] == 0

    # Vectorized -------------------------------------------------------------------------
    def frames(self, q) -> np.ndarray:
        """DH frames 0…6 in B, (N, 7, 4, 4) (always with the leading N axis)."""
        arr, _ = validate.joints(q)
        R, p = self._chain(arr)
        N = arr.shape[0]
        out = np.zeros((N, 7, 4, 4))
        out[:, :, :3, :3] = np.moveaxis(R, -1, 0)
        out[:, :, :3, 3] = np.moveaxis(p, -1, 0)
        out[:, :, 3, 3] = 1.0
        return out

    def pose(self, q) -> np.ndarray:
        """X_BT, (4, 4) or (N, 4, 4), m. Equals `Robot.fk`."""
        arr, single = validate.joints(q)
        R, p = self._chain(arr)
        R_T, p_T = self._tcp(R[-1], p[-1])
        X = _poses(R_T, p_T)
        return X[0] if single else X

    def pose_and_jacobian(self, q) -> tuple[np.ndarray, np.ndarray]:
        """(X_BT, J): (N, 4, 4) m and (N, 6, 6) — or (4, 4), (6, 6) for a single q."""
        arr, single = validate.joints(q)
        R, p = self._chain(arr)
        R_T, p_T = self._tcp(R[-1], p[-1])
        J = _jacobian(R, p, p_T)
        X, J = _poses(R_T, p_T), np.ascontiguousarray(np.moveaxis(J, -1, 0))
        return (X[0], J[0]) if single else (X, J)

    def jacobian(self, q) -> np.ndarray:
        """Spatial velocity Jacobian of the TCP in B, rows [ω; v]: (6, 6) or (N, 6, 6).
        Equals `Robot.jacobian` (Drake) to rounding."""
        return self.pose_and_jacobian(q)[1]

    def bias_acceleration(self, q, qd) -> np.ndarray:
        """J̇q̇: the TCP's spatial acceleration in B at q̈ = 0, [α; a], (6,) or (N, 6)
        (rad/s², m/s²), for q (rad) and q̇ (rad/s). Equals `Robot.bias_acceleration`."""
        arr, single = validate.joints(q)
        out = self.jacobian_and_bias(arr, qd)[2]
        return out[0] if single else out

    def resolve_rates(self, q, V, A, *, max_condition: float = 1e7):
        """Joint velocities and accelerations of a TCP motion (Annexe B), for square J:

            q̇ = J⁻¹ V,    q̈ = J⁻¹ (A − J̇ q̇),

        with V = [ω; v] and A = [α; a] the TCP's spatial velocity and acceleration in B,
        (N, 6), and q (N, 6) the joints. One pass over the DH chain per block of samples.

        Returns ``(X_BT, condition, qd, qdd)``: (N, 4, 4) m, ω_cond of J (N,), (N, 6) rad/s
        and (N, 6) rad/s². ω_cond is computed from the extreme eigenvalues of JᵀJ (σ_i²,
        `gram_condition`): accurate to ~1e-10 relative up to ω_cond ≈ 1e3 and to ~1e-4 up
        to 1e6; beyond ≈ 1e7 it cannot be resolved (σ_min² is below the rounding of σ_max²:
        +inf where JᵀJ's smallest eigenvalue is not positive). Where it
        exceeds ``max_condition`` (J numerically singular) q̇ and q̈ are NaN: the caller
        decides. With a spherical wrist (a4 = a5 = d5 = 0: the last three axes meet at the
        wrist centre) J is block triangular at the wrist centre, and J⁻¹ is applied as two
        3×3 solves (`_WristSolve`); otherwise by LU.
        """
        arr, _ = validate.joints(q)
        V = np.asarray(V, dtype=float)
        A = np.asarray(A, dtype=float)
        N = arr.shape[0]
        for value, name in ((V, "V"), (A, "A")):
            if value.shape != (N, 6):
                raise InputError("must have one spatial vector [ω; v] per sample", name=name,
                                 value=value.shape, valid=f"shape ({N}, 6)")
        X = np.empty((N, 4, 4))
        cond = np.empty(N)
        qd = np.empty((N, 6))
        qdd = np.empty((N, 6))
        for a in range(0, N, _CHUNK):
            b = min(N, a + _CHUNK)
            R, p = self._chain(arr[a:b])
            R_T, p_T = self._tcp(R[-1], p[-1])
            Jc = _jacobian(R, p, p_T)
            X[a:b] = _poses(R_T, p_T)
            c = gram_condition(Jc)
            cond[a:b] = c
            ok = c <= max_condition
            if self._spherical_wrist:
                solve = _WristSolve(R, p, p_T)
                with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                    v = solve(V[a:b].T)
                    bias = _bias(R, p, p_T, Jc, v)
                    w = solve(A[a:b].T - bias)
                v, w = v.T, w.T
            else:
                J = np.ascontiguousarray(np.moveaxis(Jc, -1, 0))
                Js = np.where(ok[:, None, None], J, np.eye(6))
                v = np.linalg.solve(Js, V[a:b, :, None])[:, :, 0]
                bias = _bias(R, p, p_T, Jc, np.ascontiguousarray(v.T)).T
                w = np.linalg.solve(Js, (A[a:b] - bias)[:, :, None])[:, :, 0]
            qd[a:b], qdd[a:b] = v, w
            qd[a:b][~ok] = np.nan
            qdd[a:b][~ok] = np.nan
        return X, cond, qd, qdd

    def jacobian_and_bias(self, q, qd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(X_BT, J, J̇q̇) for q and q̇ of shape (N, 6) in one pass over the DH frames:
        (N, 4, 4) m, (N, 6, 6), (N, 6) rad/s² and m/s²."""
        arr, _ = validate.joints(q)
        vel, _ = validate.joints(qd, "qd")
        if vel.shape != arr.shape:
            raise InputError("must have the same shape as q", name="qd",
                             value=vel.shape, valid=f"shape {arr.shape}")
        R, p = self._chain(arr)
        R_T, p_T = self._tcp(R[-1], p[-1])
        J = _jacobian(R, p, p_T)
        bias = _bias(R, p, p_T, J, np.ascontiguousarray(vel.T))
        return (_poses(R_T, p_T), np.ascontiguousarray(np.moveaxis(J, -1, 0)),
                np.ascontiguousarray(bias.T))

    # One sample, fast -------------------------------------------------------------------
    def single(self) -> _SingleSample:
        """A callable (q (6,) rad) → (X_BT (4, 4), J (6, 6)) with the per-call overhead cut
        to the minimum, for sequential algorithms (RMR)."""
        return _SingleSample(self.dh, self.X_FT)

    # Internals (samples on the last axis: contiguous, fast elementwise numpy) -----------
    def _chain(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Rotations (7, 3, 3, N) and origins (7, 3, N) of DH frames 0…6 in B."""
        return dh_frames(self.dh, q)

    def _tcp(self, R6: np.ndarray, p6: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        R_FT, p_FT = self.X_FT[:3, :3], self.X_FT[:3, 3]
        R_T = np.einsum("imn,mj->ijn", R6, R_FT)
        p_T = p6 + np.einsum("imn,m->in", R6, p_FT)
        return R_T, p_T



def _poses(R: np.ndarray, p: np.ndarray) -> np.ndarray:
    N = R.shape[-1]
    X = np.zeros((N, 4, 4))
    X[:, :3, :3] = np.moveaxis(R, -1, 0)
    X[:, :3, 3] = p.T
    X[:, 3, 3] = 1.0
    return X


def _jacobian(R: np.ndarray, p: np.ndarray, p_T: np.ndarray) -> np.ndarray:
    """J as (6 rows, 6 joints, N)."""
    z = R[:6, :, 2]  # (joint, 3, N): joint i turns about z of frame i-1
    J = np.empty((6, 6, p_T.shape[-1]))
    for i in range(6):
        J[:3, i] = z[i]
        J[3:, i] = cross(z[i], p_T - p[i])
    return J


def _bias(R: np.ndarray, p: np.ndarray, p_T: np.ndarray, J: np.ndarray,
          qd: np.ndarray) -> np.ndarray:
    """J̇q̇ as (6, N) from frames in the chain layout and q̇ as (6, N)."""
    z = R[:6, :, 2]
    v_T = np.einsum("rjn,jn->rn", J[3:], qd)
    omega = np.zeros_like(p_T)  # angular velocity of the link carrying the current axis
    v_o = np.zeros_like(p_T)  # velocity of the current axis origin
    ang = np.zeros_like(p_T)
    lin = np.zeros_like(p_T)
    for i in range(6):
        if i:
            v_o = v_o + cross(omega, p[i] - p[i - 1])
        zdot = cross(omega, z[i])
        ang += qd[i] * zdot
        lin += qd[i] * (cross(zdot, p_T - p[i]) + cross(z[i], v_T - v_o))
        omega = omega + qd[i] * z[i]
    return np.concatenate([ang, lin])


class _WristSolve:
    """x = J⁻¹ b for the TCP Jacobians of an arm with a spherical wrist, from its DH frames
    in the chain layout (samples last): b = [ω; v] and x of shape (6, N).

    At the wrist centre W (the origin of frames 4 and 5) the wrist joints move no point, so
    with ℓ_i = z_{i−1} × (W − o_{i−1}) and r = p_T − W:

        ω = Σ_i z_{i−1} x_i,      v = Σ_{i≤3} ℓ_i x_i + ω × r,

    which is solved as L x_arm = v − ω × r (L = [ℓ1 ℓ2 ℓ3]), then
    Z_w x_wrist = ω − Σ_{i≤3} z_{i−1} x_i (Z_w = [z3 z4 z5]); each 3×3 system by its
    cofactors (the rows of M⁻¹ det M are the cross products of M's columns). The result
    equals LU's to rounding times the condition number. Where L or Z_w is singular the
    result is not finite."""

    def __init__(self, R: np.ndarray, p: np.ndarray, p_T: np.ndarray):
        z = R[:6, :, 2]
        W = p[4]
        ell = [cross(z[i], W - p[i]) for i in range(3)]
        self._z = z
        self._r = p_T - W
        self._arm = _cofactors(ell)
        self._wrist = _cofactors([z[3], z[4], z[5]])

    def __call__(self, b: np.ndarray) -> np.ndarray:
        omega, v = b[:3], b[3:]
        x = np.empty((6, b.shape[1]))
        rows, det = self._arm
        c = v - cross(omega, self._r)
        for i in range(3):
            x[i] = (rows[i] * c).sum(axis=0) / det
        z = self._z
        rest = omega - z[0] * x[0] - z[1] * x[1] - z[2] * x[2]
        rows, det = self._wrist
        for i in range(3):
            x[3 + i] = (rows[i] * rest).sum(axis=0) / det
        return x


def _cofactors(cols: list) -> tuple[list, np.ndarray]:
    """Rows of adj(M) and det M for 3×3 matrices M = [c0 c1 c2] given by columns (3, N)."""
    rows = [cross(cols[1], cols[2]), cross(cols[2], cols[0]), cross(cols[0], cols[1])]
    return rows, (cols[0] * rows[0]).sum(axis=0)


class _SingleSample:
    """(q) → (X_BT, J) for one joint vector, in plain Python floats: numpy's per-call
    overhead (≈ 1 µs) dominates 3-vectors, and this runs once per RMR iteration."""

    def __init__(self, dh: DHTable, X_FT: np.ndarray):
        self._rows = [(float(o), float(np.cos(al)), float(np.sin(al)), float(a), float(d))
                      for o, al, a, d in zip(dh.theta_offset, dh.alpha, dh.a, dh.d,
                                             strict=True)]
        self._R_FT = [[float(v) for v in row] for row in X_FT[:3, :3]]
        self._p_FT = [float(v) for v in X_FT[:3, 3]]

    def __call__(self, q) -> tuple[np.ndarray, np.ndarray]:
        cos, sin = math.cos, math.sin
        x0, x1, x2 = 1.0, 0.0, 0.0
        y0, y1, y2 = 0.0, 1.0, 0.0
        z0, z1, z2 = 0.0, 0.0, 1.0
        p0 = p1 = p2 = 0.0
        axes = []
        for qi, (off, ca, sa, a, d) in zip(q, self._rows, strict=True):
            axes.append((z0, z1, z2, p0, p1, p2))
            th = qi + off
            c, s = cos(th), sin(th)
            u0, u1, u2 = x0 * c + y0 * s, x1 * c + y1 * s, x2 * c + y2 * s
            w0, w1, w2 = y0 * c - x0 * s, y1 * c - x1 * s, y2 * c - x2 * s
            p0, p1, p2 = p0 + a * u0 + d * z0, p1 + a * u1 + d * z1, p2 + a * u2 + d * z2
            x0, x1, x2 = u0, u1, u2
            y0, y1, y2 = w0 * ca + z0 * sa, w1 * ca + z1 * sa, w2 * ca + z2 * sa
            z0, z1, z2 = z0 * ca - w0 * sa, z1 * ca - w1 * sa, z2 * ca - w2 * sa
        R6 = ((x0, y0, z0), (x1, y1, z1), (x2, y2, z2))
        f = self._p_FT
        t0 = p0 + x0 * f[0] + y0 * f[1] + z0 * f[2]
        t1 = p1 + x1 * f[0] + y1 * f[1] + z1 * f[2]
        t2 = p2 + x2 * f[0] + y2 * f[1] + z2 * f[2]
        G = self._R_FT
        X = np.empty((4, 4))
        X[:3, :3] = [[r[0] * G[0][j] + r[1] * G[1][j] + r[2] * G[2][j] for j in range(3)]
                     for r in R6]
        X[:3, 3] = (t0, t1, t2)
        X[3] = (0.0, 0.0, 0.0, 1.0)
        cols = []
        for a0, a1, a2, o0, o1, o2 in axes:
            r0, r1, r2 = t0 - o0, t1 - o1, t2 - o2
            cols.append((a0, a1, a2, a1 * r2 - a2 * r1, a2 * r0 - a0 * r2, a0 * r1 - a1 * r0))
        J = np.array(cols).T
        return X, J
