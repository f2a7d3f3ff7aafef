"""Pair-local transitions: method ``"pairwise"`` and the palettes' all-pairs transitions.

A pair-local transition depends only on the exit of the item before it and the entry of
the item after it: their *own* placed trajectories' end states (`own_trajectory`), so that
it can be computed once for a pair (A, B) and reused in any sequence (`planner.palette`).
Method ``"pairwise"`` is ``"assembly"`` (the items' own trajectories joined by
point-to-point transitions with their neighbours' end states) with every ``"optimized"``
transition's duration τ minimizing Eq. 4.2 on that transition alone,

    Φ(τ) = α J_V(τ) + (1 − α) τ,   J_V = ½ ∫_seg |ẋ − v̄|² dt / |v̄|²          (Eq. 4.1)

over the bridge from A's exit state to B's entry state (one quintic, or for a pen lift
between letters the MJTF through the two raised points with its up and down segments
fixed; J_V on the middle one), with v̄, the normalizer, Eq. 4.3's τ₀ and the minimum
duration of `planner.compose.problem` (the same terms, computed from the two items' own
trajectories only: `pair_terms`), τ within [max(τ₀/100, minimum), 100 τ₀] as the
``"optimized"`` method bounds it. Unlike ``"assembly"``, a join (exit and entry within
`JOIN_TOLERANCE`) leaves both own trajectories as they are (the next one starts where it
starts, at most `JOIN_TOLERANCE` away): nothing of an item depends on its neighbours.

The minimization is a 1-D problem per pair, vectorized over many pairs: Φ and dΦ/du
(u = log τ; both in closed form per pair, `_Criterion`: the derivative exact) on a grid of
`GRID` log durations over the bounds, then the root of dΦ/du in the bracket around the
grid's smallest Φ by Newton steps (d²Φ/du² in closed form too; bisection where a step
would leave the bracket) to 1e-14 in u; at a bound when dΦ/du pushes outwards there.
`pair_criterion` is tested equal to `planner.compose.criterion.transition_criterion` on
the same pair, and the closed form equal to `pair_criterion` and its complex-step
derivative.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.compose.assemble import halves
from planner.compose.criterion import M_VELOCITY
from planner.mj import basis

#: Log-duration grid points of the 1-D search (before the bracketed root finding).
GRID = 12
#: Newton iterations in the bracket (at most); convergence is checked in u.
ROOT_ITERATIONS = 60
#: A complex step for dΦ/du by `pair_criterion` (exact to rounding: no subtraction).
_STEP = 1e-30

#: Bound of the optimized durations around Eq. 4.3's (as `planner.compose.optimize`).
OPTIMIZED_RANGE = 100.0


@dataclass(frozen=True)
class Ends:
    """What pair-local transitions need of each item (arrays over K items, in W).

    Attributes:
        exit, entry: (K, 3, 3) the own trajectory's last and first state: rows position
            (m), velocity (m/s), acceleration (m/s²).
        exit_disp, exit_len: (K, 3) m, (K,) m: displacement and path length over the own
            trajectory's second half; entry_disp, entry_len: over its first half.
        duration: (K,) s, the own trajectory's; mean_h: (K,) s, its mean via duration.
        lettered: (K,) bool, a letter (writing plane with contact flags); lift: (K,) m,
            its highest raised via point above the sheet; normal: (K, 3) the sheet's
            normal in W.
        contact_first, contact_last: (K,) bool, its first and last segment in contact.
    """

    exit: np.ndarray
    entry: np.ndarray
    exit_disp: np.ndarray
    exit_len: np.ndarray
    entry_disp: np.ndarray
    entry_len: np.ndarray
    duration: np.ndarray
    mean_h: np.ndarray
    lettered: np.ndarray
    lift: np.ndarray
    normal: np.ndarray
    contact_first: np.ndarray
    contact_last: np.ndarray


def item_ends(placed) -> Ends:
    """The `Ends` of placed items (`planner.compose.assemble.Placed`, their
    ``trajectory`` set: `own_trajectory`)."""
    trs = [p.trajectory for p in placed]
    disp, lengths = halves(trs)

    def state(tr, i):
        return np.stack([tr.info.positions[i], tr.info.velocities[i],
                         tr.info.accelerations[i]])

    return Ends(
        exit=np.array([state(t, -1) for t in trs]),
        entry=np.array([state(t, 0) for t in trs]),
        exit_disp=disp[:, 1].copy(), exit_len=lengths[:, 1].copy(),
        entry_disp=disp[:, 0].copy(), entry_len=lengths[:, 0].copy(),
        duration=np.array([t.duration for t in trs]),
        mean_h=np.array([float(np.mean(p.durations)) for p in placed]),
        lettered=np.array([p.lettered for p in placed], dtype=bool),
        lift=np.array([p.lift for p in placed], dtype=float),
        normal=np.array([p.normal for p in placed], dtype=float),
        contact_first=np.array([bool(p.contact[0]) for p in placed]),
        contact_last=np.array([bool(p.contact[-1]) for p in placed]))


@dataclass(frozen=True)
class PairTerms:
    """The terms of the transitions A→B (arrays over P pairs), as
    `planner.compose.problem.build_problem` computes them.

    Attributes:
        gap: (P,) m, |B's entry − A's exit|; join: (P,) bool (gap ≤ JOIN_TOLERANCE).
        vbar: (P, 3) v̄ of Eq. 4.1, m/s; sbar: (P,) s̄, m/s.
        approximated: (P,) Eq. 4.3's τ₀, s; minimum: (P,) s.
        norm2: (P,) the J_V normalizer (1 where nothing moves: ``still``), m²/s².
        still: (P,) bool, nothing moves around the transition (it keeps τ₀).
        lift: (P,) m, the pen lift (0: one segment); lift_h: (P,) s, its up and down.
        contact: (P,) bool, the transition touches the work surface.
    """

    gap: np.ndarray
    join: np.ndarray
    vbar: np.ndarray
    sbar: np.ndarray
    approximated: np.ndarray
    minimum: np.ndarray
    norm2: np.ndarray
    still: np.ndarray
    lift: np.ndarray
    lift_h: np.ndarray
    contact: np.ndarray


def pair_terms(ends: Ends, a, b, *, lift=None, contact=None) -> PairTerms:
    """The terms of the transitions from items ``a`` to items ``b`` (index arrays (P,)):
    the joins, contact and pen lifts of the default transition (or ``lift`` (P,) m, > 0
    where a lift is given, and ``contact`` (P,) of 0, 1 or −1 = inferred), v̄ and s̄
    over A's second and B's first half, Eq. 4.3 with its fallbacks, the minimum duration
    and the J_V normalizer (`planner.compose.problem`)."""
    from planner.compose.problem import (
        APPROX_SPEED_FLOOR,
        DEFAULT_LIFT,
        JOIN_TOLERANCE,
        LIFT_TIME_FACTOR,
        MIN_TRANSITION,
        VBAR_FLOOR,
    )

    a = np.asarray(a, dtype=int)
    b = np.asarray(b, dtype=int)
    xa, xb = ends.exit[a], ends.entry[b]
    gap = np.linalg.norm(xb[:, 0] - xa[:, 0], axis=1)
    join = gap <= JOIN_TOLERANCE
    lettered = ends.lettered[a] & ends.lettered[b]
    inferred = np.where(lettered & ~join, False, ends.contact_last[a] & ends.contact_first[b])
    touch = inferred if contact is None else np.where(np.asarray(contact) < 0, inferred,
                                                      np.asarray(contact) > 0)
    lifted = lettered & ~touch & ~join
    height = np.maximum(ends.lift[a], ends.lift[b])
    if lift is not None:
        given = np.asarray(lift, dtype=float)
        height = np.where(given > 0, given, height)
    height = np.where(lifted, np.where(height > 0, height, DEFAULT_LIFT), 0.0)
    half = 0.5 * (ends.duration[a] + ends.duration[b])
    vbar = (ends.exit_disp[a] + ends.entry_disp[b]) / half[:, None]
    sbar = (ends.exit_len[a] + ends.entry_len[b]) / half
    mean_end = 0.5 * np.linalg.norm(xa[:, 1] + xb[:, 1], axis=1)
    speed = np.where(mean_end >= APPROX_SPEED_FLOOR * sbar, mean_end, sbar)
    minimum = np.maximum(MIN_TRANSITION, np.minimum(ends.mean_h[a], ends.mean_h[b]))
    with np.errstate(divide="ignore", invalid="ignore"):
        approx = np.where(speed > 0, np.maximum(gap / speed, minimum), minimum)
        up = np.where((height > 0) & (sbar > 0), LIFT_TIME_FACTOR * height / sbar, 0.0)
    lift_h = np.maximum(MIN_TRANSITION, up)
    norm = np.maximum.reduce([np.linalg.norm(vbar, axis=1), VBAR_FLOOR * sbar,
                              gap / approx])
    still = norm <= 0
    return PairTerms(gap=gap, join=join, vbar=vbar, sbar=sbar, approximated=approx,
                     minimum=minimum, norm2=np.where(still, 1.0, norm) ** 2, still=still,
                     lift=height, lift_h=lift_h, contact=touch)


# ----------------------------------------------------------------------- the bridges
def bridge_points(xa, xb, lift, normal):
    """The bridge's via points (P, 4, 3): A's exit, the two raised points (lift along
    ``normal``; for no lift the exit and entry again) and B's entry."""
    up = lift[:, None] * normal
    return np.stack([xa, xa + up, xb + up, xb], axis=1)


def bridge_states(points, h, start, end):
    """States of the MJTF through the via points of each bridge: ``points`` (P, n, 3) m,
    ``h`` (P, n−1) s (complex allowed: the complex step), ``start``/``end`` (P, 2, 3)
    velocity and acceleration. Returns z (P, n, 3, 3): per point position, velocity,
    acceleration (rows) by axis (columns)."""
    P, n, d = points.shape
    dtype = np.result_type(h, float)
    z = np.zeros((P, n, 3, d), dtype=dtype)
    z[:, :, 0] = points
    z[:, 0, 1:] = start
    z[:, -1, 1:] = end
    if n == 2:
        return z
    # Hessian of ½ Σ h⁻⁵ yᵀKy in the physical states (3n per axis).
    G = np.zeros((P, 3 * n, 3 * n), dtype=dtype)
    for s in range(n - 1):
        q = basis.K[None] * h[:, s, None, None] ** basis.EXPONENT[None]
        G[:, 3 * s:3 * s + 6, 3 * s:3 * s + 6] += q
    free = np.array([3 * i + k for i in range(1, n - 1) for k in (1, 2)])
    known = np.setdiff1d(np.arange(3 * n), free)
    flat = z.reshape(P, 3 * n, d)
    rhs = -np.einsum("pij,pjd->pid", G[:, free][:, :, known], flat[:, known])
    u = np.linalg.solve(G[:, free][:, :, free], rhs)
    flat[:, free] = u
    return flat.reshape(P, n, 3, d)


def _segment_y(z, s, h):
    """Normalized end states y (P, 6, 3) of segment ``s`` (position relative to its start)."""
    hs = h[:, s, None]
    a, b = z[:, s], z[:, s + 1]
    return np.stack([np.zeros_like(a[:, 0]), hs * a[:, 1], hs * hs * a[:, 2],
                     b[:, 0] - a[:, 0], hs * b[:, 1], hs * hs * b[:, 2]], axis=1)


def pair_criterion(tau, xa, xb, terms_lift, lift_h, normal, vbar, norm2, alpha):
    """Φ(τ) = α J_V + (1 − α) τ of each bridge (P,) at durations ``tau`` (P,) s (complex
    allowed), and J_V (P,): xa, xb (P, 3, 3) the exit and entry states, lift (P,) m,
    lift_h (P,) s, normal (P, 3), v̄ (P, 3), the normalizers (P,), α (P,)."""
    lifted = terms_lift > 0
    P = tau.shape[0]
    jv = np.zeros(P, dtype=np.result_type(tau, float))
    for mask, n in ((~lifted, 2), (lifted, 4)):
        if not mask.any():
            continue
        t = tau[mask]
        if n == 2:
            pts = np.stack([xa[mask, 0], xb[mask, 0]], axis=1)
            h = t[:, None]
            seg = 0
        else:
            pts = bridge_points(xa[mask, 0], xb[mask, 0], terms_lift[mask], normal[mask])
            lh = lift_h[mask].astype(h_type(t))
            h = np.stack([lh, t, lh], axis=1)
            seg = 1
        z = bridge_states(pts, h, xa[mask, 1:], xb[mask, 1:])
        y = _segment_y(z, seg, h)
        half_v2 = 0.5 * np.einsum("pad,ab,pbd->p", y, M_VELOCITY, y) / t
        jv[mask] = (half_v2 - np.einsum("pd,pd->p", vbar[mask], y[:, 3])) / norm2[mask] \
            + 0.5 * t
    return alpha * jv + (1.0 - alpha) * tau, jv


def h_type(t):
    return np.result_type(t, float)


#: The states of a lift's middle segment that its MJTF leaves free (indices in its
#: normalized end state: V1, A1, V2, A2).
_FREE = np.array([1, 2, 4, 5])
#: M_VELOCITY symmetrized (yᵀMy is the same form; its derivative is 2 y′ᵀM_sym y).
_M_SYM = 0.5 * (M_VELOCITY + M_VELOCITY.T)


def _lift_matrices():
    """The Hessian of a lift's jerk in its middle segment's free normalized states
    W = (τv₁, τ²a₁, τv₂, τ²a₂), times τ⁵: Σ_k ρᵏ E[k] (ρ = τ/h of the up and down
    segments), E (4, 4, 4)."""
    K = basis.K
    E = np.zeros((4, 4, 4))
    E[0] = K[np.ix_(_FREE, _FREE)]
    # the up segment ends in (V1, A1) = its normalized (h v1, h² a1) times (ρ, ρ²);
    # the down segment starts in (V2, A2) likewise
    for (i, j), (a, b) in (((0, 1), (4, 5)), ((2, 3), (1, 2))):
        E[3][i, i] = K[a, a]
        E[2][i, j] = E[2][j, i] = K[a, b]
        E[1][j, j] = K[b, b]
    return E


_LIFT_E = _lift_matrices()
#: _M_SYM in the order (V1, A1, V2, A2, Δx) of a lift's middle segment.
_M_LIFT = _M_SYM[np.ix_([1, 2, 4, 5, 3], [1, 2, 4, 5, 3])]


class _Criterion:
    """Φ and dΦ/du (u = log τ) of `pair_criterion`'s bridges in closed form, for the
    search of `optimize_pairs`: called with log durations u (n,) and the bridges' indices
    (n,) into those given, it returns both (n,).

    A bridge of one segment has the normalized end state y = (0, τv₀, τ²a₀, Δx, τv₁, τ²a₁):
    ½∫|ẋ|² dt = ½ yᵀMy/τ is a Laurent polynomial in τ (powers −1…3, coefficients per
    bridge). A lift's middle segment has y = (0, W₀, W₁, Δx, W₂, W₃) with W its free
    normalized states, the MJTF's: H(ρ) W = −g(ρ) with H = Σ_k ρᵏ E_k (the same for every
    bridge, `_lift_matrices`), g = g₀ + ρ³g₃ + ρ⁴g₄ (per bridge, from the fixed states) and
    ρ = τ/h; dW/dρ = −H⁻¹(H′W + g′). The same Φ as `pair_criterion` (to rounding) and its
    exact derivative, with no complex arithmetic and no Hessian of all the states."""

    def __init__(self, xa, xb, lift, lift_h, normal, vbar, norm2, alpha):
        self.alpha, self.norm2 = alpha, norm2
        self.lifted = lift > 0
        plain, lifted = np.flatnonzero(~self.lifted), np.flatnonzero(self.lifted)
        self.where = np.zeros(lift.size, dtype=int)     # a bridge's row in its shape's
        self.where[plain] = np.arange(plain.size)
        self.where[lifted] = np.arange(lifted.size)
        # one segment: ½ yᵀMy = Σ_k C_k τ^(k−1), k = 0…4
        c = np.stack([np.zeros_like(xa[plain, 0]), xa[plain, 1], xa[plain, 2],
                      xb[plain, 0] - xa[plain, 0], xb[plain, 1], xb[plain, 2]], axis=1)
        gram = np.einsum("pid,pjd->pij", c, c) * M_VELOCITY
        e = basis.STATE_POWER
        self.plain = np.stack([0.5 * gram[:, e[:, None] + e[None, :] == k].sum(axis=1)
                               for k in range(5)], axis=1)               # (p, 5)
        self.plain_c = np.einsum("pd,pd->p", vbar[plain], c[:, 3]) / norm2[plain]
        # a lift: the fixed states of the up and down segments relative to the raised
        # points, normalized by their duration h
        h = lift_h[lifted][:, None]
        up = lift[lifted, None] * normal[lifted]
        x1, x2 = xa[lifted, 0] + up, xb[lifted, 0] + up
        d = x2 - x1
        K = basis.K
        k0 = np.stack([xa[lifted, 0] - x1, h * xa[lifted, 1], h * h * xa[lifted, 2]], axis=1)
        k2 = np.stack([xb[lifted, 0] - x2, h * xb[lifted, 1], h * h * xb[lifted, 2]], axis=1)
        g0 = K[_FREE, 3][None, :, None] * d[:, None, :]
        g3 = np.zeros_like(g0)
        g4 = np.zeros_like(g0)
        g4[:, 0] = np.einsum("j,pjd->pd", K[4, :3], k0)
        g3[:, 1] = np.einsum("j,pjd->pd", K[5, :3], k0)
        g4[:, 2] = np.einsum("j,pjd->pd", K[1, 3:], k2)
        g3[:, 3] = np.einsum("j,pjd->pd", K[2, 3:], k2)
        # (4, 3, p): the bridges along the last axis, for contiguous elementwise steps
        self.lift_g = tuple(np.ascontiguousarray(np.moveaxis(g, 0, 2)) for g in (g0, g3, g4))
        self.lift_h, self.lift_d = lift_h[lifted], np.ascontiguousarray(d.T)   # d (3, p)
        self.lift_c = np.einsum("pd,pd->p", vbar[lifted], d) / norm2[lifted]

    def __call__(self, u, idx, curvature=False):
        """Φ, dΦ/du (and with ``curvature`` d²Φ/du²) at log durations u of bridges idx."""
        tau = np.exp(u)
        phi = np.empty(u.size)
        grad = np.empty(u.size)
        curv = np.empty(u.size) if curvature else None
        lifted = self.lifted[idx]
        for mask, fn, const in ((~lifted, self._plain, self.plain_c),
                                (lifted, self._lift, self.lift_c)):
            if mask.any():
                t = tau[mask]
                k = idx[mask]
                r = self.where[k]
                half, dhalf, ddhalf = fn(t, r, curvature)
                a, n2 = self.alpha[k], self.norm2[k]
                jv = half / n2 - const[r] + 0.5 * t
                phi[mask] = a * jv + (1.0 - a) * t
                g = t * (a * (dhalf / n2 + 0.5) + (1.0 - a))
                grad[mask] = g
                if curvature:
                    curv[mask] = g + t * t * a * ddhalf / n2
        return (phi, grad, curv) if curvature else (phi, grad)

    def _plain(self, t, r, curvature):
        """½∫|ẋ|² dt and its first and second τ-derivatives (None unless ``curvature``)
        of one-segment bridges r at durations t."""
        C = self.plain[r]
        inv = 1.0 / t
        half = C[:, 0] * inv + C[:, 1] + t * (C[:, 2] + t * (C[:, 3] + t * C[:, 4]))
        dhalf = -C[:, 0] * inv * inv + C[:, 2] + t * (2.0 * C[:, 3] + 3.0 * t * C[:, 4])
        ddhalf = 2.0 * C[:, 0] * inv * inv * inv + 2.0 * C[:, 3] + 6.0 * t * C[:, 4] \
            if curvature else None
        return half, dhalf, ddhalf

    def _lift(self, t, r, curvature):
        """The same for lifts r (their middle segment): H's Cholesky factor written out
        (H is symmetric positive definite; only its 2×2 diagonal blocks depend on ρ)."""
        h = self.lift_h[r]
        rho = t / h
        rho2 = rho * rho
        rho3 = rho2 * rho
        E0, E1, E2, E3 = _LIFT_E
        g0, g3, g4 = (g[..., r] for g in self.lift_g)   # (4, 3, n)
        # LLᵀ = H
        l00 = np.sqrt(E0[0, 0] + rho3 * E3[0, 0])
        l10 = (E0[0, 1] + rho2 * E2[0, 1]) / l00
        l20, l30 = E0[0, 2] / l00, E0[0, 3] / l00
        l11 = np.sqrt(E0[1, 1] + rho * E1[1, 1] - l10 * l10)
        l21, l31 = (E0[1, 2] - l20 * l10) / l11, (E0[1, 3] - l30 * l10) / l11
        l22 = np.sqrt(E0[2, 2] + rho3 * E3[2, 2] - l20 * l20 - l21 * l21)
        l32 = (E0[2, 3] + rho2 * E2[2, 3] - l30 * l20 - l31 * l21) / l22
        l33 = np.sqrt(E0[3, 3] + rho * E1[3, 3] - l30 * l30 - l31 * l31 - l32 * l32)

        def solve(b0, b1, b2, b3):
            y0 = b0 / l00
            y1 = (b1 - l10 * y0) / l11
            y2 = (b2 - l20 * y0 - l21 * y1) / l22
            x3 = (b3 - l30 * y0 - l31 * y1 - l32 * y2) / l33 / l33
            x2 = (y2 - l32 * x3) / l22
            x1 = (y1 - l21 * x2 - l31 * x3) / l11
            return (y0 - l10 * x1 - l20 * x2 - l30 * x3) / l00, x1, x2, x3

        def dH(x):
            """H′x (H′ block diagonal)."""
            return (3 * rho2 * E3[0, 0] * x[0] + 2 * rho * E2[0, 1] * x[1],
                    2 * rho * E2[0, 1] * x[0] + E1[1, 1] * x[1],
                    3 * rho2 * E3[2, 2] * x[2] + 2 * rho * E2[2, 3] * x[3],
                    2 * rho * E2[2, 3] * x[2] + E1[3, 3] * x[3])

        w = solve(-(g0[0] + rho3 * rho * g4[0]), -(g0[1] + rho3 * g3[1]),
                  -(g0[2] + rho3 * rho * g4[2]), -(g0[3] + rho3 * g3[3]))
        # dW/dρ = −H⁻¹(H′W + g′)
        hw = dH(w)
        dw = solve(-(hw[0] + 4 * rho3 * g4[0]), -(hw[1] + 3 * rho2 * g3[1]),
                   -(hw[2] + 4 * rho3 * g4[2]), -(hw[3] + 3 * rho2 * g3[3]))
        n = t.size
        y = np.stack([*w, self.lift_d[:, r]], axis=-1).reshape(3 * n, 5)  # V1 A1 V2 A2 Δx
        my = y @ _M_LIFT
        quad = np.sum(y * my, axis=1).reshape(3, n).sum(axis=0)            # yᵀMy
        dy = np.stack(dw, axis=-1).reshape(3 * n, 4)
        dquad = 2.0 * np.sum(dy * my[:, :4], axis=1).reshape(3, n).sum(axis=0) / h
        half = 0.5 * quad / t
        dhalf = 0.5 * dquad / t - half / t
        if not curvature:
            return half, dhalf, None
        # d²W/dρ² = −H⁻¹(H″W + 2H′ dW/dρ + g″)
        hdw = dH(dw)
        ddw = solve(-(6 * rho * E3[0, 0] * w[0] + 2 * E2[0, 1] * w[1] + 2 * hdw[0]
                      + 12 * rho2 * g4[0]),
                    -(2 * E2[0, 1] * w[0] + 2 * hdw[1] + 6 * rho * g3[1]),
                    -(6 * rho * E3[2, 2] * w[2] + 2 * E2[2, 3] * w[3] + 2 * hdw[2]
                      + 12 * rho2 * g4[2]),
                    -(2 * E2[2, 3] * w[2] + 2 * hdw[3] + 6 * rho * g3[3]))
        ddy = np.stack(ddw, axis=-1).reshape(3 * n, 4)
        ddquad = 2.0 * (np.sum(ddy * my[:, :4], axis=1)
                        + np.sum(dy * (dy @ _M_LIFT[:4, :4]), axis=1)).reshape(3, n).sum(
            axis=0) / (h * h)
        ddhalf = 0.5 * ddquad / t - dquad / (t * t) + quad / (t * t * t)
        return half, dhalf, ddhalf


def optimize_pairs(terms: PairTerms, xa, xb, normal, alpha) -> np.ndarray:
    """The optimized durations τ (P,) s of the transitions (see the module docstring);
    τ₀ where nothing moves (``terms.still``); joins 0."""
    tau0 = terms.approximated
    P = tau0.size
    u0 = np.log(tau0)
    lo = np.maximum(u0 - np.log(OPTIMIZED_RANGE), np.log(terms.minimum))
    hi = u0 + np.log(OPTIMIZED_RANGE)
    alpha = np.broadcast_to(np.asarray(alpha, dtype=float), (P,))
    out = tau0.copy()
    rows = np.flatnonzero(~terms.still & ~terms.join)
    if rows.size:
        phi_grad = _Criterion(xa[rows], xb[rows], terms.lift[rows], terms.lift_h[rows],
                              normal[rows], terms.vbar[rows], terms.norm2[rows],
                              alpha[rows])
        grid = lo[rows, None] + (hi - lo)[rows, None] * np.linspace(0.0, 1.0, GRID)[None]
        flat_rows = np.repeat(np.arange(rows.size), GRID)
        phi, g = phi_grad(grid.ravel(), flat_rows)
        phi = phi.reshape(-1, GRID)
        g = g.reshape(-1, GRID)
        best = np.argmin(phi, axis=1)
        r = np.arange(rows.size)
        u = grid[r, best]
        gb = g[r, best]
        # The bracket: towards the side dΦ/du points away from.
        left = np.where(gb > 0, np.maximum(best - 1, 0), best)
        right = np.where(gb > 0, best, np.minimum(best + 1, GRID - 1))
        ua, ub = grid[r, left], grid[r, right]
        ga, gbr = g[r, left], g[r, right]
        at_lo = (best == 0) & (gb >= 0)
        at_hi = (best == GRID - 1) & (gb <= 0)
        active = ~(at_lo | at_hi) & (ga < 0) & (gbr > 0)
        u = np.where(at_lo, grid[r, 0], np.where(at_hi, grid[r, -1], u))
        # Newton steps on dΦ/du from the bracket's secant point, the bracket kept; its
        # middle where a step would leave it (or Φ is not convex there).
        with np.errstate(divide="ignore", invalid="ignore"):
            c = (ua * gbr - ub * ga) / (gbr - ga)
        c = np.where(active & ~((c > ua) & (c < ub)), 0.5 * (ua + ub), c)
        for _ in range(ROOT_ITERATIONS):
            idx = np.flatnonzero(active)
            if idx.size == 0:
                break
            x = c[idx]
            _, fx, dfx = phi_grad(x, idx, curvature=True)
            neg = fx < 0
            ua[idx] = np.where(neg, x, ua[idx])
            ub[idx] = np.where(neg, ub[idx], x)
            a_, b_ = ua[idx], ub[idx]
            with np.errstate(divide="ignore", invalid="ignore"):
                step = fx / dfx
            tol = 1e-14 * np.maximum(1.0, np.abs(x))
            converged = (fx == 0) | ((dfx > 0) & (np.abs(step) <= tol))
            nxt = x - step
            newton = (dfx > 0) & (nxt > a_) & (nxt < b_)
            nxt = np.where(newton, nxt, 0.5 * (a_ + b_))
            u[idx] = np.where(converged, np.where(fx == 0, x, x - step), nxt)
            c[idx] = nxt
            active[idx[converged | (b_ - a_ <= tol)]] = False
        out[rows] = np.exp(u)
    out[terms.join] = 0.0
    return out


def bridge_h(tau, lift, lift_h):
    """Segment durations of each bridge (P, 3): (up, τ, down) for a lift, (τ, 0, 0) else."""
    lifted = lift > 0
    return np.where(lifted[:, None], np.stack([lift_h, tau, lift_h], axis=1),
                    np.stack([tau, 0 * tau, 0 * tau], axis=1))


def bridges_by_shape(tau, terms: PairTerms, xa, xb, normal):
    """The bridges that are not joins, solved a shape at a time: yields (rows, h, z) for
    the plain bridges (one segment) and then the lifts (up, across, down): the pairs'
    indices (k,), their segment durations h (k, n−1) s and the MJTF states z (k, n, 3, 3)
    at their via points, W."""
    lifted = terms.lift > 0
    for mask, n in ((~lifted & ~terms.join, 2), (lifted & ~terms.join, 4)):
        rows = np.flatnonzero(mask)
        if rows.size == 0:
            continue
        if n == 2:
            pts = np.stack([xa[rows, 0], xb[rows, 0]], axis=1)
            h = tau[rows, None]
        else:
            pts = bridge_points(xa[rows, 0], xb[rows, 0], terms.lift[rows], normal[rows])
            h = np.stack([terms.lift_h[rows], tau[rows], terms.lift_h[rows]], axis=1)
        yield rows, h, bridge_states(pts, h, xa[rows, 1:], xb[rows, 1:])


def sample_bridges(tau, terms: PairTerms, xa, xb, normal, dt: float):
    """The bridges sampled every ``dt`` (the end time included): a list over pairs of
    (times (m,), position, velocity, acceleration (m, 3)), W; joins give one sample
    (`bridge_samples`, split per pair)."""
    counts, t, x, v, acc = bridge_samples(tau, terms, xa, xb, normal, dt)
    cuts = np.cumsum(counts)[:-1]
    return list(zip(*(np.split(y, cuts) for y in (t, x, v, acc)), strict=True))


def bridge_samples(tau, terms: PairTerms, xa, xb, normal, dt: float):
    """The bridges sampled every ``dt`` (the end time included), all pairs' samples
    concatenated in pair order: counts (P,) and times (M,) s from each bridge's start,
    positions, velocities, accelerations (M, 3), W; joins give one sample.

    Pairs of the same shape are solved at once; the samples are evaluated per segment
    from its normalized quintic, all at once."""
    P = tau.size
    counts = np.ones(P, dtype=int)
    shapes = list(bridges_by_shape(tau, terms, xa, xb, normal))
    ends = []
    for rows, h, _ in shapes:
        breaks = np.concatenate([np.zeros((rows.size, 1)), np.cumsum(h, axis=1)], axis=1)
        counts[rows] = np.ceil(breaks[:, -1] / dt - 1e-9).astype(int) + 1
        ends.append(breaks)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    M = int(offsets[-1])
    t = np.zeros(M)
    x, v, acc = np.empty((M, 3)), np.empty((M, 3)), np.empty((M, 3))
    join = np.flatnonzero(terms.join)
    x[offsets[join]], v[offsets[join]], acc[offsets[join]] = (xa[join, k] for k in range(3))
    for (rows, h, z), breaks in zip(shapes, ends, strict=True):
        n = counts[rows]
        local = np.repeat(np.arange(rows.size), n)       # the bridge of each sample
        k = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)   # its sample number
        at = offsets[rows][local] + k
        tt = np.minimum(k * dt, breaks[local, -1])
        t[at] = tt
        x[at], v[at], acc[at] = _evaluate_many(z, h, breaks, local, tt)
    return counts, t, x, v, acc


def _evaluate_many(z, h, breaks, owner, t):
    """Position, velocity, acceleration (m, 3) of many MJTFs: states z (k, n, 3, 3),
    durations h (k, n−1), breaks (k, n), at times t (m,) of MJTFs ``owner`` (m,).

    Each segment's normalized quintic c = HERMITE·y (once per segment), and its power
    series at the times, written out per coefficient (HERMITE's zeros skipped; the sums in
    the same order as a matrix product's), on (3, m) arrays."""
    seg = np.clip(np.sum(breaks[owner] <= t[:, None], axis=1) - 1, 0, h.shape[1] - 1)
    hk = h[owner, seg]
    s = (t - breaks[owner, seg]) / hk
    za = np.moveaxis(z, (2, 3), (0, 1))              # (state, axis, k, n)
    a, b = za[:, :, :, :-1], za[:, :, :, 1:]         # (3, 3, k, n − 1) per segment
    y = (a[0], h * a[1], h * h * a[2], b[0], h * b[1], h * h * b[2])
    c = []
    for row in basis.HERMITE:
        total = None
        for coef, yj in zip(row, y, strict=True):
            if coef != 0.0:
                term = coef * yj
                total = term if total is None else total + term
        c.append(total[:, owner, seg])               # (3, m)
    sp = [s ** i for i in range(6)]
    x = c[0] * sp[0]
    v = c[1] * sp[0]
    acc = c[2] * (2 * sp[0])
    for i in range(1, 6):
        x = x + c[i] * sp[i]
    for i in range(2, 6):
        v = v + c[i] * (i * sp[i - 1])
    for i in range(3, 6):
        acc = acc + c[i] * ((i * (i - 1)) * sp[i - 2])
    return x.T, (v / hk).T, (acc / hk**2).T


__all__ = ["Ends", "PairTerms", "bridge_h", "bridge_states", "bridges_by_shape", "item_ends",
           "optimize_pairs", "pair_criterion", "pair_terms", "bridge_samples",
           "sample_bridges"]
