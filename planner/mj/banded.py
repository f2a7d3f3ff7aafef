"""The banded MJTF engine: minimum-jerk states through via points at fixed durations.

The system. n via points p_0…p_{n−1} (shape (n, d), any unit) joined by n−1 quintic
segments of durations h (shape (n−1,), seconds). The trajectory is written over the
*states* z_i = (p_i, v_i, a_i) at the via points. Each segment's jerk cost is a quadratic
in its two end states, ½ h⁻⁵ yᵀ K y with the normalized end state y (`planner.mj.basis`),
so the total cost Σ J_i has a block-tridiagonal Hessian over z (3×3 blocks,
`state_hessian_blocks`; per-segment 6×6 Hessians `segment_hessians`). With the positions
and the end (velocity, acceleration) pairs given, the unknowns are the interior
velocities and accelerations (v_1, a_1, …, v_{n−2}, a_{n−2}), 2(n−2) per axis, and the
optimum solves one symmetric positive definite banded system (half-bandwidth 3) with all
d axes as right-hand sides: `hard_system` builds it (upper band ``ab`` (4, 2(n−2)) and
right-hand side (2(n−2), d)), `solve_hard` solves it, O(n·d). Soft via points (weights)
free the positions too (`solve_states`, `banded_subset`).

Shapes: states z are (3, n, d) — z[0] positions, z[1] velocities (unit/s), z[2]
accelerations (unit/s²); `normalized_states` gives the segments' normalized end states
(6, n−1, d); `trajectory_from_states` turns times (n,) and states into a `Trajectory`.

Users: `planner.mj.fixed_times.mjtf` (MJTF), `planner.mj.mjto` and `planner.mj.cost`
(J*(h) and its derivatives), `planner.mj.qp` (bound checks), `planner.compose` (the
composed MJTF and the transition criterion's adjoint, which reuse `hard_system`'s band
and factor it once) and `planner.primitives.fit` (incremental fitting, `solve_hard`).

`MIN_DURATION_RATIO` / `check_duration_ratios`: the smallest ratio of neighbouring
durations at which the solve keeps its guaranteed precision.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import LinAlgError, solveh_banded

from planner.errors import InputError, SolverError
from planner.mj import basis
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



#: Smallest ratio of neighbouring segment durations accepted. Where a segment with both
#: ends interior is that much shorter than its neighbours, the solve over via-point
#: states loses precision like ε/ratio² (tests/mj/test_numerics.py, against exact
#: arithmetic: worst state error 2e-8 at 1e-4, 2e-6 at 1e-5, 2e-4 at 1e-6); down to this
#: limit the guarantees MJTF_EXACT_STATES (1e-7) and MJTF_EXACT_COST (1e-10) hold.
MIN_DURATION_RATIO = 1e-4


def check_duration_ratios(h: np.ndarray) -> None:
    """Raises an `InputError` where neighbouring segment durations ``h`` differ by more
    than `MIN_DURATION_RATIO` (the limit of the guaranteed precision)."""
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


# --------------------------------------------------------------------------- solver
def segment_hessians(h: np.ndarray) -> np.ndarray:
    """Hessians of the segment costs in physical end states (p0,v0,a0,p1,v1,a1), (m,6,6)."""
    return basis.K[None, :, :] * h[:, None, None] ** basis.EXPONENT[None, :, :]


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
    k, e = basis.K, basis.EXPONENT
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


def solve_hard(h, points, start, end) -> np.ndarray:
    """`solve_states` for hard via points: `hard_system` and one banded Cholesky solve.

    Returns the states (3, n, d) (positions, velocities, accelerations at the via points).
    """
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
        return solve_hard(h, points, start, end)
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
    coefficients = (basis.HERMITE @ y.reshape(6, -1)).reshape(y.shape)
    coefficients[0] += z[0, :-1]  # y holds positions relative to each segment's start
    coefficients = coefficients.transpose(1, 0, 2)
    info = MjtfInfo(solver=solver, positions=z[0], velocities=z[1], accelerations=z[2])
    return Trajectory(times, coefficients, info)
