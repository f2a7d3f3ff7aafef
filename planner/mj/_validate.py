"""Validation of the minimum-jerk functions' inputs: clear errors naming index and value."""

from __future__ import annotations

import numpy as np

from planner import _checks
from planner._checks import finite, float_array
from planner.errors import InputError


def points_array(points, name: str = "points", *, min_count: int = 2) -> np.ndarray:
    """Via points as a float array of shape (n, d); a 1-D input is n points of dimension 1."""
    arr = float_array(points, name)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] < 1:
        raise InputError("must have shape (n, d)", name=name, value=arr.shape)
    if arr.shape[0] < min_count:
        raise InputError(f"need at least {min_count} via points", name=name,
                         value=arr.shape[0], valid=f"n >= {min_count}")
    finite(arr, name)
    return arr


def vector(value, dim: int, name: str) -> np.ndarray:
    """A length-``dim`` float vector (a scalar is broadcast), all finite."""
    arr = float_array(value, name)
    if arr.ndim == 0:
        arr = np.full(dim, float(arr))
    if arr.shape != (dim,):
        raise InputError(f"must have length {dim}", name=name, value=arr.shape,
                         valid=f"shape ({dim},)")
    finite(arr, name)
    return arr


def times_array(times, count: int, name: str = "times") -> np.ndarray:
    """Via times as a strictly increasing float array of shape (count,)."""
    arr = float_array(times, name)
    if arr.ndim != 1:
        raise InputError("must be a 1-D array", name=name, value=arr.shape)
    if arr.size != count:
        raise InputError("must have one time per via point", name=name, value=arr.size,
                         valid=f"{count} times")
    finite(arr, name)
    _checks.increasing(arr, name)
    return arr


def positive(value, name: str) -> float:
    """A positive, finite real number (`planner._checks.positive`)."""
    return _checks.positive(value, name)


def boundary(condition, dim: int, name: str):
    """``None`` (rest) or a (velocity, acceleration) pair → two length-``dim`` arrays."""
    if condition is None:
        return np.zeros(dim), np.zeros(dim)
    try:
        velocity, acceleration = condition
    except (TypeError, ValueError):
        raise InputError("must be None (rest) or a (velocity, acceleration) pair",
                         name=name, value=condition) from None
    return (vector(velocity, dim, f"{name} velocity"),
            vector(acceleration, dim, f"{name} acceleration"))
