"""Denavit–Hartenberg tables (standard convention) and their forward kinematics.

A row i gives the transform from DH frame i−1 to DH frame i,

    X_{i−1,i} = Rz(q_i + theta_offset_i) · Tz(d_i) · Tx(a_i) · Rx(alpha_i),

with q_i the joint value in the model's convention (rad), d and a in metres, alpha in rad.
Frame 0 is the robot's base frame B and frame 6 its flange frame F (``tool0``).
Pure numpy; no pydrake.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InputError


@dataclass(frozen=True, eq=False, kw_only=True)
class DHTable:
    """A standard DH table of a serial arm with revolute joints.

    Attributes:
        joints: joint names, one per row.
        theta_offset: θ_i − q_i, shape (n,), rad.
        d: offsets along z_{i−1}, shape (n,), m.
        a: lengths along x_i, shape (n,), m.
        alpha: twists about x_i, shape (n,), rad.
    """

    joints: tuple[str, ...]
    theta_offset: np.ndarray
    d: np.ndarray
    a: np.ndarray
    alpha: np.ndarray

    def __post_init__(self):
        n = len(self.joints)
        for field_name in ("theta_offset", "d", "a", "alpha"):
            arr = np.array(getattr(self, field_name), dtype=float)
            if arr.shape != (n,) or not np.isfinite(arr).all():
                raise InputError(f"must be {n} finite numbers", name=f"dh.{field_name}",
                                 value=arr)
            arr.setflags(write=False)
            object.__setattr__(self, field_name, arr)
        object.__setattr__(self, "joints", tuple(self.joints))

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joints)

    def transforms(self, q: np.ndarray) -> np.ndarray:
        """The row transforms X_{i−1,i} for joint values q of shape (N, n): (N, n, 4, 4)."""
        theta = np.asarray(q, dtype=float) + self.theta_offset
        ct, st = np.cos(theta), np.sin(theta)
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        T = np.zeros(theta.shape + (4, 4))
        T[..., 0, 0] = ct
        T[..., 0, 1] = -st * ca
        T[..., 0, 2] = st * sa
        T[..., 0, 3] = self.a * ct
        T[..., 1, 0] = st
        T[..., 1, 1] = ct * ca
        T[..., 1, 2] = -ct * sa
        T[..., 1, 3] = self.a * st
        T[..., 2, 1] = sa
        T[..., 2, 2] = ca
        T[..., 2, 3] = self.d
        T[..., 3, 3] = 1.0
        return T

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Pose X_B6 of DH frame n in frame 0 for q of shape (N, n): (N, 4, 4)."""
        T = self.transforms(q)
        X = T[:, 0]
        for i in range(1, self.n):
            X = X @ T[:, i]
        return X

    def frames(self, q: np.ndarray) -> np.ndarray:
        """Poses of DH frames 0..n in frame 0 for q of shape (N, n): (N, n+1, 4, 4)."""
        T = self.transforms(q)
        out = np.empty((T.shape[0], self.n + 1, 4, 4))
        out[:, 0] = np.eye(4)
        for i in range(self.n):
            out[:, i + 1] = out[:, i] @ T[:, i]
        return out
