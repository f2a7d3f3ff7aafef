"""The two-thirds power law of handwriting: speed against curvature.

Lacquaniti, Terzuolo & Viviani (1983) found that the pen's tangential speed v and the
path's curvature κ are related by v = K κ^(−β) with β ≈ 1/3 (angular speed ∝ curvature^(2/3),
hence the name); Viviani & Flash (1995) and Todorov & Jordan (1998) showed that
minimum-jerk trajectories through via points reproduce it. We use it to check that the
MJTO timing of the letters moves like a hand (`planner.letters.build`).

Method (`power_law_exponent`), on planar samples of velocity and acceleration (any units,
any rate; the exponent is invariant to the scale of space and time):
1. v = ‖ẋ‖, κ = |ẋ × ẍ| / v³ at every sample;
2. keep the samples that are well posed: v at least ``min_speed_fraction`` (10 %) of the
   95th percentile of v (near stops κ is undefined and dominated by noise), κ > 0, and κ
   between the ``curvature_percentiles`` (5th and 95th) of the kept samples (drops
   inflection points, where log κ → −∞, and cusps);
3. least-squares regression of log v on log κ: log v = log K − β log κ. β is minus the
   slope; r² says how much of log v the law explains.

For letters (`trajectory_exponent`, `contact_mask`) only pen-down samples count, and
``trim`` leaves out a fraction of each stroke's duration at both its ends, where the speed
is set by starting and stopping rather than by the shape. For recordings,
`smoothed_derivatives` differentiates the sampled pen path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner._checks import finite, float_array
from planner.errors import InputError


@dataclass(frozen=True)
class PowerLawFit:
    """Result of `power_law_exponent`.

    Attributes:
        beta: the exponent β of v ∝ κ^(−β) (1/3 for the two-thirds power law).
        log_gain: log K (natural log; units of log(speed · length^(−β))).
        r2: coefficient of determination of the log-log regression.
        samples: number of samples used in the regression.
        total: number of samples given.
    """

    beta: float
    log_gain: float
    r2: float
    samples: int
    total: int


def speed_curvature(velocity, acceleration) -> tuple[np.ndarray, np.ndarray]:
    """Tangential speed ‖ẋ‖ and curvature |ẋ × ẍ| / ‖ẋ‖³ of planar samples.

    Args:
        velocity, acceleration: shape (N, 2) (or (N, 3): only x and y are used).

    Returns:
        ``(speed, curvature)``, each shape (N,); curvature is ``inf`` where speed is 0.
    """
    vel = _planar(velocity, "velocity")
    acc = _planar(acceleration, "acceleration")
    if acc.shape != vel.shape:
        raise InputError("must have the velocity's shape", name="acceleration",
                         value=acc.shape, valid=f"shape {vel.shape}")
    speed = np.hypot(vel[:, 0], vel[:, 1])
    cross = np.abs(vel[:, 0] * acc[:, 1] - vel[:, 1] * acc[:, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        curvature = np.where(speed > 0, cross / np.where(speed > 0, speed, 1.0) ** 3, np.inf)
    return speed, curvature


def power_law_exponent(velocity, acceleration, *, min_speed_fraction: float = 0.1,
                       curvature_percentiles: tuple[float, float] = (5.0, 95.0),
                       min_samples: int = 20) -> PowerLawFit:
    """The exponent β of v ∝ κ^(−β) over planar samples (see the module docstring).

    Args:
        velocity, acceleration: shape (N, 2) or (N, 3), consistent units (e.g. m/s, m/s²).
        min_speed_fraction: samples slower than this fraction of the 95th percentile of
            the speed are left out.
        curvature_percentiles: the range of curvature percentiles kept, in [0, 100].
        min_samples: fewer usable samples than this is an error.

    Raises:
        InputError: bad shapes, non-finite values, or too few usable samples.
    """
    lo, hi = curvature_percentiles
    if not 0 <= lo < hi <= 100:
        raise InputError("must satisfy 0 <= low < high <= 100", name="curvature_percentiles",
                         value=curvature_percentiles)
    if not 0 <= min_speed_fraction < 1:
        raise InputError("must be in [0, 1)", name="min_speed_fraction",
                         value=min_speed_fraction)
    speed, curvature = speed_curvature(velocity, acceleration)
    total = speed.size
    keep = np.zeros(total, dtype=bool)
    if total:
        keep = (speed >= min_speed_fraction * np.percentile(speed, 95)) & (speed > 0) \
            & (curvature > 0) & np.isfinite(curvature)
    if keep.sum() >= 2:
        k_lo, k_hi = np.percentile(curvature[keep], [lo, hi])
        keep &= (curvature >= k_lo) & (curvature <= k_hi)
    used = int(keep.sum())
    if used < max(min_samples, 3):
        raise InputError("too few samples with enough speed and curvature",
                         name="velocity", value=used, valid=f">= {max(min_samples, 3)}")
    x = np.log(curvature[keep])
    y = np.log(speed[keep])
    slope, intercept = np.polyfit(x, y, 1)
    residual = y - (slope * x + intercept)
    spread = float(np.sum((y - y.mean()) ** 2))
    r2 = 1.0 - float(residual @ residual) / spread if spread > 0 else 0.0
    return PowerLawFit(beta=float(-slope), log_gain=float(intercept), r2=r2, samples=used,
                       total=total)


def trajectory_exponent(primitive, *, dt: float = 1e-3, trim: float = 0.0,
                        **options) -> PowerLawFit:
    """β of a letter primitive's minimum-jerk trajectory, pen-down samples only.

    Samples `Primitive.trajectory()` every ``dt`` seconds (exact velocity and acceleration
    of the quintic segments), keeps the samples of `contact_mask` (``trim``: leave out that
    fraction of each stroke's duration at both its ends) and fits x–y as in
    `power_law_exponent`.
    """
    traj = primitive.trajectory()
    t, values = traj.sample(dt, derivatives=2)
    mask = contact_mask(primitive, t, trim=trim)
    return power_law_exponent(values[1][mask], values[2][mask], **options)


def contact_mask(primitive, t, *, trim: float = 0.0) -> np.ndarray:
    """True at the times ``t`` (s) that fall strictly inside a pen-down stroke of
    ``primitive`` (a run of segments with ``contact`` True; the whole primitive when
    ``contact`` is None), farther than ``trim`` × the stroke's duration from its ends.
    A stroke starts and ends at rest or in a pen lift; ``trim`` = 0.2 keeps the part of a
    stroke whose speed is set by its shape rather than by its start and stop."""
    t = np.asarray(t, dtype=float)
    times = primitive.times
    if not 0 <= trim < 0.5:
        raise InputError("must be in [0, 0.5)", name="trim", value=trim)
    contact = np.ones(len(times) - 1, dtype=bool) if primitive.contact is None \
        else np.asarray(primitive.contact, dtype=bool)
    edges = np.diff(np.concatenate([[0], contact.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    mask = np.zeros(t.shape, dtype=bool)
    for first, stop in zip(starts, ends, strict=True):
        t0, t1 = times[first], times[stop]
        margin = trim * (t1 - t0)
        mask |= (t > t0 + margin) & (t < t1 - margin)
    return mask


def _planar(value, name: str) -> np.ndarray:
    arr = float_array(value, name)
    if arr.ndim != 2 or arr.shape[1] not in (2, 3):
        raise InputError("must have shape (N, 2) or (N, 3)", name=name, value=arr.shape)
    finite(arr, name)
    return arr[:, :2]


def smoothed_derivatives(times, xy, *, window: float = 0.07, order: int = 3
                         ) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration of a sampled pen path (one stroke).

    The samples (times (N,) s, xy (N, 2)) are resampled on a uniform grid at their median
    step (linear interpolation: tablet timestamps jitter by a millisecond) and
    differentiated by a Savitzky–Golay filter of polynomial ``order`` over ``window``
    seconds (scipy.signal.savgol_filter). Returns (velocity, acceleration), each (M, 2),
    units of xy per s and per s².
    """
    from scipy.signal import savgol_filter

    t = float_array(times, "times")
    p = _planar(xy, "xy")
    step = float(np.median(np.diff(t)))
    grid = np.arange(t[0], t[-1] + 0.5 * step, step)
    grid = grid[grid <= t[-1]]
    q = np.column_stack([np.interp(grid, t, p[:, k]) for k in range(2)])
    length = max(order + 2, int(round(window / step)) | 1)
    if q.shape[0] < length:
        raise InputError("stroke shorter than the smoothing window", name="times",
                         value=q.shape[0], valid=f">= {length} samples")
    vel = savgol_filter(q, length, order, deriv=1, delta=step, axis=0)
    acc = savgol_filter(q, length, order, deriv=2, delta=step, axis=0)
    return vel, acc
