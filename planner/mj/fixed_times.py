"""Minimum jerk through via points at fixed times (MJTF, §3.2 of the seed).

The trajectory is n-1 quintic segments, C² at the via points, with given end velocity and
acceleration. In the seed it is the equality-constrained QP of Eq. 3.14 over the
polynomial coefficients. Written over the *states* z_i = (p_i, v_i, a_i) at the via points
instead, the constraints disappear (positions and end conditions are data) and the free
variables are the interior velocities and accelerations, 2(n-2) per axis. The cost is a
sum of per-segment quadratics, so its Hessian is block tridiagonal: one banded Cholesky
solve (`scipy.linalg.solveh_banded`) with all axes as right-hand sides, O(n).

Soft via points (§8.2 of the seed) free the interior positions too and add
½ Σ w_i ‖x(t_i) − x_i‖² to the cost; the Hessian stays banded.

The optimum is the C⁴ quintic interpolating spline: the same function as scipy's
``make_interp_spline(k=5)`` with these end conditions (an independent check in the tests).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgError, solveh_banded

from planner._checks import real
from planner.errors import InputError, SolverError
from planner.mj import _basis, _validate
from planner.mj.trajectory import Trajectory

#: Largest index distance between coupled entries of the state Hessian (3 states/point).
_FULL_BANDWIDTH = 5


@dataclass(frozen=True)
class MjtfInfo:
    """How an MJTF trajectory was solved.

    Attributes:
        solver: ``"banded"`` (structured Cholesky) or the MathematicalProgram solver's name.
        velocities, accelerations: the states at the via points, shape (n, d) each
            (unit/s and unit/s²); for soft via points ``positions`` differ from the input.
        positions: the trajectory's positions at the via times, shape (n, d).
    """

    solver: str
    positions: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray


def chord_times(points, duration: float, *, start_time: float = 0.0) -> np.ndarray:
    """Via times proportional to the distance between consecutive via points (Eq. 3.8).

    Args:
        points: via points, shape (n, d) (or (n,) for one axis).
        duration: total duration t_f in seconds, > 0.
        start_time: time of the first via point, seconds.

    Returns:
        times, shape (n,), from ``start_time`` to ``start_time + duration``.

    Raises:
        InputError: coincident consecutive via points (their segment would last 0 s).
    """
    pts = _validate.points_array(points)
    duration = _validate.positive(duration, "duration")
    start_time = real(start_time, "start_time")
    dist = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    scale = max(float(np.max(np.abs(pts))), 1.0)
    zero = dist <= 1e-12 * scale
    if zero.any():
        i = int(np.argmax(zero))
        raise InputError(
            f"via points {i} and {i + 1} coincide, so a distance-proportional time would "
            "give their segment zero duration; remove the repeat or give times explicitly",
            name="points", index=i + 1, value=pts[i + 1],
        )
    return start_time + duration * np.concatenate([[0.0], np.cumsum(dist)]) / dist.sum()


def mjtf(
    times,
    points,
    *,
    start=None,
    end=None,
    weights=None,
    solver: str = "auto",
    velocity_bounds=None,
    acceleration_bounds=None,
    sample_times=None,
) -> Trajectory:
    """Minimum-jerk trajectory through ``points`` at fixed ``times`` (MJTF).

    Args:
        times: via times, shape (n,), strictly increasing, seconds.
        points: via points, shape (n, d) (or (n,)), any unit.
        start, end: ``None`` (rest) or a ``(velocity, acceleration)`` pair of length-d
            arrays at the first / last via point.
        weights: ``None`` for hard via points, or shape (n,) weights w_i ≥ 0 (``inf`` =
            hard) of the soft form J = ½∫‖x⃛‖² + ½ Σ w_i ‖x(t_i) − x_i‖² (unit⁻²·unit²/s⁵).
        solver: ``"auto"`` (banded unless bounds are given, then Clarabel), ``"banded"``,
            ``"clarabel"`` or ``"osqp"`` (the last two build a `MathematicalProgram`).
        velocity_bounds, acceleration_bounds: optional per-axis bounds |ẋ_k(t)| ≤ b_k,
            |ẍ_k(t)| ≤ b_k (scalar or length d; unit/s, unit/s²) enforced at
            ``sample_times``.
        sample_times: times (s) at which bounds hold; default 8 per segment plus the via
            times.

    Returns:
        The trajectory; ``info`` is an `MjtfInfo`.
    """
    pts = _validate.points_array(points)
    n, d = pts.shape
    t = _validate.times_array(times, n)
    _check_duration_ratios(np.diff(t))
    v0, a0 = _validate.boundary(start, d, "start")
    vf, af = _validate.boundary(end, d, "end")
    w = None if weights is None else _weights(weights, n)
    bounded = velocity_bounds is not None or acceleration_bounds is not None
    if solver == "auto":
        solver = "clarabel" if bounded else "banded"
    if solver == "banded":
        if bounded:
            raise InputError("the banded solver takes no inequality constraints; use "
                             "solver='clarabel' or 'osqp'", name="solver", value=solver)
        z = solve_states(np.diff(t), pts, (v0, a0), (vf, af), weights=w)
        return trajectory_from_states(t, z, "banded")
    if solver in ("clarabel", "osqp"):
        from planner.mj import qp

        return qp.mjtf_program(
            t, pts, (v0, a0), (vf, af), weights=w, solver=solver,
            velocity_bounds=velocity_bounds, acceleration_bounds=acceleration_bounds,
            sample_times=sample_times,
        )
    raise InputError("unknown solver", name="solver", value=solver,
                     valid="'auto', 'banded', 'clarabel', 'osqp'")


#: Smallest ratio of neighbouring segment durations accepted. Where a segment with both
#: ends interior is that much shorter than its neighbours, the solve over via-point
#: states loses precision like ε/ratio² (tests/mj/test_numerics.py, against exact
#: arithmetic: worst state error 2e-8 at 1e-4, 2e-6 at 1e-5, 2e-4 at 1e-6); down to this
#: limit the guarantees MJTF_EXACT_STATES (1e-7) and MJTF_EXACT_COST (1e-10) hold.
MIN_DURATION_RATIO = 1e-4


def _check_duration_ratios(h: np.ndarray) -> None:
    if h.size < 2:
        return
    ratio = np.minimum(h[:-1], h[1:]) / np.maximum(h[:-1], h[1:])
    if np.min(ratio) < MIN_DURATION_RATIO:
        i = int(np.argmin(ratio))
        raise InputError(
            f"segments {i} and {i + 1} last {h[i]:.3g} s and {h[i + 1]:.3g} s; below a "
            f"ratio of {MIN_DURATION_RATIO:g} the solve loses its guaranteed precision — "
            "merge the nearly simultaneous via points or spread their times",
            name="times", index=i + 1, valid=f"neighbouring durations within a ratio of "
            f"{MIN_DURATION_RATIO:g}")


def _weights(weights, n: int) -> np.ndarray:
    try:
        w = np.asarray(weights, dtype=float)
    except (TypeError, ValueError):
        raise InputError("not numeric", name="weights", value=weights) from None
    if w.ndim == 0:
        w = np.full(n, float(w))
    if w.shape != (n,):
        raise InputError("need one weight per via point", name="weights", value=w.shape,
                         valid=f"shape ({n},)")
    bad = np.isnan(w) | (w < 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError("must be >= 0 (inf for a hard via point)", name="weights",
                         index=i, value=w[i])
    if not np.any(w > 0):
        raise InputError("at least one weight must be positive, or the positions are "
                         "undetermined", name="weights", value=w)
    return w


# --------------------------------------------------------------------------- solver
def segment_hessians(h: np.ndarray) -> np.ndarray:
    """Hessians of the segment costs in physical end states (p0,v0,a0,p1,v1,a1), (m,6,6)."""
    return _basis.K[None, :, :] * h[:, None, None] ** _basis.EXPONENT[None, :, :]


def state_hessian_blocks(h: np.ndarray):
    """Block-tridiagonal Hessian of Σ J_i over the states z_i = (p_i, v_i, a_i).

    Returns ``(diag, off)``: diag (n, 3, 3) and off (n-1, 3, 3), off[i] coupling z_i
    (rows) with z_{i+1} (columns).
    """
    w = segment_hessians(h)
    n = h.size + 1
    diag = np.zeros((n, 3, 3))
    diag[:-1] += w[:, :3, :3]
    diag[1:] += w[:, 3:, 3:]
    return diag, w[:, :3, 3:]


def _hessian_entries(diag, off, rows, cols):
    """Entries H[rows, cols] (flat state indices, rows <= cols, cols - rows <= 5)."""
    pr, cr = np.divmod(rows, 3)
    pc, cc = np.divmod(cols, 3)
    same = pr == pc
    out = np.zeros(rows.shape)
    out[same] = diag[pr[same], cr[same], cc[same]]
    nxt = pc == pr + 1
    out[nxt] = off[pr[nxt], cr[nxt], cc[nxt]]
    return out


def _hessian_times(diag, off, z):
    """H @ z for states z of shape (n, 3, d)."""
    out = np.einsum("nij,njd->nid", diag, z)
    out[:-1] += np.einsum("nij,njd->nid", off, z[1:])
    out[1:] += np.einsum("nji,njd->nid", off, z[:-1])
    return out


def banded_subset(diag, off, free: np.ndarray):
    """Upper banded storage (for `solveh_banded`) of H[free][:, free]."""
    nf = free.size
    bw = 0
    for k in range(1, _FULL_BANDWIDTH + 1):
        if nf > k and np.min(free[k:] - free[:-k]) <= _FULL_BANDWIDTH:
            bw = k
    ab = np.zeros((bw + 1, nf))
    for k in range(bw + 1):
        rows, cols = free[: nf - k], free[k:]
        vals = _hessian_entries(diag, off, rows, cols)
        vals[cols - rows > _FULL_BANDWIDTH] = 0.0
        ab[bw - k, k:] = vals
    return ab


def hard_system(h, points, start, end):
    """The banded system of `solve_states` for hard via points.

    Unknowns (v_1, a_1, …, v_{n-2}, a_{n-2}). Builds the 4-row upper band of the Hessian and
    the right-hand side directly from the entries K[j, k]·h^EXPONENT[j, k] of the segment
    Hessians (`segment_hessians`), without generic index arithmetic: this is the hot path.

    Returns:
        ``(z, ab, rhs)``: the states (3, n, d) with positions and end states filled in, the
        upper band (for `scipy.linalg.solveh_banded` / `cholesky_banded`) and the
        right-hand side (2(n−2), d); ``ab`` and ``rhs`` are ``None`` when n = 2.
    """
    n, d = points.shape
    q = n - 2
    z = np.empty((3, n, d))
    z[0] = points
    z[1, 0], z[2, 0] = start
    z[1, -1], z[2, -1] = end
    if q == 0:
        return z, None, None
    k, e = _basis.K, _basis.EXPONENT
    g1 = 1.0 / h
    g2 = g1 * g1
    g3 = g2 * g1
    g4 = g2 * g2
    gpow = {-1: g1, -2: g2, -3: g3, -4: g4}

    def w(j, i, sl=slice(None)):
        return k[j, i] * gpow[e[j, i]][sl]

    nu = 2 * q
    bw = min(3, nu - 1)
    ab = np.zeros((bw + 1, nu))
    # Diagonal blocks: point i is the end of segment i-1 and the start of segment i.
    inner = slice(1, -1)
    ab[bw, 0::2] = w(4, 4, slice(None, -1)) + w(1, 1, slice(1, None))
    ab[bw, 1::2] = w(5, 5, slice(None, -1)) + w(2, 2, slice(1, None))
    if bw >= 1:
        ab[bw - 1, 1::2] = w(4, 5, slice(None, -1)) + w(1, 2, slice(1, None))
        ab[bw - 1, 2::2] = w(2, 4, inner)
    if bw >= 2:
        ab[bw - 2, 2::2] = w(1, 4, inner)
        ab[bw - 2, 3::2] = w(2, 5, inner)
    if bw >= 3:
        ab[bw - 3, 3::2] = w(1, 5, inner)
    # Right-hand side −H_uf z_f from the positions of every segment and the end states of
    # the outer two. K[:, 3] = −K[:, 0], so row j of a segment gets K[j,0]·h^e·(p0 − p1);
    # the end rows of segment i-1 and the start rows of segment i meet at interior point i.
    step = (points[1:] - points[:-1]) * g3[:, None]  # (p1 − p0)/h³
    step4 = step * g1[:, None]  # (p1 − p0)/h⁴
    rhs = np.empty((q, 2, d))
    rhs[:, 0] = k[4, 0] * step4[:-1] + k[1, 0] * step4[1:]
    rhs[:, 1] = k[5, 0] * step[:-1] + k[2, 0] * step[1:]
    v0, a0 = start
    vf, af = end
    h0, hf = h[0], h[-1]
    rhs[0, 0] -= k[4, 1] * h0 ** e[4, 1] * v0 + k[4, 2] * h0 ** e[4, 2] * a0
    rhs[0, 1] -= k[5, 1] * h0 ** e[5, 1] * v0 + k[5, 2] * h0 ** e[5, 2] * a0
    rhs[-1, 0] -= k[1, 4] * hf ** e[1, 4] * vf + k[1, 5] * hf ** e[1, 5] * af
    rhs[-1, 1] -= k[2, 4] * hf ** e[2, 4] * vf + k[2, 5] * hf ** e[2, 5] * af
    return z, ab, rhs.reshape(2 * q, d)


def _solve_hard(h, points, start, end) -> np.ndarray:
    """`solve_states` for hard via points (`hard_system`, one banded Cholesky solve)."""
    z, ab, rhs = hard_system(h, points, start, end)
    if ab is None:
        return z
    q, d = points.shape[0] - 2, points.shape[1]
    try:
        sol = solveh_banded(ab, rhs, lower=False, check_finite=False,
                            overwrite_ab=True, overwrite_b=True)
    except LinAlgError as exc:  # pragma: no cover - the Hessian is positive definite
        raise SolverError(f"the MJTF system is not positive definite ({exc})") from None
    sol = sol.reshape(q, 2, d)
    z[1, 1:-1] = sol[:, 0]
    z[2, 1:-1] = sol[:, 1]
    return z


def solve_states(h, points, start, end, *, weights=None) -> np.ndarray:
    """Optimal states at the via points, shape (3, n, d): positions, velocities, accelerations.

    Args:
        h: segment durations, shape (n-1,), seconds, all > 0.
        points: via points (n, d).
        start, end: (velocity, acceleration) at the ends, each shape (d,).
        weights: ``None`` (hard via points) or (n,) soft weights (``inf`` = hard).
    """
    if weights is None:
        return _solve_hard(h, points, start, end)
    n, d = points.shape
    z = np.zeros((n, 3, d))
    z[:, 0, :] = points
    z[0, 1], z[0, 2] = start
    z[-1, 1], z[-1, 2] = end
    free = np.zeros((n, 3), dtype=bool)
    free[1:-1, 1:] = True
    diag, off = state_hessian_blocks(h)
    soft_rhs = 0.0
    if weights is not None:
        soft = np.isfinite(weights)
        free[:, 0] = soft
        z[soft, 0, :] = 0.0
        diag = diag.copy()
        diag[soft, 0, 0] += weights[soft]
        soft_rhs = np.zeros((n, 3, d))
        soft_rhs[soft, 0, :] = weights[soft, None] * points[soft]
    flat = np.flatnonzero(free.ravel())
    if flat.size == 0:
        return z.transpose(1, 0, 2).copy()
    rhs = (soft_rhs - _hessian_times(diag, off, z)).reshape(3 * n, d)[flat]
    ab = banded_subset(diag, off, flat)
    try:
        sol = solveh_banded(ab, rhs, lower=False, check_finite=False)
    except LinAlgError as exc:
        raise SolverError(f"the MJTF system is not positive definite ({exc}); check for "
                          "zero-weight via points at both ends") from None
    z.reshape(3 * n, d)[flat] = sol
    return z.transpose(1, 0, 2).copy()


def normalized_states(h: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Normalized end states of every segment, relative to its start position.

    Returns y of shape (6, m, d): rows 0, h·v0, h²·a0, p1 − p0, h·v1, h²·a1. The jerk (and
    so the cost ½h⁻⁵yᵀKy) does not depend on p0; leaving it out, and forming p1 − p0 once,
    keeps short segments from losing their cost to cancellation between large positions.
    """
    m = h.size
    h1 = h[:, None]
    h2 = h1 * h1
    y = np.empty((6, m) + z.shape[2:])
    y[0] = 0.0
    np.multiply(h1, z[1, :-1], out=y[1])
    np.multiply(h2, z[2, :-1], out=y[2])
    np.subtract(z[0, 1:], z[0, :-1], out=y[3])
    np.multiply(h1, z[1, 1:], out=y[4])
    np.multiply(h2, z[2, 1:], out=y[5])
    return y


def trajectory_from_states(times: np.ndarray, z: np.ndarray, solver: str) -> Trajectory:
    """The piecewise quintic through states z (3, n, d) at ``times``."""
    h = np.diff(times)
    y = normalized_states(h, z)
    coefficients = (_basis.HERMITE @ y.reshape(6, -1)).reshape(y.shape)
    coefficients[0] += z[0, :-1]  # y holds positions relative to each segment's start
    coefficients = coefficients.transpose(1, 0, 2)
    info = MjtfInfo(solver=solver, positions=z[0], velocities=z[1], accelerations=z[2])
    return Trajectory(times, coefficients, info)
