"""Paths and helpers shared by the robots tests (imported by module name: pytest puts this
folder on sys.path, the tests folders having no __init__.py)."""

import functools

import numpy as np

from planner import robots
from planner.robots.mapping.choice import choose_online


@functools.cache
def robot(name):
    return robots.load(name)


@functools.cache
def near_singular_line():
    """FANUC: a 10 cm straight line (minimum-jerk timing, 1 s, 1 kHz) at constant
    orientation whose analytic solution passes about 1 mrad from the wrist singularity
    q5 = 0. Returns (t, X_BT, analytic joints)."""
    r = robot("fanuc_lrmate200ic")
    q_mid = np.array([0.1, 0.2, -0.1, 0.5, 0.002, 0.3])
    X_mid = r.fk(q_mid)
    t = np.linspace(0, 1, 1001)
    s = 10 * t**3 - 15 * t**4 + 6 * t**5
    d = np.array([0.0, 1.0, 0.3]) / np.linalg.norm([0.0, 1.0, 0.3])
    X = np.repeat(X_mid[None], t.size, axis=0)
    X[:, :3, 3] = X_mid[:3, 3] + np.outer((s - 0.5) * 0.10, d)
    analytic = choose_online(r, t, X, q_start=q_mid).q_free
    return t, X, analytic


def wrist_path(q5_min, n=2001, duration=4.0):
    """Joint path whose q5 comes down to q5_min > 0 (the wrist nearly straight) at t = 2 s
    and goes back up: the poses pass near the wrist singularity without crossing it."""
    t = np.linspace(0, duration, n)
    q = np.stack([0.5 * np.sin(0.5 * t), 0.3 + 0.2 * np.sin(0.3 * t), 0.2 * np.cos(0.25 * t),
                  0.3 + 0.1 * t, q5_min + 0.15 * (t - 2.0) ** 2, 0.5 * t], axis=1)
    return t, q


def rotation_angle(R1, R2):
    """The angle (rad) of R1ᵀ R2, for stacks of rotations (..., 3, 3)."""
    A = np.swapaxes(R1, -1, -2) @ R2
    s = 0.5 * np.linalg.norm(np.stack([A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0],
                                       A[..., 1, 0] - A[..., 0, 1]], -1), axis=-1)
    c = 0.5 * (np.trace(A, axis1=-2, axis2=-1) - 1)
    return np.arctan2(s, c)
