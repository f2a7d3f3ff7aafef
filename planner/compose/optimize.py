"""The transition optimizer of `planner.compose` (method ``"optimized"``, §4.3).

Minimizes Φ(τ) = Σ_k α_k J_V,k + (1 − α_k) τ_k (Eq. 4.2, `planner.compose.criterion`)
over the log durations of the free (``"optimized"``) transitions: Newton's method with
the exact Hessian, BFGS updates, Levenberg–Marquardt damping and bounds (see
`optimize_transitions`).
"""

from __future__ import annotations

import warnings

import numpy as np

from planner.compose.criterion import Factored, transition_criterion
from planner.errors import SolverError

#: Transition durations stay within this factor of their Eq. 4.3 start when optimized.
OPTIMIZED_RANGE = 100.0

#: Iteration limit of the transition optimization (Newton).
OPTIMIZE_MAX_ITERATIONS = 100


class ComposeStallWarning(UserWarning):
    """The transition optimization stopped where no step decreases its criterion Φ even
    at the largest damping, without meeting its convergence tests (``info["success"]``
    False, ``info["stalled"]`` True, ``info["status"]`` starting with ``"stalled"``).

    A warning, not an error (as `planner.mj.MjtoStallWarning`): the composition is valid
    and its durations the best found, but not certified optimal. The iteration limit
    still raises a `planner.errors.SolverError`.
    """


def _undamped_decrease(h: np.ndarray, g: np.ndarray) -> float:
    """The decrease ½ gᵀH⁻¹g the undamped Newton model predicts, or ∞ where H is not
    positive definite (no convergence can be claimed from it)."""
    try:
        chol = np.linalg.cholesky(h)
    except np.linalg.LinAlgError:
        return np.inf
    return 0.5 * float(g @ np.linalg.solve(chol.T, np.linalg.solve(chol, g)))


def optimize_transitions(tau0, free, durations, points, start, end, tseg, vbar, norm2,
                         alphas, minimum):
    """Eq. 4.2 summed over the transitions, minimized over the log durations u = log τ of
    the ``free`` ones together: Newton's method with the exact Hessian (`planner.compose.criterion`)
    at the start, then BFGS updates of it (a fresh exact Hessian after a refused step or
    a failed curvature condition, and to confirm a stop predicted by an updated model
    unless the gradient is already below 1e-7 Φ: at 60 transitions one exact Hessian
    costs ~4 gradient evaluations), Levenberg–Marquardt damping when the model is not
    positive definite or a step fails, steps
    capped at 2 in log duration (×7.4), and u kept within ±log(OPTIMIZED_RANGE) of its
    Eq. 4.3 start and above log ``minimum`` (variables at a bound with the gradient
    pushing outwards are held)."""
    tau = tau0.copy()
    u = np.log(tau0[free])
    lo = np.maximum(u - np.log(OPTIMIZED_RANGE), np.log(minimum[free]))
    hi = u + np.log(OPTIMIZED_RANGE)
    evaluations = 0

    def fun(u):
        """Φ, its gradient in u, and a function giving its Hessian in u (computed only
        for the points a Newton step is taken from)."""
        nonlocal evaluations
        evaluations += 1
        tau[free] = np.exp(u)
        fac = Factored(durations(tau), points, start, end)
        phi, _, grad, hess_tau = transition_criterion(fac, tseg, vbar, norm2, alphas,
                                                      hessian="lazy")
        tf = tau[free].copy()
        g = (grad * tau)[free]

        cache = []

        def hess():
            if not cache:
                cache.append(hess_tau()[np.ix_(free, free)] * np.outer(tf, tf) + np.diag(g))
            return cache[0]

        return phi, g, hess

    phi, g, hess = fun(u)
    phi0 = phi
    damping = 0.0
    model, refresh, exact, exact_model = None, True, 0, False
    status, success, stalled, it = "iteration limit", False, False, 0
    # Φ is a sum of durations in seconds: converged when the projected gradient of every
    # log duration is below 1e-10 Φ, or Newton's predicted decrease below 1e-15 Φ.
    while it < OPTIMIZE_MAX_ITERATIONS:
        it += 1
        held = ((u <= lo) & (g > 0)) | ((u >= hi) & (g < 0))
        act = ~held
        ga = g[act]
        if ga.size == 0 or np.max(np.abs(ga)) <= 1e-10 * phi:
            status, success = "gradient below tolerance", True
            break
        if refresh:
            model, refresh, exact_model = hess(), False, True
            exact += 1
        ha = model[np.ix_(act, act)]
        scale = float(np.mean(np.abs(np.diag(ha)))) or 1.0
        while True:
            try:
                chol = np.linalg.cholesky(ha + damping * scale * np.eye(ga.size))
                break
            except np.linalg.LinAlgError:
                damping = max(4 * damping, 1e-8)
        step_a = -np.linalg.solve(chol.T, np.linalg.solve(chol, ga))
        decrease = -0.5 * float(ga @ step_a)
        if decrease <= 1e-15 * phi and (damping == 0.0 or _undamped_decrease(ha, ga)
                                        <= 1e-15 * phi):
            # (a damped step predicts little because it is damped: convergence is
            # judged on the undamped model, else the tiny step is tried as any other)
            if exact_model or np.max(np.abs(ga)) <= 1e-7 * phi:
                status, success = "predicted decrease below tolerance", True
                break
            refresh = True  # a BFGS model's prediction: confirm with the exact Hessian
            continue
        step_a *= min(1.0, 2.0 / np.max(np.abs(step_a)))
        step = np.zeros_like(u)
        step[act] = step_a
        u_new = np.clip(u + step, lo, hi)
        phi_new, g_new, hess_new = fun(u_new)
        if phi_new < phi or (phi_new <= phi and np.max(np.abs(g_new)) < np.max(np.abs(g))):
            # BFGS update of the model from the exact Hessian; a fresh exact one when
            # the curvature condition fails or a step is refused.
            s_u, y_g = u_new - u, g_new - g
            sy = float(s_u @ y_g)
            if sy > 1e-12 * np.linalg.norm(s_u) * np.linalg.norm(y_g):
                bs = model @ s_u
                model = model - np.outer(bs, bs) / float(s_u @ bs) + np.outer(y_g, y_g) / sy
                exact_model = False
            else:
                refresh = True
            u, phi, g, hess = u_new, phi_new, g_new, hess_new
            damping = damping / 4 if damping > 1e-8 else 0.0
        else:
            refresh = True
            damping = max(4 * damping, 1e-4)
            if damping > 1e12:
                status, success, stalled = ("stalled: no step decreases the criterion "
                                            "(damping above 1e12)"), False, True
                break
    tau[free] = np.exp(u)
    at_bound = np.flatnonzero((u <= lo) | (u >= hi)).tolist()
    info = {"iterations": it, "evaluations": evaluations, "hessians": exact,
            "status": status,
            "success": success, "criterion": float(phi), "initial_criterion": float(phi0),
            "gradient": g.copy(), "at_bound": at_bound, "stalled": stalled}
    if stalled:
        warnings.warn(f"the transition optimization {status} after {it} iterations "
                      f"(Φ {phi0:.6g} → {phi:.6g} s); the durations are the best found, "
                      "not certified optimal", ComposeStallWarning, stacklevel=2)
    elif not success:
        raise SolverError(f"the transition optimization did not converge in {it} "
                          f"iterations (Φ {phi0:.6g} → {phi:.6g} s)", result=info)
    return tau, info
