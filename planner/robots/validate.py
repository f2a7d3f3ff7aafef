"""Validation of `planner.robots` inputs: errors that name the argument, index and value."""

from __future__ import annotations

import numpy as np

from planner._checks import finite, increasing
from planner._checks import float_array as as_float_array
from planner.errors import InputError
from planner.tolerances import RIGID_TOL


def joints(q, name: str = "q", *, n: int = 6) -> tuple[np.ndarray, bool]:
    """Joint vectors as an (N, n) array, and whether the input was a single vector."""
    arr = as_float_array(q, name)
    shape = arr.shape
    single = arr.ndim == 1
    if single:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != n:
        raise InputError(f"must have shape ({n},) or (N, {n}) (rad)", name=name,
                         value=shape, valid=f"last axis of length {n}")
    finite(arr, name)
    return arr, single


def joint_path(times, q) -> tuple[np.ndarray, np.ndarray]:
    """A sampled joint path: ``times`` (N,) s, non-empty, finite and strictly increasing,
    and ``q`` (N, 6) rad, one row per time. Returns both as float arrays."""
    t = as_float_array(times, "times")
    if t.ndim != 1 or t.size == 0:
        raise InputError("must be a non-empty 1-D array (s)", name="times", value=t.shape)
    finite(t, "times")
    increasing(t, "times")
    arr, _ = joints(q)
    if arr.shape[0] != t.size:
        raise InputError("must have one row per time", name="q", value=arr.shape,
                         valid=f"shape ({t.size}, 6)")
    return t, arr


def joint_vector(q, name: str = "q", *, n: int = 6) -> np.ndarray:
    """One joint vector, shape (n,), rad (an (N, n) stack is an error)."""
    arr, single = joints(q, name, n=n)
    if not single:
        raise InputError("must be one joint vector", name=name, value=arr.shape,
                         valid=f"shape ({n},)")
    return arr[0]


def poses(X, name: str = "X_BT") -> tuple[np.ndarray, bool]:
    """Homogeneous transforms as an (N, 4, 4) array, checked rigid; and whether single.

    A pose is accepted when it is rigid to its own precision (`RIGID_TOL` for float64,
    ``64·eps`` of its type for a float32 or float16 input) and its rotation is then
    re-orthonormalized (nearest rotation, by SVD) so the solvers see an exact one.
    """
    raw = np.asarray(X)
    eps = np.finfo(raw.dtype).eps if raw.dtype.kind == "f" else np.finfo(float).eps
    tol = max(RIGID_TOL, 64.0 * float(eps))
    arr = as_float_array(X, name)
    shape = arr.shape
    single = arr.ndim == 2
    if single:
        arr = arr[None]
    if arr.ndim != 3 or arr.shape[1:] != (4, 4):
        raise InputError("must have shape (4, 4) or (N, 4, 4)", name=name,
                         value=shape, valid="homogeneous transforms")
    finite(arr, name)
    bottom = (arr[:, 3, :] != np.array([0.0, 0.0, 0.0, 1.0])).any(axis=1)
    R = arr[:, :3, :3]
    ortho, det = _orthonormality(R)
    bad = bottom | (ortho > tol) | (det > tol)
    if bad.any():
        i = int(np.argmax(bad))
        if bottom[i]:
            why, value = "last row must be [0, 0, 0, 1]", arr[i, 3, :]
        elif det[i] > tol and np.linalg.det(R[i]) < 0:
            why, value = "rotation part is a reflection (det < 0)", np.linalg.det(R[i])
        else:
            why, value = "rotation part is not orthonormal", max(ortho[i], det[i])
        raise InputError(why, name=name, index=None if single else i, value=value,
                         valid=f"a rigid transform (orthonormality error <= {tol:g} for "
                               f"{raw.dtype} input)")
    inexact = ortho > 1e-14
    if inexact.any():
        u, _, vt = np.linalg.svd(R[inexact])
        arr[inexact, :3, :3] = u @ vt
    return arr, single


def _orthonormality(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """‖RᵀR − I‖_max and |det R − 1| of rotations R (N, 3, 3), from the columns' dot
    products and the triple product (a few elementwise operations, not a LAPACK call per
    matrix)."""
    e = [[R[:, k, j] for j in range(3)] for k in range(3)]
    ortho = None
    for i in range(3):
        for j in range(i, 3):
            dot = e[0][i] * e[0][j] + e[1][i] * e[1][j] + e[2][i] * e[2][j]
            dev = np.abs(dot - 1.0) if i == j else np.abs(dot)
            ortho = dev if ortho is None else np.maximum(ortho, dev)
    det = (R[:, 0, 0] * (R[:, 1, 1] * R[:, 2, 2] - R[:, 1, 2] * R[:, 2, 1])
           - R[:, 0, 1] * (R[:, 1, 0] * R[:, 2, 2] - R[:, 1, 2] * R[:, 2, 0])
           + R[:, 0, 2] * (R[:, 1, 0] * R[:, 2, 1] - R[:, 1, 1] * R[:, 2, 0]))
    return ortho, np.abs(det - 1.0)


def times(t, count: int, name: str = "times") -> np.ndarray:
    """Sample times (s): a strictly increasing array of shape (count,)."""
    arr = as_float_array(t, name)
    if arr.ndim != 1 or arr.size != count:
        raise InputError("must be a 1-D array with one time per pose", name=name,
                         value=arr.shape, valid=f"shape ({count},)")
    finite(arr, name)
    increasing(arr, name)
    return arr
