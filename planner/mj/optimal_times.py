"""Minimum jerk with optimized via times (MJTO, §3.3 of the seed).

The true minimum-jerk problem: the via points are given, the total duration T is fixed,
and the segment durations h (Σh = T, each h_i ≥ h_min) are chosen to minimize the optimal
MJTF cost J*(h). J* is smooth; by the envelope theorem its gradient is the partial
derivative of the segment costs at the optimal (fixed) via-point states — the same number
the KKT multipliers of the coefficient-form QP give (∂L/∂h at the optimum, tested) — and
it is free after the banded solve. At the optimum all free components of the gradient are
equal: a convergence check. Rest to rest their value is −5J*/T (J* then scales as c⁻⁵ when
all durations scale by c); with non-zero end velocity or acceleration it is not, since
J*(c·h; v, a) = c⁻⁵ J*(h; c·v, c²·a) — the end conditions do not scale with h.

Methods:
- ``"snopt"`` / ``"ipopt"``: a `MathematicalProgram` NLP over the durations with J*(h) as a
  cost carrying its exact gradient, solved by SNOPT or IPOPT (both in the drake wheel).
  The decision variables are u = log h (durations are scale variables; in log space the
  cost's curvature is uniform), with Σ exp(u) = T and u ≥ log h_min.
- ``"scp"``: the seed's alternation (Fig. 3.7), kept as a reference: solve MJTF at fixed
  times, then the times at fixed via-point states (a separable convex problem solved
  exactly), and repeat. It decreases J monotonically and slowly.
"""

from __future__ import annotations

import logging
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import solveh_banded

from planner._checks import float_array
from planner.errors import InputError, SolverError
from planner.mj import _structured, _validate, basis
from planner.mj.banded import (
    banded_subset,
    normalized_states,
    solve_states,
    state_hessian_blocks,
    trajectory_from_states,
)
from planner.mj.trajectory import Trajectory
from planner.tolerances import MJTO_GRADIENT_SPREAD, MJTO_PREDICTED_DECREASE

#: SNOPT's major-iteration limit before the exact-Hessian Newton method takes over.
SNOPT_ITERATION_LIMIT = 200

#: IPOPT's iteration limit before the exact-Hessian Newton method takes over. IPOPT sees
#: no Hessian (Drake gives it a limited-memory quasi-Newton approximation); on via points
#: planted on one point-to-point motion (n ≥ 20) it wanders for thousands of iterations.
IPOPT_ITERATION_LIMIT = 500

#: Default minimum segment duration as a fraction of the mean segment duration.
DEFAULT_MIN_FRACTION = 1e-3

#: Relative spread of the free gradient components accepted as converged (see module doc).
GRADIENT_SPREAD_TOLERANCE = MJTO_GRADIENT_SPREAD

METHODS = ("banded", "snopt", "ipopt", "newton", "scp")


@dataclass(frozen=True)
class MjtoInfo:
    """Diagnostics of an MJTO solve.

    Attributes:
        method: ``"banded"``, ``"snopt"``, ``"ipopt"``, ``"newton"`` or ``"scp"``;
            ``"snopt+newton"`` / ``"ipopt+newton"`` when the Newton method finished an
            NLP solve.
        status: what the solver says; starts with ``"stalled"`` when not certified.
        success: optimality certified: the free gradient components agree to
            `MJTO_GRADIENT_SPREAD` (durations at their bound with a gradient no lower),
            or, where the gradient lacks those digits, the exact Newton model on Σh = T
            is positive definite and predicts a relative decrease below
            `MJTO_PREDICTED_DECREASE`. False after a stall (a `MjtoStallWarning` was
            issued); iteration limits raise `SolverError` instead.
        iterations: major iterations of the winning start (SCP sweeps; for SNOPT/IPOPT,
            cost evaluations).
        cost_history: J* after each iteration/evaluation of the winning start, unit²/s⁵.
        initial_cost, cost: J* at the (cheapest) initial guess and at the solution.
        durations: optimal segment durations, seconds.
        gradient: ∂J*/∂h_i at the solution, unit²/s⁶.
        gradient_spread: max |g_i − ḡ| / |ḡ| over durations not at their minimum.
        solve_time: wall time in seconds (all starts, guesses included).
        program: the `MathematicalProgram` (SNOPT/IPOPT), else ``None``; the same NLP
            for any method is `build_mjto_program` (see `MjtoInfo.nlp`).
        result: the `MathematicalProgramResult`, else ``None``.
        predicted_decrease: relative decrease of J* the Newton model predicts from the
            solution (0 at an exact optimum; ``inf`` if the model is indefinite there).
        starts: names of the starting guesses run (see `mjto`'s ``starts``).
        start_costs: J* reached from each of them, unit²/s⁵.
        problem: the validated problem, in the caller's units (what `nlp` builds).
        scale: the solve itself works on positions relative to the first via point in
            units of their extent ``scale`` (unit): J* there is the caller's / scale², so
            1e300 or 1e-300 neither overflows nor underflows; ``program`` (SNOPT/IPOPT)
            is in those units.
    """

    method: str
    status: str
    success: bool
    iterations: int
    cost_history: np.ndarray
    initial_cost: float
    cost: float
    durations: np.ndarray
    gradient: np.ndarray
    gradient_spread: float
    solve_time: float
    program: object = field(default=None, repr=False)
    result: object = field(default=None, repr=False)
    predicted_decrease: float = 0.0
    starts: tuple = ()
    start_costs: np.ndarray = field(default=None, repr=False)
    problem: object = field(default=None, repr=False)
    scale: float = 1.0

    def nlp(self) -> MjtoProgram:
        """The via-time NLP of this solve as a `MathematicalProgram` (`MjtoProgram`),
        whatever method solved it; ``nlp().initial_guess(self.durations)`` gives the
        decision-variable values of the solution."""
        return build_mjto_program(self.problem)


# ---------------------------------------------------------------------- J*(h)
#: Jerk rows of HERMITE (c3, c4, c5 from y), and the same applied to e∘y and e(e−1)∘y.
_JERK_ROWS = basis.HERMITE[3:]
_JERK_ROWS_E = _JERK_ROWS * basis.STATE_POWER
_JERK_ROWS_E2 = _JERK_ROWS * basis.STATE_POWER * (basis.STATE_POWER - 1)
_JERK_GRAM = basis.G5[3:, 3:]


def segment_cost_terms(h: np.ndarray, y: np.ndarray, order: int = 1):
    """Segment costs J_i and their h-derivatives at fixed physical end states.

    Args:
        h: durations (m,), seconds.
        y: normalized end states (6, m, d) from `normalized_states`.
        order: 0, 1 or 2 — how many derivatives in h to return.

    Every term is a quadratic form in the jerk coefficients (c3, c4, c5), which are small
    when the motion is smooth: forming them first and then the (positive definite) Gram
    form avoids the quadratic cancellation of yᵀKy, which loses whole digits of J on
    clustered via points. With c = HERMITE·y, c¹ = HERMITE·(e∘y), c² = HERMITE·(e(e−1)∘y),
    e = (0,1,2,0,1,2):
        J   = ½ h⁻⁵ cᵀGc
        J'  = h⁻⁶ (cᵀGc¹ − 2.5 cᵀGc)
        J'' = h⁻⁷ (15 cᵀGc − 10 cᵀGc¹ + c¹ᵀGc¹ + cᵀGc²)
    """
    shape = (3,) + y.shape[1:]
    flat = y.reshape(6, -1)
    c = (_JERK_ROWS @ flat).reshape(shape)  # (3, m, d)
    gc = (_JERK_GRAM @ c.reshape(3, -1)).reshape(shape)
    cgc = np.einsum("imd,imd->m", c, gc)
    out = [0.5 * cgc / h**5]
    if order >= 1:
        c1 = (_JERK_ROWS_E @ flat).reshape(shape)
        cgc1 = np.einsum("imd,imd->m", c1, gc)
        out.append((cgc1 - 2.5 * cgc) / h**6)
    if order >= 2:
        c2 = (_JERK_ROWS_E2 @ flat).reshape(shape)
        gc1 = (_JERK_GRAM @ c1.reshape(3, -1)).reshape(shape)
        c1gc1 = np.einsum("imd,imd->m", c1, gc1)
        cgc2 = np.einsum("imd,imd->m", c2, gc)
        out.append((15 * cgc - 10 * cgc1 + c1gc1 + cgc2) / h**7)
    return out


def optimal_cost(h, points, start=None, end=None, *, derivatives: int = 1, groups=None):
    """J*(h) and its exact gradient (and Hessian) with respect to the segment durations.

    Args:
        h: segment durations (n-1,), seconds, > 0.
        points: via points (n, d) (or (n,) for one axis).
        start, end: ``None`` (rest) or (velocity, acceleration) pairs at the ends.
        derivatives: 0 → J; 1 → (J, g); 2 → (J, g, H) with the exact Hessian by
            implicit differentiation of the MJTF optimality conditions.
        groups: ``None``, or durations grouped into k variables: an (n-1,) array of
            integer labels 0…k-1 (duration i belongs to group groups[i]) or an (n-1, k)
            matrix Q (h = h₀ + Q·x). Then g is Qᵀ∇J* (k,) and H is Qᵀ∇²J*Q (k, k): the
            derivatives with respect to x, e.g. one time scale per primitive or one
            variable per transition.

    Cost: J and g are one banded MJTF solve and O(n·d) more (the gradient is the
    envelope-theorem partial derivative of each segment's cost at fixed states, so it is
    free after the solve); H is one banded solve with d·k right-hand sides, O(n·d·k)
    (k = n-1 without groups: O(n²·d), use groups or `hessian_product` at scale).
    Units: J in unit²/s⁵, g in unit²/s⁶, H in unit²/s⁷ (per unit of x for groups).

    Raises:
        InputError: bad input, named with its index and value (as in `mjtf`).
    """
    pts, h, start, end = _cost_input(h, points, start, end)
    if derivatives not in (0, 1, 2):
        raise InputError("derivative order out of range", name="derivatives",
                         value=derivatives, valid="0, 1 or 2")
    if groups is None:
        return _optimal_cost(h, pts, start, end, derivatives)
    q = _group_matrix(groups, h.size)
    if derivatives == 0:
        return _optimal_cost(h, pts, start, end, 0)
    z = solve_states(h, pts, start, end)
    y = normalized_states(h, z)
    terms = segment_cost_terms(h, y, derivatives)
    cost, grad = float(terms[0].sum()), q.T @ terms[1]
    if derivatives == 1:
        return cost, grad
    return cost, grad, q.T @ _hessian_apply(h, y, terms[2], q)


def hessian_product(h, points, start=None, end=None, *, vectors):
    """∇²J*(h) @ vectors in O(n·d·k) (one banded solve with d·k right-hand sides).

    Args:
        h, points, start, end: as in `optimal_cost`.
        vectors: (n-1,) or (n-1, k) directions in duration space, seconds.

    Returns:
        (J, g, Hv): J* (unit²/s⁵), ∇J* (n-1,) and ∇²J*·vectors with the shape of
        ``vectors`` (unit²/s⁷ per second of direction).
    """
    pts, h, start, end = _cost_input(h, points, start, end)
    v = float_array(vectors, "vectors")
    one = v.ndim == 1
    v2 = v[:, None] if one else v
    if v2.ndim != 2 or v2.shape[0] != h.size:
        raise InputError("need one row per segment", name="vectors", value=v.shape,
                         valid=f"shape ({h.size},) or ({h.size}, k)")
    _validate.finite(v2, "vectors")
    z = solve_states(h, pts, start, end)
    y = normalized_states(h, z)
    terms = segment_cost_terms(h, y, 2)
    hv = _hessian_apply(h, y, terms[2], v2)
    return float(terms[0].sum()), terms[1], hv[:, 0] if one else hv


def _cost_input(h, points, start, end):
    pts = _validate.points_array(points)
    n, d = pts.shape
    try:
        h = np.asarray(h, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"not numeric: {exc}", name="h") from None
    if h.shape != (n - 1,):
        raise InputError("need one duration per segment", name="h", value=h.shape,
                         valid=f"shape ({n - 1},)")
    _validate.finite(h, "h")
    if np.any(h <= 0):
        i = int(np.argmax(h <= 0))
        raise InputError("durations must be positive", name="h", index=i, value=h[i],
                         valid="> 0 s")
    return (pts, h, _validate.boundary(start, d, "start"),
            _validate.boundary(end, d, "end"))


def _group_matrix(groups, m: int) -> np.ndarray:
    """(m, k) matrix Q from integer labels (m,) or a given (m, k) matrix."""
    try:
        g = np.asarray(groups)
    except (TypeError, ValueError):
        raise InputError("not an array", name="groups", value=groups) from None
    if g.ndim == 1:
        if g.shape != (m,) or not np.issubdtype(g.dtype, np.integer) or np.any(g < 0):
            raise InputError("labels must be m non-negative integers", name="groups",
                             value=g.shape, valid=f"shape ({m},), integers >= 0")
        q = np.zeros((m, int(g.max()) + 1))
        q[np.arange(m), g] = 1.0
        return q
    if g.ndim != 2 or g.shape[0] != m:
        raise InputError("need one row per segment", name="groups", value=g.shape,
                         valid=f"shape ({m},) labels or ({m}, k)")
    q = g.astype(float)
    _validate.finite(q, "groups")
    return q


def _optimal_cost(h, points, start, end, derivatives=1):
    """`optimal_cost` on validated input (the MJTO solvers' inner loop)."""
    h = np.asarray(h, dtype=float)
    z = solve_states(h, points, start, end)
    y = normalized_states(h, z)  # (6, m, d)
    terms = segment_cost_terms(h, y, min(derivatives, 2))
    cost = float(terms[0].sum())
    if derivatives == 0:
        return cost
    if derivatives == 1:
        return cost, terms[1]
    return cost, terms[1], _hessian(h, y, terms[2])


#: `mixed_terms` = (_MIXED_C·c + _MIXED_C1·c¹) scaled by powers of h: HERMITEᵀ G over the
#: jerk rows, with the (e_j − 5) factor folded in.
_MIXED_C = (basis.STATE_POWER - 5.0)[:, None] * (_JERK_ROWS.T @ _JERK_GRAM)
_MIXED_C1 = _JERK_ROWS.T @ _JERK_GRAM


def mixed_terms(h: np.ndarray, y: np.ndarray) -> np.ndarray:
    """F_zh: ∂(∂J_i/∂h_i)/∂z_j at fixed states, shape (6, m, d) for the six end states.

    ∂J_i'/∂z_j = h^(e_j − 6) HERMITE[:, j]ᵀ ((e_j − 5) G c + G c¹) over the jerk rows.
    """
    e = basis.STATE_POWER.astype(float)
    flat = y.reshape(6, -1)
    c = _JERK_ROWS @ flat  # the jerk coefficients first, as in `segment_cost_terms`
    c1 = _JERK_ROWS_E @ flat
    mixed = (_MIXED_C @ c + _MIXED_C1 @ c1).reshape(y.shape)
    mixed *= (h[None, :] ** (e[:, None] - 6.0))[:, :, None]
    return mixed


def _hessian(h: np.ndarray, y: np.ndarray, f_hh: np.ndarray) -> np.ndarray:
    """∇²J*(h) = F_hh − F_hz F_zz⁻¹ F_zh (implicit differentiation; F = Σ J_i(z, h))."""
    return _hessian_apply(h, y, f_hh, np.eye(h.size))


def _hessian_apply(h, y, f_hh, vectors: np.ndarray) -> np.ndarray:
    """∇²J*(h) @ vectors, (m, k), in O(n·d·k): one banded solve with d·k right-hand sides."""
    m, d = h.size, y.shape[2]
    n = m + 1
    k = vectors.shape[1]
    out = f_hh[:, None] * vectors
    if n <= 2:
        return out
    mixed = mixed_terms(h, y)  # (6, m, d)
    free = np.zeros((n, 3), dtype=bool)
    free[1:-1, 1:] = True
    flat = np.flatnonzero(free.ravel())
    index = -np.ones(3 * n, dtype=int)
    index[flat] = np.arange(flat.size)
    seg = np.arange(m)
    # F_zh @ vectors: row (state) of segment i's end state j gets mixed[j, i]·v_i.
    rhs = np.zeros((flat.size, d, k))
    rows_of = []
    for j in range(6):
        rows = index[3 * (seg + j // 3) + j % 3]
        ok = rows >= 0
        rows_of.append((rows, ok))
        np.add.at(rhs, rows[ok], mixed[j, ok, :, None] * vectors[ok, None, :])
    diag, off = state_hessian_blocks(h)
    ab = banded_subset(diag, off, flat)
    sol = solveh_banded(ab, rhs.reshape(flat.size, d * k), lower=False,
                        check_finite=False).reshape(flat.size, d, k)
    # F_hz @ sol: segment i collects Σ_j mixed[j, i]·sol[row of (i, j)].
    for j, (rows, ok) in enumerate(rows_of):
        out[ok] -= np.einsum("md,mdk->mk", mixed[j, ok], sol[rows[ok]])
    return out


# ------------------------------------------------------------------------ API
class MjtoStallWarning(UserWarning):
    """MJTO stopped where it could not certify optimality (``info.success`` is False).

    Raised as a warning, not an error: the trajectory is valid (it passes through the via
    points in the total duration) and is the cheapest the solver found, but its via times
    are not certified optimal — typically via times clustered so tightly that ∂J*/∂h
    has no correct digits left. ``info.status`` starts with ``"stalled"``.
    """


@dataclass(frozen=True)
class _Problem:
    """Validated MJTO data: via points (n, d), end conditions, T and h_min (seconds)."""

    points: np.ndarray
    start: tuple
    end: tuple
    duration: float
    h_min: float

    def cost(self, h, derivatives=1):
        return _optimal_cost(h, self.points, self.start, self.end, derivatives)

    @property
    def ends_move(self) -> bool:
        return any(np.any(x != 0) for x in self.start + self.end)


@dataclass
class _Outcome:
    h: np.ndarray
    status: str
    success: bool
    iterations: int
    history: list
    program: object = None
    result: object = None
    stalled: bool = False
    joined: bool = False


#: Smallest minimum segment duration accepted, as a fraction of the mean segment duration
#: (the default): the gradient with respect to a segment r times shorter than its
#: neighbours loses precision like ε/r³ (tests/mj/test_gradient.py, against exact
#: arithmetic: 1e-6 kept at r = 1e-3, 1e-3 lost at 1e-4), and MJTF's states like ε/r².
MIN_FRACTION_FLOOR = DEFAULT_MIN_FRACTION

STARTS = ("auto", "best", "all", "given")


def mjto(points, duration, *, start=None, end=None, times=None, min_duration=None,
         method: str = "banded", starts: str = "auto", tolerance: float = 1e-9,
         max_iterations: int = 2000) -> Trajectory:
    """Minimum-jerk trajectory through ``points`` with optimized via times (MJTO).

    Args:
        points: via points, shape (n, d) (or (n,)), any unit.
        duration: total duration T, seconds (fixed).
        start, end: ``None`` (rest) or a ``(velocity, acceleration)`` pair of length-d
            arrays.
        times: optional via times to start from, shape (n,), from 0 to T (e.g. a
            recording's own times); one of the starting guesses (see ``starts``).
        min_duration: smallest segment duration, seconds (default 1e-3 of the mean;
            at least `MIN_FRACTION_FLOOR` of the mean).
        method: ``"banded"`` (default: damped Newton on the durations whose step is one
            banded Cholesky solve of the joint state/duration system, O(n) per
            iteration; `planner.mj._structured`), ``"snopt"`` / ``"ipopt"`` (the
            `MathematicalProgram` NLP, `build_mjto_program`, with the exact gradient;
            should the solver stop short of optimality the dense exact-Hessian Newton
            method continues, ``info.method`` says ``"snopt+newton"``), ``"newton"``
            (dense exact-Hessian Newton, O(n³) per iteration) or ``"scp"`` (the seed's
            alternation, a slow reference).
        starts: the global strategy. Starting guesses are uniform times, distance-
            proportional times (Eq. 3.8), the 1-D minimum-jerk time law applied to each
            point's share of the path length (with the end speeds when the ends move)
            and ``times`` if given. ``"auto"``: from every guess when an end
            velocity or acceleration is non-zero (J*(h) then has strict local minima),
            else from the cheapest; ``"best"``: from the cheapest only; ``"all"``: from
            every guess; ``"given"``: from ``times`` only (a warm start: one local
            solve, no other guess is evaluated). The cheapest result wins; a result
            costlier than a guess not yet run also runs that guess.
        tolerance: optimality tolerance on the gradient of log J* (dimensionless).
        max_iterations: iteration limit per start.

    Returns:
        The trajectory (breaks = optimized via times from 0 to T); ``info`` is an
        `MjtoInfo`. ``info.success`` is True only when optimality is certified (see
        `MjtoInfo`); otherwise a `MjtoStallWarning` is issued and ``info.status`` starts
        with ``"stalled"``.

    Raises:
        InputError: bad input (see `mjtf`), min_duration out of range, unknown method.
        SolverError: the solver failed (iteration limit; the error carries the program
            and result for SNOPT/IPOPT).
    """
    pts = _validate.points_array(points)
    n, d = pts.shape
    duration = _validate.positive(duration, "duration")
    m = n - 1
    mean = duration / m
    h_min = mean * DEFAULT_MIN_FRACTION if min_duration is None else \
        _validate.positive(min_duration, "min_duration")
    if h_min * m >= duration:
        raise InputError("the minimum segment duration leaves no freedom",
                         name="min_duration", value=h_min,
                         valid=f"< duration/(n-1) = {mean:.9g} s")
    if h_min < MIN_FRACTION_FLOOR * mean * (1 - 1e-12):
        raise InputError(
            "below this fraction of the mean segment duration J* and its gradient lose "
            "their digits", name="min_duration", value=h_min,
            valid=f">= {MIN_FRACTION_FLOOR:g} × duration/(n-1) = "
                  f"{MIN_FRACTION_FLOOR * mean:.9g} s")
    if method not in METHODS:
        raise InputError("unknown method", name="method", value=method,
                         valid=", ".join(repr(x) for x in METHODS))
    if starts not in STARTS:
        raise InputError("unknown global strategy", name="starts", value=starts,
                         valid=", ".join(repr(x) for x in STARTS))
    start_state = _validate.boundary(start, d, "start")
    end_state = _validate.boundary(end, d, "end")
    # The optimal times do not depend on the positions' unit: solve in units of the
    # points' extent (J* scales by its square), so that 1e300 or 1e-300 neither overflows
    # nor underflows, and report costs in the caller's units.
    scale = float(np.max(np.abs(pts - pts[0]))) or 1.0
    problem = _Problem((pts - pts[0]) / scale, tuple(x / scale for x in start_state),
                       tuple(x / scale for x in end_state), duration, h_min)
    square = scale * scale
    given = None
    if times is not None:
        t0 = _validate.times_array(times, n, "times")
        if abs(t0[0]) > 1e-12 * duration or abs(t0[-1] - duration) > 1e-9 * duration:
            raise InputError("the initial guess must run from 0 to the duration",
                             name="times", value=np.array([t0[0], t0[-1]]),
                             valid=f"times[0] = 0, times[-1] = {duration:.9g}")
        given = np.diff(t0)
    elif starts == "given":
        raise InputError("starts='given' needs times", name="times", value=None)
    began = time.perf_counter()
    guesses = initial_guesses(problem, given, only_given=starts == "given")
    order = sorted(range(len(guesses)), key=lambda i: guesses[i][2])
    if starts == "given":
        run = [0]
    elif m == 1:
        run = [order[0]]
    elif starts == "all" or (starts == "auto" and problem.ends_move):
        run = order
    else:
        run = [order[0]]
    used = method
    outcomes = {}
    with _single_blas_thread():
        queue = list(run)
        while queue:
            i = queue.pop(0)
            name, h0, c0 = guesses[i]
            if m == 1:
                out = _Outcome(np.array([duration]), "single segment: nothing to optimize",
                               True, 0, [c0])
            elif c0 <= 0.0:
                out = _Outcome(h0, "J* = 0 at the start: the global minimum", True, 0, [c0])
            else:
                known = [(o.h, c) for o, c, _ in outcomes.values() if o.success
                         and not o.joined]
                out, used = _solve_from(problem, h0, c0, method, tolerance, max_iterations,
                                        known)
            outcomes[i] = (out, problem.cost(out.h, derivatives=0), used)
            if not queue and m > 1 and starts != "given":
                # A cheap check: the result must be no costlier than any guess.
                best_cost = min(c for _, c, _ in outcomes.values())
                queue = [j for j in order if j not in outcomes
                         and guesses[j][2] < best_cost * (1 - 1e-12)][:1]
        best = min(outcomes, key=lambda i: outcomes[i][1])
        out, cost, used = outcomes[best]
        z = solve_states(out.h, pts, start_state, end_state)
        final = _structured.evaluate(problem, out.h, 2)  # in units of the extent
        grad = final.grad
        spread = _gradient_spread(grad, out.h, h_min)
        if m == 1 or cost <= 0.0:
            predicted, certified = 0.0, True
        else:
            predicted, certified = _certify(problem, out.h, final)
    elapsed = time.perf_counter() - began
    status = out.status
    success = bool(out.success and certified)
    if len(outcomes) > 1:
        status += f" (best of {len(outcomes)} starts: {guesses[best][0]})"
    if not success:
        if not out.stalled and not out.success:
            raise SolverError(f"MJTO ({used}) did not converge: {out.status}",
                              program=out.program, result=out.result)
        status = (f"stalled: {status}; optimality not certified (gradient spread "
                  f"{spread:.1e} > {GRADIENT_SPREAD_TOLERANCE:g} and predicted decrease "
                  f"{predicted:.1e} > {PREDICTED_DECREASE_TOLERANCE:g} relative)")
        warnings.warn(f"MJTO ({used}) {status}", MjtoStallWarning, stacklevel=2)
    info = MjtoInfo(
        method=used, status=status, success=success, iterations=out.iterations,
        cost_history=np.asarray(out.history, dtype=float) * square,
        initial_cost=guesses[run[0]][2] * square, cost=final.cost * square,
        durations=out.h, gradient=grad * square, gradient_spread=spread,
        solve_time=elapsed, program=out.program, result=out.result,
        predicted_decrease=predicted, starts=tuple(guesses[i][0] for i in outcomes),
        start_costs=np.array([outcomes[i][1] for i in outcomes]) * square,
        problem=_Problem(pts, start_state, end_state, duration, h_min), scale=scale,
    )
    breaks = np.concatenate([[0.0], np.cumsum(out.h)])
    breaks[-1] = duration
    traj = trajectory_from_states(breaks, z, used)
    return Trajectory(traj.breaks, traj.coefficients, info)


def _solve_from(problem, h0, c0, method, tolerance, max_iterations, known=()):
    """One local solve from durations h0 (cost c0): (outcome, method label). ``known``:
    optima [(h, J*)] of earlier starts that the banded method's descent may join."""
    if method == "banded":
        res = _structured.solve(problem, h0, tolerance, max_iterations, known=known)
        return _Outcome(res.h, res.status, res.converged or res.stalled or res.joined,
                        res.iterations, res.history, stalled=res.stalled,
                        joined=res.joined), "banded"
    if method == "newton":
        return _solve_newton(problem, h0, tolerance, max_iterations), "newton"
    if method == "scp":
        return _solve_scp(problem, h0, tolerance, max_iterations), "scp"
    out = _solve_nlp(problem, h0, method, tolerance, max_iterations)
    if _certify(problem, out.h)[1]:
        return out, method
    # Continue from the NLP's point unless it ended above the initial guess (IPOPT can
    # stop at its iteration limit far from where it started).
    h_start = out.h if problem.cost(out.h, derivatives=0) <= c0 else h0
    finish = _solve_newton(problem, h_start, tolerance, max_iterations)
    return _Outcome(finish.h, f"{method.upper()}: {out.status}; Newton: {finish.status}",
                    finish.success, out.iterations + finish.iterations,
                    out.history + finish.history, out.program, out.result,
                    finish.stalled), f"{method}+newton"


@contextmanager
def _single_blas_thread():
    """BLAS at one thread around the many small dense calls (OpenBLAS at 2 threads made
    small `eigh`/solve calls take 12–15 ms instead of 0.18 ms, intermittently). The
    controller is made once: `threadpool_limits` alone rescans the loaded libraries at
    every call (0.7 ms)."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER.append(ThreadpoolController())
    with _CONTROLLER[0].limit(limits=1, user_api="blas"):
        yield


_CONTROLLER = []


#: Certified optimal when the Newton model on Σh = T (exact Hessian, positive definite)
#: predicts a relative decrease of J* below this, even where ∂J*/∂h is too imprecise for
#: the gradient-spread test (via points on a nearly flat stretch, n ≳ 200).
PREDICTED_DECREASE_TOLERANCE = MJTO_PREDICTED_DECREASE


def _certify(problem: _Problem, h, point=None):
    """(predicted relative decrease, certified) at durations h.

    Certified when first-order optimality holds to `GRADIENT_SPREAD_TOLERANCE` (equal free
    gradient components, durations at the bound with a gradient no lower), or when the
    damped-to-nothing Newton model of J* on Σh = T is positive definite and predicts a
    relative decrease below `PREDICTED_DECREASE_TOLERANCE`. ``point``: h evaluated by
    `_structured.evaluate(problem, h, 2)` if at hand.
    """
    predicted = _structured.predicted_decrease(problem, h, point)
    if (_gradient_spread(point.grad, point.h, problem.h_min) <= GRADIENT_SPREAD_TOLERANCE
            if point is not None else _kkt_holds(problem, h)):
        return predicted, True
    return predicted, bool(predicted <= PREDICTED_DECREASE_TOLERANCE)


def _gradient_spread(grad, h, h_min) -> float:
    """max |g_i − ḡ| / |ḡ| over durations off their bound (0 at an MJTO optimum).

    A duration within 1 % of h_min whose gradient is above the free ones' (it would
    shrink further) counts as at its bound: the softmax of the Newton methods approaches
    the bound only asymptotically.
    """
    free = _free(grad, h, h_min)
    if free.sum() < 2:
        return 0.0
    g = grad[free]
    mean = g.mean()
    return float(np.max(np.abs(g - mean)) / max(abs(mean), 1e-300))


def _free(grad, h, h_min):
    near = h <= h_min * (1 + BOUND_SLACK)
    free = ~near
    if free.any() and near.any():
        mu = grad[free].mean()
        free |= near & (grad < mu - GRADIENT_SPREAD_TOLERANCE * abs(mu))
    return free


#: Durations within this fraction above h_min may be at their bound (see `_free`).
BOUND_SLACK = 1e-2


def _kkt_holds(problem: _Problem, h) -> bool:
    """First-order optimality of J* at h: equal free gradient components, and the
    durations at their minimum with a gradient no lower than the free ones'."""
    _, grad = problem.cost(h)
    return _gradient_spread(grad, h, problem.h_min) <= GRADIENT_SPREAD_TOLERANCE


def initial_guesses(problem: _Problem, given=None, *, only_given=False):
    """Starting durations [(name, h, J*)]: the given ones, uniform, distance-proportional
    (Eq. 3.8), and the 1-D minimum-jerk time law (with the end speeds when they move).


    Each is raised to h_min and rescaled to sum to T. Costs one MJTF solve per guess.
    """
    m = problem.points.shape[0] - 1
    raw = []
    if given is not None:
        raw.append(("times", given))
    if only_given:
        return _lifted(problem, raw)
    raw.append(("uniform", np.full(m, problem.duration / m)))
    dist = np.linalg.norm(np.diff(problem.points, axis=0), axis=1)
    if np.all(dist > 1e-12 * max(float(np.max(np.abs(problem.points))), 1.0)):
        raw.append(("chord", problem.duration * dist / dist.sum()))
    if dist.sum() > 0 and m > 1:
        # With moving ends the rest-to-rest law is left out: on planted cases (n = 50,
        # 40 seeds) it led to a local minimum 25–240× above the optimum every time,
        # while the law with the end speeds never did (chord 4, uniform 1 of 40).
        raw.append(("time law with end speeds", _time_law(dist, problem, speeds=True))
                   if problem.ends_move else
                   ("time law", _time_law(dist, problem, speeds=False)))
    return _lifted(problem, raw)


def _lifted(problem: _Problem, raw):
    """[(name, h, J*)] with each h lifted to h ≥ h_min, Σh = T."""
    m = problem.points.shape[0] - 1
    out = []
    spare = problem.duration - m * problem.h_min
    for name, h in raw:
        share = np.maximum(np.asarray(h, dtype=float), problem.h_min)
        h = problem.h_min + spare * share / share.sum()
        out.append((name, h, problem.cost(h, derivatives=0)))
    return out


#: Largest normalized end speed and acceleration of the time-law guess (`_time_law`).
LAW_SPEED = 3.0
LAW_ACCELERATION = 6.0


def _time_law(dist, problem: _Problem, *, speeds: bool):
    """Durations from each point's share of the path length through the 1-D minimum-jerk
    law s(τ) (rest to rest: 10τ³ − 15τ⁴ + 6τ⁵; with ``speeds`` the quintic with the end
    speeds and tangential accelerations projected on the first/last chord)."""
    total = dist.sum()
    share = np.concatenate([[0.0], np.cumsum(dist)]) / total
    tau = np.linspace(0.0, 1.0, 64 * dist.size + 1025)
    if speeds:
        scale = problem.duration / total
        first = (problem.points[1] - problem.points[0]) / max(dist[0], 1e-300)
        last = (problem.points[-1] - problem.points[-2]) / max(dist[-1], 1e-300)
        (v0, a0), (vf, af) = problem.start, problem.end
        # The law's end terms in normalized units (path share over τ = t/T). Kept in a
        # range where the quintic is nearly monotone: an end velocity against the first
        # (last) chord, or an acceleration far beyond the rest-to-rest law's (peak
        # 5.8), makes it run backwards and, once made monotone, stand still for much of
        # the motion (random walk n = 10,000 over 2,500 s, N(0, 1) end accelerations:
        # normalized ±400, the first segment got 9,000× the mean duration).
        v0n, vfn = (float(np.clip(x, 0.0, LAW_SPEED)) for x in
                    (v0 @ first * scale, vf @ last * scale))
        a0n, afn = (float(np.clip(x, -LAW_ACCELERATION, LAW_ACCELERATION)) for x in
                    (a0 @ first * scale * problem.duration,
                     af @ last * scale * problem.duration))
        law = point_to_point_1d(v0n, a0n, vfn, afn, tau)
        law = np.maximum.accumulate(law)
    else:
        law = tau**3 * (10 - 15 * tau + 6 * tau**2)
    times = np.interp(share, law, tau, left=0.0, right=1.0)
    return problem.duration * np.diff(times)


def point_to_point_1d(v0, a0, vf, af, tau):
    """The normalized quintic from 0 to 1 on τ ∈ [0, 1] with end velocities and
    accelerations (in normalized units), evaluated at τ."""
    y = np.array([0.0, v0, a0, 1.0, vf, af])
    c = basis.HERMITE @ y
    return np.polyval(c[::-1], tau)


# ------------------------------------------------------------ NLP (SNOPT/IPOPT)
@dataclass(frozen=True)
class MjtoProgram:
    """The MJTO nonlinear program over u = log(h / unit) and what is needed to read it.

    Attributes:
        program: the `MathematicalProgram`.
        log_durations: decision variables u (n-1,).
        unit: the time unit (T/(n-1), seconds): h = unit·exp(u).
        history: J* at every cost evaluation, appended to as the program is solved.
    """

    program: object
    log_durations: np.ndarray
    unit: float
    history: list

    def initial_guess(self, h) -> np.ndarray:
        """Decision-variable values u = log(h/unit) of durations h (seconds)."""
        return np.log(np.asarray(h, dtype=float) / self.unit)


def build_mjto_program(problem: _Problem) -> MjtoProgram:
    """The NLP: min log J*(h) s.t. Σ h = T, h ≥ h_min, with h = unit·exp(u).

    The cost is a Python function that returns J* with its exact gradient (envelope
    theorem) as an `AutoDiffXd`, so SNOPT/IPOPT see exact first derivatives. log J* and
    log durations make the problem scale-free.
    """
    from pydrake.autodiffutils import AutoDiffXd, ExtractGradient, ExtractValue
    from pydrake.solvers import MathematicalProgram

    m = problem.points.shape[0] - 1
    unit = problem.duration / m
    history = []

    def log_cost(u):
        if u.dtype == object:
            values, du = ExtractValue(u).reshape(-1), ExtractGradient(u)
        else:
            values, du = np.asarray(u, dtype=float), None
        h = np.exp(values) * unit
        cost, grad = problem.cost(h)
        history.append(cost)
        if du is None:
            return np.log(cost)
        return AutoDiffXd(np.log(cost), (grad * h / cost) @ du)

    prog = MathematicalProgram()
    u = prog.NewContinuousVariables(m, "log_duration")
    def total(u):
        if u.dtype == object:
            values, du = ExtractValue(u).reshape(-1), ExtractGradient(u)
            e = np.exp(values)
            return np.array([AutoDiffXd(e.sum(), e @ du)])
        return np.array([np.exp(np.asarray(u, dtype=float)).sum()])

    prog.AddCost(log_cost, vars=u).evaluator().set_description("log of J*(h)")
    # Σ exp(u) = m, with its exact gradient (a symbolic sum takes 15 s to build at
    # n = 10,000).
    prog.AddConstraint(total, [float(m)], [float(m)], u).evaluator() \
        .set_description("durations sum to the total duration")
    prog.AddBoundingBoxConstraint(np.log(problem.h_min / unit),
                                  np.log(problem.duration / unit), u).evaluator() \
        .set_description("minimum segment duration")
    return MjtoProgram(prog, u, unit, history)


def _solve_nlp(problem: _Problem, h0, method, tolerance, max_iterations) -> _Outcome:
    from pydrake.solvers import IpoptSolver, SnoptSolver, SolverOptions

    built = build_mjto_program(problem)
    options = SolverOptions()
    if method == "snopt":
        solver = SnoptSolver()
        sid = solver.solver_id()
        options.SetOption(sid, "Major optimality tolerance", tolerance)
        options.SetOption(sid, "Major feasibility tolerance", 1e-12)
        limit = min(max_iterations, SNOPT_ITERATION_LIMIT)
        options.SetOption(sid, "Major iterations limit", limit)
        options.SetOption(sid, "Iterations limit", 50 * limit)
    else:
        solver = IpoptSolver()
        sid = solver.solver_id()
        options.SetOption(sid, "tol", tolerance)
        options.SetOption(sid, "max_iter", min(max_iterations, IPOPT_ITERATION_LIMIT))
        options.SetOption(sid, "print_level", 0)
    if not solver.available():  # pragma: no cover - both ship with the drake wheel
        raise SolverError(f"{method} is not available in this drake build")
    # Drake logs a warning when IPOPT stops at its iteration limit; that stop is expected
    # here (the Newton method finishes the solve) and recorded in the returned status.
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.ERROR)
    try:
        result = solver.Solve(built.program, built.initial_guess(h0), options)
    finally:
        drake_log.setLevel(level)
    h = np.exp(result.GetSolution(built.log_durations)) * built.unit
    h *= problem.duration / h.sum()
    status = str(result.get_solution_result()).replace("SolutionResult.", "")
    success = result.is_success() or _kkt_holds(problem, h)
    if success and not result.is_success():
        status += " (first-order optimality holds at working precision)"
    return _Outcome(h, status, success, len(built.history), built.history, built.program,
                    result)


# --------------------------------------------------------- SCP reference (seed)
def _solve_scp(problem: _Problem, h0, tolerance, max_iterations) -> _Outcome:
    """The seed's alternation (Fig. 3.7): MJTF at fixed times, then times at fixed states.

    Each half-step minimizes J exactly over its block, so J never increases; the sweeps
    stop when one lowers J by less than ``tolerance`` (relative).
    """
    h = h0.copy()
    history = [problem.cost(h, derivatives=0)]
    status, success = "iteration limit", False
    it = 0
    while it < max_iterations:
        it += 1
        z = solve_states(h, problem.points, problem.start, problem.end)
        h = _times_at_fixed_states(z, problem.duration, problem.h_min, h)
        history.append(problem.cost(h, derivatives=0))
        if history[-2] - history[-1] <= tolerance * history[-1]:
            status, success = "converged (relative decrease below tolerance)", True
            break
    return _Outcome(h, status, success, it, history)


def _segment_cost_polynomials(z: np.ndarray) -> np.ndarray:
    """q (m, 5) with J_i(h) = Σ_k q[i, k]·h^(k−5) at fixed physical via-point states z.

    The jerk coefficients are c(h) = C0 + h·C1 + h²·C2 (positions, velocities,
    accelerations through the jerk rows of HERMITE), so ½cᵀGc has q_k = ½Σ_{a+b=k} CaᵀGCb.
    """
    hj = _JERK_ROWS
    step = z[0, 1:] - z[0, :-1]
    parts = [
        np.tensordot(hj[:, 3], step, axes=0),
        np.tensordot(hj[:, 1], z[1, :-1], axes=0) + np.tensordot(hj[:, 4], z[1, 1:], axes=0),
        np.tensordot(hj[:, 2], z[2, :-1], axes=0) + np.tensordot(hj[:, 5], z[2, 1:], axes=0),
    ]
    q = np.zeros((step.shape[0], 5))
    for a in range(3):
        ga = np.tensordot(_JERK_GRAM, parts[a], axes=1)
        for b in range(3):
            q[:, a + b] += 0.5 * np.einsum("imd,imd->m", ga, parts[b])
    return q


def _times_at_fixed_states(z, duration, h_min, h_prev):
    """argmin Σ J_i(h_i) s.t. Σ h_i = T, h_i ≥ h_min, with the via-point states z fixed.

    The problem separates: for a multiplier μ ≥ 0 each segment takes the global minimizer
    of J_i(h) + μh on [h_min, T] — among the end points and the real roots of the
    degree-6 polynomial h⁶(J_i'(h) + μ) — and μ is found by bisection so that Σh = T
    (the minimizers shrink as μ grows).
    """
    q = _segment_cost_polynomials(z)
    m = q.shape[0]
    k = np.arange(5)
    # h⁶·J'(h) = Σ_k (k−5) q_k h^k; companion matrices of h⁶J' + μh⁶ (leading coefficient μ).

    def minimizers(mu):
        coeffs = np.zeros((m, 7))  # ascending powers 0..6
        coeffs[:, :5] = (k - 5.0) * q
        coeffs[:, 6] = mu
        cands = [np.full(m, h_min), np.full(m, float(duration))]
        if mu > 0:
            comp = np.zeros((m, 6, 6))
            comp[:, 1:, :-1] = np.eye(5)
            comp[:, :, -1] = -coeffs[:, :6] / mu
            roots = np.linalg.eigvals(comp)
            real = np.where(np.abs(roots.imag) <= 1e-9 * np.abs(roots), roots.real, np.nan)
            real = np.where((real > h_min) & (real < duration), real, np.nan)
            cands.extend(real.T)
        cands = np.stack(cands, axis=1)  # (m, c)
        with np.errstate(invalid="ignore"):
            value = np.einsum("mk,mck->mc", q, cands[:, :, None] ** (k - 5.0)) + mu * cands
        value = np.where(np.isnan(cands), np.inf, value)
        return cands[np.arange(m), np.argmin(value, axis=1)]

    mu_lo, mu_hi = 0.0, 1.0
    while minimizers(mu_hi).sum() > duration:
        mu_lo, mu_hi = mu_hi, mu_hi * 4.0
    for _ in range(100):
        mu = 0.5 * (mu_lo + mu_hi)
        if minimizers(mu).sum() > duration:
            mu_lo = mu
        else:
            mu_hi = mu
        if mu_hi - mu_lo <= 1e-15 * mu_hi:
            break
    h = minimizers(mu_hi)
    return h * duration / h.sum()


# ------------------------------------------------- damped Newton (exact Hessian)
def _solve_newton(problem: _Problem, h0, tolerance, max_iterations) -> _Outcome:
    """Damped, saddle-free Newton on log J* over softmax-parametrized durations.

    h = h_min + (T − m·h_min)·softmax(w): every w is feasible (Σh = T, h ≥ h_min). The
    exact Hessian of J*(h) comes from `optimal_cost(..., derivatives=2)`; directions of
    negative curvature use |eigenvalue| (J* is not convex), with Levenberg–Marquardt
    damping adapted by the ratio of actual to predicted decrease.
    """
    duration, h_min = problem.duration, problem.h_min
    m = h0.size
    spare = duration - m * h_min
    w = np.log(np.maximum(h0 - h_min, 1e-12 * duration) / spare)
    w -= w.mean()

    def durations(w):
        s = np.exp(w - w.max())
        s /= s.sum()
        return s, h_min + spare * s

    s, h = durations(w)
    cost, g, hess = problem.cost(h, derivatives=2)
    history = [cost]
    damping = 1e-6
    status, success = "iteration limit", False
    it = 0
    while it < max_iterations:
        it += 1
        # f = log J*; chain rule through the softmax (dh/dw = spare·(diag s − s sᵀ)).
        gs = g * spare
        gbar = gs @ s
        grad = s * (gs - gbar) / cost
        proj = np.diag(s) - np.outer(s, s)
        hw = spare**2 * proj @ hess @ proj
        hw += (np.diag(s * (gs - gbar)) - np.outer(s * gs, s) - np.outer(s, s * gs)
               + 2 * gbar * np.outer(s, s))
        hw = hw / cost - np.outer(grad, grad)
        lam, vec = np.linalg.eigh(0.5 * (hw + hw.T))
        gv = vec.T @ grad
        curvature = np.abs(lam)
        if np.max(np.abs(grad)) <= tolerance:
            # One last undamped step: near the optimum Newton converges quadratically, so
            # this takes the durations from tolerance-accurate to working precision.
            nonzero = curvature > 1e-12 * max(curvature.max(), 1e-300)
            final = w + vec @ np.where(nonzero, -gv / np.where(nonzero, curvature, 1.0), 0.0)
            s_new, h_new = durations(final)
            if problem.cost(h_new, derivatives=0) <= cost:
                s, h = s_new, h_new
            status, success = "converged (gradient of log J* below tolerance)", True
            break
        accepted = False
        for _ in range(60):
            step_v = -gv / (curvature + damping)
            predicted = -(gv @ step_v + 0.5 * step_v @ (lam * step_v))
            step = vec @ step_v
            s_new, h_new = durations(w + step)
            c_new = problem.cost(h_new, derivatives=0)
            actual = np.log(cost) - np.log(c_new) if c_new > 0 else -np.inf
            if 0 < predicted < 1e-13 and actual > -1e-13:
                # Below the resolution of J* itself: accept a step that shrinks the
                # gradient instead, so Newton still converges to working precision.
                c_new, g_new = problem.cost(h_new, derivatives=1)
                gs_new = g_new * spare
                grad_new = s_new * (gs_new - gs_new @ s_new) / c_new
                if np.max(np.abs(grad_new)) < np.max(np.abs(grad)):
                    accepted = True
                    break
            if actual > 0:
                ratio = actual / predicted if predicted > 0 else 0.0
                damping = damping / 3.0 if ratio > 0.75 else (damping * 2 if ratio < 0.25
                                                              else damping)
                damping = max(damping, 1e-12)
                accepted = True
                break
            damping = max(damping * 10.0, 1e-8)
        if not accepted:
            status, success = "converged (no decrease at working precision)", True
            break
        w = w + step
        w -= w.mean()
        s, h = s_new, h_new
        cost, g, hess = problem.cost(h, derivatives=2)
        history.append(cost)
        if actual <= 1e-15 and np.max(np.abs(step)) <= 1e-10:
            status, success = "converged (no further decrease)", True
            break
    return _Outcome(h, status, success, it, history)
