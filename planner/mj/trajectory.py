"""Piecewise-polynomial trajectories in normalized local time.

`Trajectory` stores, for each segment i of duration h_i = breaks[i+1] - breaks[i], the
coefficients c[i, j, :] of x(s) = Σ_j c[i, j] sʲ in the local time s = (t - breaks[i]) / h_i.
Normalized coefficients keep very short segments precise and make time scaling exact and
free: scaling the breaks is all it takes (§4.5 of the seed).

Units are the caller's: breaks in seconds, positions in whatever unit the via points use
(metres or radians inside the planner); derivative r is in unit/sʳ.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from math import comb
from typing import Any

import numpy as np

from planner._checks import finite, float_array, increasing, integral, positive, real
from planner.errors import InputError
from planner.mj import basis
from planner.mj._validate import jerk_scale

#: Most samples `Trajectory.sample` returns (per derivative order): a step so small that
#: it needs more is a mistake (1e-9 s over 10 s would need 10¹⁰ samples, tens of GB).
MAX_SAMPLES = 10_000_000


def sample_count(duration: float, dt: float) -> int:
    """Number of samples of a ``duration`` sampled every ``dt`` (s), end included.

    Raises:
        InputError: ``dt`` not positive and finite, or more than `MAX_SAMPLES` samples.
    """
    dt = positive(dt, "dt", "s")
    count = int(np.floor(duration / dt + 1e-9)) + 1
    if count > MAX_SAMPLES:
        raise InputError(f"sampling {duration:.6g} s every {dt:g} s needs {count:,} samples",
                         name="dt", value=dt,
                         valid=f">= {duration / (MAX_SAMPLES - 1):.3g} s (at most "
                               f"{MAX_SAMPLES:,} samples)")
    return count


def _order(value, name: str) -> int:
    """A derivative order 0…5: an integer, or a number equal to one (``2.0``, ``np.array(2)``)."""
    order = integral(value, name)
    if order is None or not 0 <= order <= 5:
        raise InputError("derivative order out of range", name=name, value=value,
                         valid="an integer 0…5")
    return order


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A piecewise polynomial x: [breaks[0], breaks[-1]] → ℝᵈ.

    Attributes:
        breaks: segment boundaries (via times), strictly increasing, shape (n,), seconds.
        coefficients: normalized coefficients, shape (n-1, degree+1, d).
        info: how the trajectory was obtained (solver diagnostics), or ``None``.
    """

    breaks: np.ndarray
    coefficients: np.ndarray
    info: Any = field(default=None, compare=False)

    def __post_init__(self):
        # Copies: the arrays are made read-only below, which must neither freeze the
        # caller's arrays nor leave the trajectory aliased to (and mutable through) them.
        breaks = float_array(self.breaks, "breaks")
        coefficients = float_array(self.coefficients, "coefficients")
        if breaks.ndim != 1 or breaks.size < 2:
            raise InputError("need at least two breaks", name="breaks", value=breaks.shape)
        if coefficients.ndim != 3 or coefficients.shape[0] != breaks.size - 1:
            raise InputError(
                "coefficients must have shape (len(breaks) - 1, degree + 1, d)",
                name="coefficients",
                value=coefficients.shape,
            )
        finite(breaks, "breaks")
        finite(coefficients, "coefficients")
        increasing(breaks, "breaks")
        breaks.setflags(write=False)
        coefficients.setflags(write=False)
        object.__setattr__(self, "breaks", breaks)
        object.__setattr__(self, "coefficients", coefficients)

    # ----------------------------------------------------------------- shape
    @property
    def start_time(self) -> float:
        return float(self.breaks[0])

    @property
    def end_time(self) -> float:
        return float(self.breaks[-1])

    @property
    def duration(self) -> float:
        """Total duration in seconds."""
        return float(self.breaks[-1] - self.breaks[0])

    @property
    def durations(self) -> np.ndarray:
        """Segment durations h_i, shape (n-1,), seconds."""
        return np.diff(self.breaks)

    @property
    def dim(self) -> int:
        """Dimension d of the trajectory's values."""
        return self.coefficients.shape[2]

    @property
    def degree(self) -> int:
        return self.coefficients.shape[1] - 1

    @property
    def num_segments(self) -> int:
        return self.coefficients.shape[0]

    # ------------------------------------------------------------- evaluation
    def eval(self, t, derivative: int = 0) -> np.ndarray:
        """Values (or derivative ``derivative`` ∈ 0…5) at times t, shape (len(t), d).

        A scalar t gives shape (1, d). Times outside [start_time, end_time] are an error:
        a trajectory is not extrapolated silently.
        """
        return self._values(t, (derivative,))[0]

    def _values(self, t, orders) -> np.ndarray:
        """Derivatives ``orders`` at times t, shape (len(orders), len(t), d): the segments
        are located and their coefficients gathered once for all orders."""
        t = np.atleast_1d(float_array(t, "t"))
        if t.ndim != 1:
            raise InputError("times must be a scalar or a 1-D array", name="t", value=t.shape)
        orders = tuple(_order(derivative, "derivative") for derivative in orders)
        tol = 1e-9 * max(1.0, abs(self.end_time))
        bad = ~np.isfinite(t) | (t < self.start_time - tol) | (t > self.end_time + tol)
        if bad.any():
            i = int(np.argmax(bad))
            raise InputError(
                "time outside the trajectory", name="t", index=i, value=t[i],
                valid=f"[{self.start_time:.9g}, {self.end_time:.9g}] s",
            )
        seg = np.clip(np.searchsorted(self.breaks, t, side="right") - 1, 0, self.num_segments - 1)
        h = self.durations[seg]
        s = np.clip((t - self.breaks[seg]) / h, 0.0, 1.0)[:, None]
        gathered = self.coefficients[seg]  # (len(t), degree+1, d)
        out = np.empty((len(orders), t.size, self.dim))
        n = self.degree
        for k, r in enumerate(orders):
            r = int(r)
            if r > n:
                out[k] = 0.0
                continue
            # Horner in s over the coefficients of the r-th derivative in s, D c: row j
            # is D[j, j + r] c[j + r] (one nonzero per row of D), the rows above n − r are
            # zero (Horner's steps through them leave 0).
            dmat = basis.derivative_matrix(n, r)

            def row(j, r=r, dmat=dmat):
                c = gathered[:, j + r, :]
                return c * dmat[j, j + r] if r else c

            value = row(n - r) if r else row(n).copy()
            for j in range(n - r - 1, -1, -1):
                value *= s
                value += row(j)
            if r:
                value /= (h**r)[:, None]
            out[k] = value
        return out

    def __call__(self, t, derivative: int = 0) -> np.ndarray:
        return self.eval(t, derivative)

    def sample(self, dt: float, *, derivatives: int = 0):
        """Samples every ``dt`` seconds from start to end (the end time always included).

        Returns ``(t, values)`` with values of shape (derivatives+1, len(t), d): position,
        then velocity, … up to the requested derivative order.
        """
        derivatives = _order(derivatives, "derivatives")
        count = sample_count(self.duration, dt)
        dt = float(dt)
        t = self.start_time + dt * np.arange(count)
        # The end is always a sample; a remainder shorter than 1e-6·dt moves the last
        # grid sample onto the end rather than adding a sliver of a step.
        if self.end_time - t[-1] > 1e-6 * dt:
            t = np.append(t, self.end_time)
        else:
            t[-1] = self.end_time
        values = self._values(t, tuple(range(derivatives + 1)))
        return t, values

    # ------------------------------------------------------------------ costs
    def jerk_cost(self) -> float:
        """Exact J = ½ ∫ ‖x⃛(t)‖² dt (closed form per segment, Eq. 3.9)."""
        return float(self.segment_jerk_costs().sum())

    def segment_jerk_costs(self) -> np.ndarray:
        """½ ∫ ‖x⃛‖² over each segment, shape (n-1,)."""
        # Only the coefficients of s³… have a jerk: the rows below are zero in G, and
        # leaving them out keeps c0² (which may overflow far from the origin) out of J.
        if self.degree < 3:
            return np.zeros(self.num_segments)
        g = basis.jerk_gram(self.degree)[3:, 3:]
        c = self.coefficients[:, 3:, :]
        quad = np.einsum("ijd,jk,ikd->i", c, g, c)
        return 0.5 * quad / self.durations**5

    # ---------------------------------------------------------- transformations
    def scaled(self, duration: float) -> Trajectory:
        """The same path over a new total ``duration`` (time scaling, §4.5).

        Derivative r is multiplied by (T/T')ʳ and the jerk cost by (T/T')⁵; a minimum-jerk
        trajectory stays minimum-jerk. The start time is kept.
        """
        duration = positive(duration, "duration", "s")
        factor = duration / self.duration
        # The motion's size in normalized coefficients (positions, h·v, h²·a/2, …: the
        # scaling leaves them as they are); the shortest segment after scaling.
        extent = float(np.max(np.abs(self.coefficients[:, 1:, :]), initial=0.0))
        jerk_scale(extent, float(np.min(self.durations)) * factor, "duration", duration)
        breaks = self.start_time + (self.breaks - self.start_time) * factor
        return Trajectory(breaks, self.coefficients)

    def shifted(self, start_time: float) -> Trajectory:
        """The same trajectory starting at ``start_time`` seconds."""
        start_time = real(start_time, "start_time")
        return Trajectory(self.breaks - self.start_time + start_time, self.coefficients)

    def with_degree(self, degree: int) -> Trajectory:
        """The same trajectory with coefficients padded with zeros up to ``degree``."""
        if degree < self.degree:
            raise InputError("cannot lower the degree", name="degree", value=degree,
                             valid=f">= {self.degree}")
        pad = np.zeros((self.num_segments, degree - self.degree, self.dim))
        return Trajectory(self.breaks, np.concatenate([self.coefficients, pad], axis=1),
                          self.info)

    def to_drake(self):
        """Drake `PiecewisePolynomial` with the same segments (coefficients in seconds)."""
        from pydrake.polynomial import Polynomial
        from pydrake.trajectories import PiecewisePolynomial

        h = self.durations
        powers = np.arange(self.degree + 1)
        physical = self.coefficients / (h[:, None] ** powers[None, :])[:, :, None]
        polys = []
        for seg in physical:
            column = np.empty((self.dim, 1), dtype=object)
            for k in range(self.dim):
                column[k, 0] = Polynomial(seg[:, k])
            polys.append(column)
        return PiecewisePolynomial(polys, self.breaks.tolist())


def concatenate(trajectories, *, tolerance: float = 1e-9) -> Trajectory:
    """Joins trajectories end to start, shifting each to begin where the previous ends.

    The position at each junction must agree within ``tolerance`` (in the trajectories'
    unit); higher derivatives are not required to match (pure assembly, §4.4 baseline).
    """
    trajectories = list(trajectories)
    if not trajectories:
        raise InputError("nothing to concatenate", name="trajectories", value=0,
                         valid="at least one trajectory")
    degree = max(tr.degree for tr in trajectories)
    dim = trajectories[0].dim
    breaks = [trajectories[0].breaks]
    coeffs = [trajectories[0].with_degree(degree).coefficients]
    end = trajectories[0]
    t = trajectories[0].end_time
    for i, tr in enumerate(trajectories[1:], start=1):
        if tr.dim != dim:
            raise InputError("dimension differs from the first trajectory",
                             name="trajectories", index=i, value=tr.dim, valid=str(dim))
        gap = float(np.max(np.abs(end.eval(end.end_time)[0] - tr.eval(tr.start_time)[0])))
        if gap > tolerance:
            raise InputError(
                "start does not meet the previous trajectory's end", name="trajectories",
                index=i, value=gap, valid=f"position gap <= {tolerance:g}",
            )
        shifted = tr.shifted(t)
        breaks.append(shifted.breaks[1:])
        coeffs.append(shifted.with_degree(degree).coefficients)
        t = shifted.end_time
        end = tr
    return Trajectory(np.concatenate(breaks), np.concatenate(coeffs))


def _recentered(coefficients: np.ndarray, offset: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Coefficients of p(offset + scale·σ) in σ, for each segment's polynomial p.

    Args:
        coefficients: (k, degree+1, d) in s; offset, scale: (k,).
    """
    degree = coefficients.shape[1] - 1
    out = np.zeros_like(coefficients)
    # p(a + bσ) = Σ_j c_j Σ_i C(j, i) a^(j−i) b^i σ^i
    for j in range(degree + 1):
        for i in range(j + 1):
            factor = comb(j, i) * offset ** (j - i) * scale**i
            out[:, i, :] += factor[:, None] * coefficients[:, j, :]
    return out


def refine(trajectory: Trajectory, breaks) -> Trajectory:
    """The same function on a finer break set (which must contain the trajectory's breaks
    and cover the same interval): each new segment's coefficients re-expanded exactly."""
    new = np.asarray(breaks, dtype=float)
    old = trajectory.breaks
    tol = 1e-12 * max(1.0, abs(old[-1]))
    if abs(new[0] - old[0]) > tol or abs(new[-1] - old[-1]) > tol:
        raise InputError("the new breaks must cover the same interval", name="breaks",
                         value=np.array([new[0], new[-1]]),
                         valid=f"[{old[0]:.9g}, {old[-1]:.9g}]")
    missing = [t for t in old if np.min(np.abs(new - t)) > tol]
    if missing:
        raise InputError("the new breaks must contain every existing break", name="breaks",
                         value=missing[0])
    mid = 0.5 * (new[:-1] + new[1:])
    seg = np.clip(np.searchsorted(old, mid, side="right") - 1, 0, trajectory.num_segments - 1)
    h = trajectory.durations[seg]
    offset = (new[:-1] - old[seg]) / h
    scale = np.diff(new) / h
    return Trajectory(new, _recentered(trajectory.coefficients[seg], offset, scale))
