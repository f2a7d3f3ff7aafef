"""Dense damped Newton for MJTO with the exact Hessian, O(n³) per iteration (the
``"newton"`` method, and the finisher of SNOPT/IPOPT solves)."""

from __future__ import annotations

import numpy as np

from planner.mj.optimal_times.strategy import Outcome, Problem


def solve(problem: Problem, h0, tolerance, max_iterations) -> Outcome:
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
    return Outcome(h, status, success, it, history)
