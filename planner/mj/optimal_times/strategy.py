"""The MJTO problem, its starting guesses and the certification of a solution.

`Problem` is the validated (and scaled) MJTO data; `Outcome` one local solve's result.
`initial_guesses` gives the starting durations of the global strategy (uniform,
distance-proportional, the 1-D minimum-jerk time law, the caller's times); `certify`
decides whether durations are certified optimal (equal free gradient components,
`GRADIENT_SPREAD_TOLERANCE`, or a positive definite Newton model predicting a relative
decrease below `PREDICTED_DECREASE_TOLERANCE`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.mj import basis
from planner.mj.cost import validated_cost
from planner.mj.optimal_times.structured import predicted_decrease
from planner.tolerances import MJTO_GRADIENT_SPREAD, MJTO_PREDICTED_DECREASE

#: Relative spread of the free gradient components accepted as converged (see
#: `planner.mj.optimal_times`).
GRADIENT_SPREAD_TOLERANCE = MJTO_GRADIENT_SPREAD


@dataclass(frozen=True)
class Problem:
    """Validated MJTO data: via points (n, d), end conditions, T and h_min (seconds)."""

    points: np.ndarray
    start: tuple
    end: tuple
    duration: float
    h_min: float

    def cost(self, h, derivatives=1):
        return validated_cost(h, self.points, self.start, self.end, derivatives)

    @property
    def ends_move(self) -> bool:
        return any(np.any(x != 0) for x in self.start + self.end)


@dataclass
class Outcome:
    """One local solve: durations h, status, success, iterations, cost history, the
    NLP's program and result (SNOPT/IPOPT), and whether it stalled or joined a known
    optimum."""

    h: np.ndarray
    status: str
    success: bool
    iterations: int
    history: list
    program: object = None
    result: object = None
    stalled: bool = False
    joined: bool = False


#: Certified optimal when the Newton model on Σh = T (exact Hessian, positive definite)
#: predicts a relative decrease of J* below this, even where ∂J*/∂h is too imprecise for
#: the gradient-spread test (via points on a nearly flat stretch, n ≳ 200).
PREDICTED_DECREASE_TOLERANCE = MJTO_PREDICTED_DECREASE


def certify(problem: Problem, h, point=None):
    """(predicted relative decrease, certified) at durations h.

    Certified when first-order optimality holds to `GRADIENT_SPREAD_TOLERANCE` (equal free
    gradient components, durations at the bound with a gradient no lower), or when the
    damped-to-nothing Newton model of J* on Σh = T is positive definite and predicts a
    relative decrease below `PREDICTED_DECREASE_TOLERANCE`. ``point``: h evaluated by
    `planner.mj.optimal_times.structured.evaluate(problem, h, 2)` if at hand.
    """
    predicted = predicted_decrease(problem, h, point)
    if (gradient_spread(point.grad, point.h, problem.h_min) <= GRADIENT_SPREAD_TOLERANCE
            if point is not None else kkt_holds(problem, h)):
        return predicted, True
    return predicted, bool(predicted <= PREDICTED_DECREASE_TOLERANCE)


def gradient_spread(grad, h, h_min) -> float:
    """max |g_i − ḡ| / |ḡ| over durations off their bound (0 at an MJTO optimum).

    A duration within 1 % of h_min whose gradient is above the free ones' (it would
    shrink further) counts as at its bound: the softmax of the Newton methods approaches
    the bound only asymptotically.
    """
    free = free_durations(grad, h, h_min)
    if free.sum() < 2:
        return 0.0
    g = grad[free]
    mean = g.mean()
    return float(np.max(np.abs(g - mean)) / max(abs(mean), 1e-300))


def free_durations(grad, h, h_min):
    near = h <= h_min * (1 + BOUND_SLACK)
    free = ~near
    if free.any() and near.any():
        mu = grad[free].mean()
        free |= near & (grad < mu - GRADIENT_SPREAD_TOLERANCE * abs(mu))
    return free


#: Durations within this fraction above h_min may be at their bound (see `free_durations`).
BOUND_SLACK = 1e-2


def kkt_holds(problem: Problem, h) -> bool:
    """First-order optimality of J* at h: equal free gradient components, and the
    durations at their minimum with a gradient no lower than the free ones'."""
    _, grad = problem.cost(h)
    return gradient_spread(grad, h, problem.h_min) <= GRADIENT_SPREAD_TOLERANCE


def initial_guesses(problem: Problem, given=None, *, only_given=False):
    """Starting durations [(name, h, J*)]: the given ones, uniform, distance-proportional
    (Eq. 3.8), and the 1-D minimum-jerk time law (with the end speeds when they move).


    Each is raised to h_min and rescaled to sum to T. Costs one MJTF solve per guess.
    """
    m = problem.points.shape[0] - 1
    raw = []
    if given is not None:
        raw.append(("times", given))
    if only_given:
        return lifted(problem, raw)
    raw.append(("uniform", np.full(m, problem.duration / m)))
    dist = np.linalg.norm(np.diff(problem.points, axis=0), axis=1)
    if np.all(dist > 1e-12 * max(float(np.max(np.abs(problem.points))), 1.0)):
        raw.append(("chord", problem.duration * dist / dist.sum()))
    if dist.sum() > 0 and m > 1:
        # With moving ends the rest-to-rest law is left out: on planted cases (n = 50,
        # 40 seeds) it led to a local minimum 25–240× above the optimum every time,
        # while the law with the end speeds never did (chord 4, uniform 1 of 40).
        raw.append(("time law with end speeds", time_law(dist, problem, speeds=True))
                   if problem.ends_move else
                   ("time law", time_law(dist, problem, speeds=False)))
    return lifted(problem, raw)


def lifted(problem: Problem, raw):
    """[(name, h, J*)] with each h lifted to h ≥ h_min, Σh = T."""
    m = problem.points.shape[0] - 1
    out = []
    spare = problem.duration - m * problem.h_min
    for name, h in raw:
        share = np.maximum(np.asarray(h, dtype=float), problem.h_min)
        h = problem.h_min + spare * share / share.sum()
        out.append((name, h, problem.cost(h, derivatives=0)))
    return out


#: Largest normalized end speed and acceleration of the time-law guess (`time_law`).
LAW_SPEED = 3.0
LAW_ACCELERATION = 6.0


def time_law(dist, problem: Problem, *, speeds: bool):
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
