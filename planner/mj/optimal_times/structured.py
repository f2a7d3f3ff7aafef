"""The structured (banded) damped Newton method for MJTO, O(n) per iteration.

The durations are parametrized as h = h_min + (T − m·h_min)·softmax(w), so every w is
feasible (Σh = T, h ≥ h_min). With q = h − h_min, a step δ restricted to the gauge
qᵀδ = 0 changes h by q∘δ to first order, and the quadratic model of J*(h(w + δ)) is

    (q∘(g − ḡ))ᵀδ + ½ δᵀ B δ,    B = D H D + diag(q∘(g − ḡ)),    D = diag(q),

with g = ∇J*, H = ∇²J*, ḡ = Σqᵢgᵢ / Σqᵢ. H is never formed: it is the Schur complement
F_hh − F_hz F_zz⁻¹ F_zh of the MJTF optimality system over the interior states z (the
interior velocities and accelerations, all axes) and the durations. The joint matrix

    M = [[F_zz, F_zh D], [D F_hz, D F_hh D + diag(q∘(g − ḡ)) + λJ·I]]

ordered h₀, z₁, h₁, z₂, …, z_{n−2}, h_{n−2} is banded (half-bandwidth 2d + 2), and its
Schur complement on the durations is B + λJ·I. One banded Cholesky of M therefore both
tests that B + λJ·I is positive definite (Levenberg–Marquardt: raise λ until it is) and,
with two right-hand sides, gives the damped Newton step on qᵀδ = 0 (the second solves
for the multiplier of the gauge). Each iteration is O(n·d³) time and memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.linalg.lapack import dpbsv

from planner.mj import basis
from planner.mj.banded import hard_system, normalized_states, solve_states
from planner.mj.cost import mixed_terms, segment_cost_terms

#: Indices of (v, a) at the start and at the end of a segment in its 6-state order.
_START, _END = (1, 2), (4, 5)


@dataclass
class Point:
    """J* and what the Newton model needs at one set of durations."""

    h: np.ndarray
    y: np.ndarray
    cost: float
    grad: np.ndarray = None
    f_hh: np.ndarray = None
    mixed: np.ndarray = None


def evaluate(problem, h, derivatives: int) -> Point:
    """J*(h) (derivatives 0) or J*, ∇J*, F_hh and F_zh (derivatives 2), in O(n·d)."""
    z = _states(h, problem)
    y = normalized_states(h, z)
    point = Point(h, y, float(segment_cost_terms(h, y, 0)[0].sum()))
    return complete(point) if derivatives else point


def _states(h, problem) -> np.ndarray:
    """`solve_states` for hard via points, calling LAPACK's banded Cholesky (dpbsv)
    directly: scipy's wrapper costs a third of the solve at n = 100."""
    z, ab, rhs = hard_system(h, problem.points, problem.start, problem.end)
    if ab is None:
        return z
    _, sol, info = dpbsv(ab, rhs, overwrite_ab=1, overwrite_b=1)
    if info != 0:  # pragma: no cover - the MJTF Hessian is positive definite
        return solve_states(h, problem.points, problem.start, problem.end)
    q, d = problem.points.shape[0] - 2, problem.points.shape[1]
    sol = sol.reshape(q, 2, d)
    z[1, 1:-1] = sol[:, 0]
    z[2, 1:-1] = sol[:, 1]
    return z


def complete(point: Point) -> Point:
    """Adds ∇J*, F_hh and F_zh to a point evaluated without derivatives."""
    if point.grad is None:
        _, point.grad, point.f_hh = segment_cost_terms(point.h, point.y, 2)
        point.mixed = mixed_terms(point.h, point.y)
    return point


@lru_cache(maxsize=16)
def _layout(n: int, d: int):
    """Where the entries of the joint banded matrix M go, for n via points in d axes.

    The order h₀, z₁, h₁, …, z_{n−2}, h_{n−2} repeats with period 2d + 1, so each kind of
    entry (F_zz[a, b] of segment-local states a ≤ b and one axis, or F_zh[a] of one axis)
    fills one row of the upper band storage at evenly spaced columns. Returns (size,
    bandwidth, hpos, entries) with entries a list of (kind, a, b, axis, band_row,
    first_column, first_segment, last_segment + 1).
    """
    m = n - 1
    block = 2 * d + 1
    size = m * block - 2 * d
    bandwidth = 2 * d + 2 if n > 2 else 0
    hpos = np.arange(m) * block

    def zpos(point, j, axis):  # j: segment-local state 1, 2 (start) or 4, 5 (end)
        return (point - 1) * block + 1 + 2 * axis + (j % 3) - 1

    def segments(*js):  # segments whose states js all sit at interior points
        lo = max(1 - j // 3 for j in js)
        hi = min(n - 2 - j // 3 for j in js) + 1
        return max(lo, 0), min(hi, m)

    entries = []
    pairs = [(1, 1), (1, 2), (2, 2), (4, 4), (4, 5), (5, 5), (1, 4), (1, 5), (2, 4),
             (2, 5)]
    for axis in range(d):
        for ja, jb in pairs:
            lo, hi = segments(ja, jb)
            if lo >= hi:
                continue
            r, c = zpos(lo + ja // 3, ja, axis), zpos(lo + jb // 3, jb, axis)
            r, c = min(r, c), max(r, c)
            entries.append(("zz", ja, jb, axis, bandwidth + r - c, c, lo, hi))
        for j in _START + _END:
            lo, hi = segments(j)
            if lo >= hi:
                continue
            r, c = zpos(lo + j // 3, j, axis), hpos[lo]
            r, c = min(r, c), max(r, c)
            entries.append(("zh", j, None, axis, bandwidth + r - c, c, lo, hi))
    # The same as flat indices: value k of the stacked values (zz pairs (10, m), then
    # F_zh (4, m, d)) goes to ab.flat[target[k]] (several values may share a target).
    pair_index = {pair: i for i, pair in enumerate(pairs)}
    source, target = [], []
    for kind, a, b, axis, row, col, lo, hi in entries:
        seg = np.arange(lo, hi)
        if kind == "zz":
            source.append(pair_index[a, b] * m + seg)
        else:
            source.append(10 * m + ((_START + _END).index(a) * m + seg) * d + axis)
        target.append(row * size + col + block * (seg - lo))
    source = np.concatenate(source) if source else np.zeros(0, dtype=int)
    target = np.concatenate(target) if target else np.zeros(0, dtype=int)
    return size, bandwidth, hpos, pairs, source, target


class JointSystem:
    """The banded matrix M at one point, refactored cheaply for each damping λ."""

    def __init__(self, point: Point, q: np.ndarray, gbar: float):
        n, d = point.y.shape[1] + 1, point.y.shape[2]
        size, bw, hpos, pairs, source, target = _layout(n, d)
        self.size, self.bw, self.hpos = size, bw, hpos
        h = point.h
        inv = 1.0 / h
        powers = {-1: inv}
        for k in range(2, 6):
            powers[-k] = powers[-k + 1] * inv
        m = h.size
        values = np.empty(10 * m + 4 * m * d)
        for i, (a, b) in enumerate(pairs):
            values[i * m:(i + 1) * m] = basis.K[a, b] * powers[int(basis.EXPONENT[a, b])]
        values[10 * m:] = (point.mixed[list(_START + _END)] * q[None, :, None]).ravel()
        self.ab = np.bincount(target, weights=values[source],
                              minlength=(bw + 1) * size).reshape(bw + 1, size)
        self.base = q * q * point.f_hh + q * (point.grad - gbar)
        self.scale = point.cost

    def solve(self, damping: float, rhs: np.ndarray):
        """Solve M(λ)·x = rhs placed on the durations; None if M(λ) is not PD."""
        ab = self.ab.copy()
        ab[self.bw, self.hpos] += self.base + damping * self.scale
        full = np.zeros((self.size, rhs.shape[1]))
        full[self.hpos] = rhs
        _, x, info = dpbsv(ab, full, overwrite_ab=1, overwrite_b=1)
        if info < 0:  # pragma: no cover - an argument error, a bug
            raise ValueError(f"dpbsv: illegal argument {-info}")
        if info > 0:  # a leading minor is not positive definite
            return None
        return x[self.hpos]


@dataclass
class Outcome:
    h: np.ndarray
    status: str
    converged: bool
    stalled: bool
    iterations: int
    history: list
    joined: bool = False


#: A start's iterate joins a known optimum (h*, J*) — its descent is on the way there,
#: so `solve` stops it — when J* ≤ J ≤ J*·(1 + JOIN_COST) and every duration is within
#: JOIN_DURATION (relative) of h*: Newton converges quadratically from such a point.
JOIN_COST = 1e-4
JOIN_DURATION = 1e-2

#: Fractions of the damped Newton step tried before raising the damping.
BACKTRACK = (1.0, 0.3)

#: Accepted iterations over which J* must fall by 1e-9 (relative), or the method stops
#: as stalled: where ∂J*/∂h has no correct digits the steps still lower J* by rounding-
#: level amounts for dozens of iterations. (A stall that is nonetheless optimal is
#: certified as such by `predicted_decrease` in mjto.)
STAGNATION_WINDOW = 5


def _softmax(w, h_min, spare):
    s = np.exp(w - w.max())
    s /= s.sum()
    return h_min + spare * s


def solve(problem, h0, tolerance: float, max_iterations: int, *,
          max_step: float = 3.0, known=()) -> Outcome:
    """Damped Newton (Levenberg–Marquardt in a trust region) from durations h0.

    Converged when max qᵢ|gᵢ − ḡ|/J* ≤ tolerance (the gradient of log J* in w); stalled
    when no step lowers J* or its gradient at working precision before that. ``known``:
    optima [(h*, J*)] found from other starts; the descent stops as ``joined`` when it
    reaches one of them (see `JOIN_COST`).
    """
    duration, h_min = problem.duration, problem.h_min
    m = h0.size
    spare = duration - m * h_min
    w = np.log(np.maximum(h0 - h_min, 1e-12 * duration) / spare)
    w -= w.max()
    h = _softmax(w, h_min, spare)
    point = evaluate(problem, h, 2)
    history = [point.cost]
    damping = 0.1
    it = 0
    while True:
        q = h - h_min
        gbar = float(q @ point.grad / q.sum())
        resid = q * (point.grad - gbar)
        measure = float(np.max(np.abs(resid)) / point.cost)
        if measure <= tolerance:
            return _finish(problem, w, point, q, gbar, resid, h_min, spare, it, history)
        if it >= max_iterations:
            return Outcome(h, "iteration limit", False, False, it, history)
        it += 1
        system = JointSystem(point, q, gbar)
        accepted = False
        for _ in range(60):
            step = _step(system, damping, resid, q)
            if step is None:
                damping = max(damping * 10.0, 1e-8)
                continue
            delta, gamma = step
            big = np.max(np.abs(delta))
            if big > max_step:
                damping *= 4.0
                continue
            # A step that raises J* is first shortened along its direction (one MJTF
            # solve) before the damping is raised (one more factorization).
            dd = delta @ delta
            for t in BACKTRACK:
                predicted = t * gamma - 0.5 * t * t * (gamma - damping * point.cost * dd)
                w_new = w + t * delta
                w_new -= w_new.max()
                trial = evaluate(problem, _softmax(w_new, h_min, spare), 0)
                actual = point.cost - trial.cost
                if actual > 0:
                    ratio = actual / predicted if predicted > 0 else 0.0
                    if t < 1.0:  # the full step was too long: damp the next more
                        damping *= 4.0
                    elif ratio > 0.9:  # trusted faster: the last iterations converge
                        damping = max(damping / 10.0, 1e-12)  # quadratically
                    elif ratio > 0.75:
                        damping = max(damping / 3.0, 1e-12)
                    elif ratio < 0.25:
                        damping *= 2.0
                    accepted = True
                    break
                if predicted <= 1e-14 * point.cost and actual > -1e-13 * point.cost:
                    # Below the resolution of J*: accept a step that shrinks the gradient.
                    candidate = complete(trial)
                    qc = trial.h - h_min
                    gc = float(qc @ candidate.grad / qc.sum())
                    if (np.max(np.abs(qc * (candidate.grad - gc))) / candidate.cost
                            < measure):
                        accepted = True
                        break
                    return Outcome(h, "stalled (no decrease of J* or of its gradient at "
                                   "working precision)", False, True, it, history)
            if accepted:
                break
            damping = max(damping * 10.0, 1e-8)
        if not accepted:
            return Outcome(h, "stalled (no acceptable step)", False, True, it, history)
        w = w_new
        h = trial.h
        point = complete(trial)
        history.append(point.cost)
        for h_known, c_known in known:
            if (c_known < point.cost <= c_known * (1 + JOIN_COST)
                    and np.max(np.abs(h / h_known - 1)) <= JOIN_DURATION):
                return Outcome(h, "joined the optimum of an earlier start", False, False,
                               it, history, joined=True)
        if (len(history) > STAGNATION_WINDOW and history[-1 - STAGNATION_WINDOW]
                - history[-1] <= 1e-9 * history[-1]):
            return Outcome(h, f"stalled (J* lowered by less than 1e-9 over "
                           f"{STAGNATION_WINDOW} iterations)", False, True, it, history)


def _step(system: JointSystem, damping, resid, q):
    """(δ, γ) with (B + λJ)δ = −q∘(g − ḡ) − μq, qᵀδ = 0, γ = −(q∘(g − ḡ))ᵀδ; or None."""
    x = system.solve(damping, np.column_stack([-resid, q]))
    if x is None:
        return None
    d1, d2 = x[:, 0], x[:, 1]
    denom = q @ d2
    if not denom > 0:
        return None
    delta = d1 - (q @ d1) / denom * d2
    return delta, float(-(resid @ delta))


def _finish(problem, w, point, q, gbar, resid, h_min, spare, it, history) -> Outcome:
    """One undamped Newton step from a tolerance-accurate point: near the optimum Newton
    converges quadratically, so this reaches working precision; kept if no worse."""
    system = JointSystem(point, q, gbar)
    step = _step(system, 0.0, resid, q)
    h = point.h
    if step is not None and np.max(np.abs(step[0])) < 1.0:
        w_new = w + step[0]
        trial = evaluate(problem, _softmax(w_new - w_new.max(), h_min, spare), 0)
        if trial.cost <= point.cost:
            h = trial.h
    return Outcome(h, "converged (gradient of log J* below tolerance)", True, False, it,
                   history)



def predicted_decrease(problem, h, point: Point | None = None) -> float:
    """Relative decrease of J* the (barely damped) Newton model on Σh = T predicts from
    durations h (``point``: h already evaluated with derivatives); ``inf`` when the
    model is not positive definite there."""
    if point is None:
        point = evaluate(problem, np.asarray(h, dtype=float), 2)
    q = point.h - problem.h_min
    gbar = float(q @ point.grad / q.sum())
    resid = q * (point.grad - gbar)
    system = JointSystem(point, q, gbar)
    for damping in (0.0, 1e-12, 1e-9):
        step = _step(system, damping, resid, q)
        if step is not None:
            return max(0.5 * step[1] + 0.5 * damping * point.cost * (step[0] @ step[0]),
                       0.0) / point.cost
    return float("inf")
