"""SO(3) and pose helpers (vectorized numpy): skew matrices, exp/log, the right Jacobian,
quaternions (w, x, y, z), roll-pitch-yaw rotations and poses, and the cross product of
vectors stored along the first axis.

Roll-pitch-yaw (`rotation_rpy`, `pose`) is Drake's `RollPitchYaw` convention,
R = Rz(yaw) Ry(pitch) Rx(roll) (extrinsic x, then y, then z), computed by Drake (pydrake is
imported on the first call, not with this module).
"""

from __future__ import annotations

import numpy as np

#: Below this rotation angle (rad) exp/log use their Taylor series.
_SMALL_ANGLE = 1e-4

#: Below this angle (rad) the right-Jacobian coefficients use their series (through θ⁴:
#: truncation ≈ θ⁶/6e4 ≲ 1e-17; the closed forms lose ≈ 1e-16/θ⁴ to cancellation above).
_JR_SERIES = 1e-2


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product over the first axis (vectors stored as (3, ...))."""
    first = a[1] * b[2] - a[2] * b[1]
    out = np.empty((3,) + first.shape, dtype=first.dtype)
    out[0] = first
    np.subtract(a[2] * b[0], a[0] * b[2], out=out[1])
    np.subtract(a[0] * b[1], a[1] * b[0], out=out[2])
    return out


def rotation_rpy(rpy, *, degrees: bool = False) -> np.ndarray:
    """The rotation matrix (3, 3) of (roll, pitch, yaw), rad (deg with ``degrees=True``):
    R = Rz(yaw) Ry(pitch) Rx(roll), Drake's `RollPitchYaw`."""
    from pydrake.math import RollPitchYaw

    r, p, y = np.radians(np.asarray(rpy, dtype=float)) if degrees else \
        np.asarray(rpy, dtype=float)
    return np.array(RollPitchYaw(r, p, y).ToRotationMatrix().matrix())


def pose(xyz, rpy, *, degrees: bool = False) -> np.ndarray:
    """The 4×4 pose (read-only) of a frame at ``xyz`` (3,) m, rotated by ``rpy`` (see
    `rotation_rpy`)."""
    X = np.eye(4)
    X[:3, :3] = rotation_rpy(rpy, degrees=degrees)
    X[:3, 3] = xyz
    X.setflags(write=False)
    return X


def skew(v: np.ndarray) -> np.ndarray:
    """[v]×, (..., 3, 3), for vectors (..., 3)."""
    v = np.asarray(v, dtype=float)
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def exp_so3(r: np.ndarray) -> np.ndarray:
    """Rotation matrices exp([r]×) (Rodrigues), (..., 3, 3), for rotation vectors (..., 3)
    (axis times angle, rad)."""
    r = np.asarray(r, dtype=float)
    th2 = np.einsum("...i,...i->...", r, r)
    th = np.sqrt(th2)
    small = th < _SMALL_ANGLE
    safe = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th2 / 6.0 + th2**2 / 120.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - th2 / 24.0 + th2**2 / 720.0, (1.0 - np.cos(safe)) / safe**2)
    K = skew(r)
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def log_so3(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3), angle in [0, π], of rotation matrices (..., 3, 3).

    Robust over the whole range: near π the axis comes from the symmetric part of R.
    """
    R = np.asarray(R, dtype=float)
    w = 0.5 * np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                        R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    s = np.linalg.norm(w, axis=-1)
    c = 0.5 * (np.trace(R, axis1=-2, axis2=-1) - 1.0)
    th = np.arctan2(s, c)
    out = np.empty(R.shape[:-2] + (3,))
    # Near 0 and in general: r = θ/sin θ · w (w = sin θ · u).
    near0 = (s < 1e-6) & (c > 0)
    nearpi = (s < 1e-3) & (c <= 0)
    factor = np.where(near0, 1.0 + th**2 / 6.0, th / np.where(near0 | nearpi, 1.0, s))
    out[...] = factor[..., None] * w
    # Near π, w loses the axis; sym(R) − cos θ·I = (1 − cos θ) u uᵀ exactly gives it.
    if np.any(nearpi):
        Rp = R[nearpi]
        cp = c[nearpi]
        B = 0.5 * (Rp + np.swapaxes(Rp, -1, -2)) - cp[:, None, None] * np.eye(3)
        col = np.argmax(np.einsum("nii->ni", B), axis=-1)
        u = B[np.arange(B.shape[0]), :, col]
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        # Orient u along the (small) skew part, so θ slightly below π keeps its sign.
        sign = np.where(np.einsum("ni,ni->n", u, w[nearpi]) < 0, -1.0, 1.0)
        out[nearpi] = (sign * th[nearpi])[:, None] * u
    return out


def right_jacobian_apply(r: np.ndarray, v: np.ndarray) -> np.ndarray:
    """J_r(r) v for rotation vectors r and vectors v, (..., 3): the body angular velocity
    of R_0 exp(r(t)) is J_r(r) ṙ."""
    th2 = np.einsum("...i,...i->...", r, r)
    a, b, _, _ = _jr_coefficients(th2)
    rv = np.cross(r, v)
    return v - a[..., None] * rv + b[..., None] * np.cross(r, rv)


def _jr_coefficients(th2: np.ndarray):
    """a = (1 − cos θ)/θ², b = (θ − sin θ)/θ³ and their derivatives divided by θ:
    a'/θ, b'/θ (series below `_SMALL_ANGLE`)."""
    th = np.sqrt(th2)
    small = th < _JR_SERIES
    t = np.where(small, 1.0, th)
    ct, st = np.cos(t), np.sin(t)
    t4 = th2**2
    a = np.where(small, 0.5 - th2 / 24.0 + t4 / 720.0, (1.0 - ct) / t**2)
    b = np.where(small, 1.0 / 6.0 - th2 / 120.0 + t4 / 5040.0, (t - st) / t**3)
    da = np.where(small, -1.0 / 12.0 + th2 / 180.0 - t4 / 6720.0,
                  (st / t**2 - 2.0 * (1.0 - ct) / t**3) / t)
    db = np.where(small, -1.0 / 60.0 + th2 / 1260.0 - t4 / 60480.0,
                  ((1.0 - ct) / t**3 - 3.0 * (t - st) / t**4) / t)
    return a, b, da, db


def body_rates(r: np.ndarray, rd: np.ndarray, rdd: np.ndarray):
    """Body angular velocity J_r ṙ and its derivative J_r r̈ + J̇_r ṙ for r(t), (..., 3)
    each (rotation vectors r, ṙ, r̈ of R_0 exp(r(t)))."""
    th2 = np.einsum("...i,...i->...", r, r)
    a, b, da, db = _jr_coefficients(th2)
    rrd = np.einsum("...i,...i->...", r, rd)  # θ θ̇
    r_x_rd = np.cross(r, rd)
    r_x_r_x_rd = np.cross(r, r_x_rd)
    w = rd - a[..., None] * r_x_rd + b[..., None] * r_x_r_x_rd
    r_x_rdd = np.cross(r, rdd)
    Jr_rdd = rdd - a[..., None] * r_x_rdd + b[..., None] * np.cross(r, r_x_rdd)
    # J̇_r ṙ = −ȧ (r×ṙ) + ḃ r×(r×ṙ) + b ṙ×(r×ṙ), with ȧ = (a'/θ)(θθ̇).
    Jrd_rd = (-(da * rrd)[..., None] * r_x_rd + (db * rrd)[..., None] * r_x_r_x_rd
              + b[..., None] * np.cross(rd, r_x_rd))
    return w, Jr_rdd + Jrd_rd


def matrix_to_quaternion(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) of rotation matrices (..., 3, 3), w ≥ 0 (Shepperd's
    method: the largest of 1 + trace and 1 + 2R_ii − trace is used as the pivot)."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R, axis1=-2, axis2=-1)
    d = np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], axis=-1)
    k = np.argmax(d, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    s = np.sqrt(np.maximum(1.0 + tr, 0.0)) * 2.0
    s = np.where(s > 0, s, 1.0)
    q[..., 0] = 0.25 * s
    q[..., 1] = (R[..., 2, 1] - R[..., 1, 2]) / s
    q[..., 2] = (R[..., 0, 2] - R[..., 2, 0]) / s
    q[..., 3] = (R[..., 1, 0] - R[..., 0, 1]) / s
    for i in (1, 2, 3):
        sel = k == i
        if not np.any(sel):
            continue
        j, l = i % 3 + 1, (i + 1) % 3 + 1  # the two other axes, cyclic
        Rs = R[sel]
        ii, jj, ll = i - 1, j - 1, l - 1
        si = np.sqrt(np.maximum(1.0 + 2.0 * Rs[:, ii, ii] - tr[sel], 0.0)) * 2.0
        qs = np.empty((Rs.shape[0], 4))
        qs[:, 0] = (Rs[:, ll, jj] - Rs[:, jj, ll]) / si
        qs[:, i] = 0.25 * si
        qs[:, j] = (Rs[:, jj, ii] + Rs[:, ii, jj]) / si
        qs[:, l] = (Rs[:, ll, ii] + Rs[:, ii, ll]) / si
        q[sel] = qs
    q *= np.where(q[..., :1] < 0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quaternion_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (w, x, y, z) (..., 4)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = 1 - 2 * (y * y + z * z)
    R[..., 0, 1] = 2 * (x * y - w * z)
    R[..., 0, 2] = 2 * (x * z + w * y)
    R[..., 1, 0] = 2 * (x * y + w * z)
    R[..., 1, 1] = 1 - 2 * (x * x + z * z)
    R[..., 1, 2] = 2 * (y * z - w * x)
    R[..., 2, 0] = 2 * (x * z - w * y)
    R[..., 2, 1] = 2 * (y * z + w * x)
    R[..., 2, 2] = 1 - 2 * (x * x + y * y)
    return R


def continuous_quaternions(q: np.ndarray) -> np.ndarray:
    """Quaternions (N, 4) with signs flipped so consecutive ones have q_i · q_{i−1} ≥ 0."""
    q = np.array(q, dtype=float)
    if q.shape[0] < 2:
        return q
    flips = np.einsum("ni,ni->n", q[1:], q[:-1]) < 0
    sign = np.r_[1.0, np.where(np.cumsum(flips) % 2 == 1, -1.0, 1.0)]
    return q * sign[:, None]


__all__ = [
    "body_rates",
    "continuous_quaternions",
    "cross",
    "exp_so3",
    "log_so3",
    "matrix_to_quaternion",
    "pose",
    "quaternion_to_matrix",
    "right_jacobian_apply",
    "rotation_rpy",
    "skew",
]
