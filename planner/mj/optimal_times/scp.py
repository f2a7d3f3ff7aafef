"""The seed's alternation for MJTO (Fig. 3.7), kept as a slow reference: MJTF at fixed
times, then the times at fixed via-point states (a separable problem solved exactly)."""

from __future__ import annotations

import numpy as np

from planner.mj.banded import solve_states
from planner.mj.cost import JERK_GRAM, JERK_ROWS
from planner.mj.optimal_times.strategy import Outcome, Problem


def solve(problem: Problem, h0, tolerance, max_iterations) -> Outcome:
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
    return Outcome(h, status, success, it, history)


def _segment_cost_polynomials(z: np.ndarray) -> np.ndarray:
    """q (m, 5) with J_i(h) = Σ_k q[i, k]·h^(k−5) at fixed physical via-point states z.

    The jerk coefficients are c(h) = C0 + h·C1 + h²·C2 (positions, velocities,
    accelerations through the jerk rows of HERMITE), so ½cᵀGc has q_k = ½Σ_{a+b=k} CaᵀGCb.
    """
    hj = JERK_ROWS
    step = z[0, 1:] - z[0, :-1]
    parts = [
        np.tensordot(hj[:, 3], step, axes=0),
        np.tensordot(hj[:, 1], z[1, :-1], axes=0) + np.tensordot(hj[:, 4], z[1, 1:], axes=0),
        np.tensordot(hj[:, 2], z[2, :-1], axes=0) + np.tensordot(hj[:, 5], z[2, 1:], axes=0),
    ]
    q = np.zeros((step.shape[0], 5))
    for a in range(3):
        ga = np.tensordot(JERK_GRAM, parts[a], axes=1)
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
