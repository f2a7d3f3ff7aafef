"""Joint limits: per-joint position and speed bounds, and coupled (linear) position bounds.

A coupled limit bounds a linear combination of joints, lower ≤ Σ_k c_k q_k ≤ upper. It is
how the FANUC controller's J3 (measured from the horizontal, J3_controller = q3 − q2 in the
model's convention) is checked without approximating it by a bound on q3 alone. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InputError
from planner.tolerances import LIMIT_TOL


@dataclass(frozen=True, eq=False, kw_only=True)
class CoupledLimit:
    """lower ≤ coefficients · q ≤ upper (rad), saturated by moving joint ``adjust``.

    Attributes:
        name: what the combination is (e.g. ``"J3_controller"``).
        coefficients: c, shape (n,), dimensionless.
        lower, upper: bounds on c·q, rad.
        adjust: index (0-based) of the joint moved when saturating; c[adjust] ≠ 0.
    """

    name: str
    coefficients: np.ndarray
    lower: float
    upper: float
    adjust: int

    def __post_init__(self):
        c = np.array(self.coefficients, dtype=float)
        c.setflags(write=False)
        object.__setattr__(self, "coefficients", c)
        if not (0 <= self.adjust < c.size) or c[self.adjust] == 0:
            raise InputError("the adjusted joint must have a nonzero coefficient",
                             name=f"coupled_limit {self.name!r}.adjust", value=self.adjust)
        if not self.lower <= self.upper:
            raise InputError("lower must not exceed upper", name=f"coupled_limit {self.name!r}",
                             value=(self.lower, self.upper))

    def value(self, q: np.ndarray) -> np.ndarray:
        """c·q for q of shape (..., n): shape (...), rad."""
        return np.asarray(q) @ self.coefficients


@dataclass(frozen=True, eq=False, kw_only=True)
class JointLimits:
    """Position bounds (rad), speed bounds (rad/s) and coupled bounds of an arm.

    Attributes:
        lower, upper: per-joint position limits, shape (n,), rad.
        velocity: per-joint speed limits (symmetric), shape (n,), rad/s.
        coupled: coupled position limits, checked together with the per-joint ones.
    """

    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    coupled: tuple[CoupledLimit, ...] = ()

    def __post_init__(self):
        for name in ("lower", "upper", "velocity"):
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "coupled", tuple(self.coupled))

    @property
    def n(self) -> int:
        return self.lower.size

    def violations(self, q: np.ndarray, tol: float = LIMIT_TOL) -> np.ndarray:
        """Which joints are beyond a limit, shape (..., n) bool. A violated coupled limit is
        attributed to the joint it adjusts. NaN entries count as violations."""
        q = np.asarray(q, dtype=float)
        bad = ~((q >= self.lower - tol) & (q <= self.upper + tol))
        for lim in self.coupled:
            v = lim.value(q)
            out = ~((v >= lim.lower - tol) & (v <= lim.upper + tol))
            bad[..., lim.adjust] |= out
        return bad

    def within(self, q: np.ndarray, tol: float = LIMIT_TOL) -> np.ndarray:
        """Whether every limit holds, shape (...) bool."""
        return ~self.violations(q, tol).any(axis=-1)

    def saturate(self, q: np.ndarray) -> np.ndarray:
        """q moved onto the limits: each joint clipped to [lower, upper], then each coupled
        limit restored by moving its ``adjust`` joint (and clipping that joint again). If a
        coupled and a per-joint bound cannot both hold, the per-joint bound wins (the result
        is then still reported as violating by `violations`)."""
        out = np.clip(np.asarray(q, dtype=float), self.lower, self.upper)
        for lim in self.coupled:
            v = lim.value(out)
            c = lim.coefficients[lim.adjust]
            shift = (np.clip(v, lim.lower, lim.upper) - v) / c
            j = lim.adjust
            out[..., j] = np.clip(out[..., j] + shift, self.lower[j], self.upper[j])
        return out
