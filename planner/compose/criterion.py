"""The composed MJTF over all via points, and the transition criterion of §4.3 with its
exact gradient with respect to the transition durations.

The states z_i = (p_i, v_i, a_i) at the via points solve H(h) u = r(h) (u: the interior
velocities and accelerations; H banded, see `planner.mj.banded`). The criterion

    Φ(τ) = Σ_k α_k J_V,k + (1 − α_k) τ_k                                (Eq. 4.2)
    J_V,k = ½ ∫_seg |ẋ − v̄_k|² dt / |v̄_k|²                             (Eq. 4.1)

is evaluated on the transition segments of the *composed* trajectory, so it depends on
τ both directly and through the states u(τ). Its exact gradient is an adjoint: one more
solve with the same Cholesky factor, H λ = ∂Φ/∂u, then
dΦ/dτ_k = ∂Φ/∂τ_k − λᵀ ∂²F/∂u∂h_s (F = Σ segment jerk costs, s the transition segment).

On a segment of duration h with normalized end state y = (0, h v0, h² a0, Δp, h v1, h² a1),
    ½∫|ẋ|² dt = ½ h⁻¹ yᵀ M y,   M = HERMITEᵀ G₁ HERMITE (velocity Gram),
and ∫ẋ dt = Δp, so J_V = (½ h⁻¹ yᵀMy − v̄·Δp)/|v̄|² + h/2 in closed form.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve, cho_solve_banded, cholesky_banded

from planner.errors import SolverError
from planner.mj import basis
from planner.mj.banded import hard_system

_K = basis.K
_POW = basis.STATE_POWER.astype(float)


def _velocity_gram() -> np.ndarray:
    g = np.zeros((6, 6))
    for j in range(1, 6):
        for k in range(1, 6):
            g[j, k] = j * k / (j + k - 1)
    return g


#: ½∫₀¹|x'(s)|² ds = ½ yᵀ M y for the normalized quintic with end state y.
M_VELOCITY = basis.HERMITE.T @ _velocity_gram() @ basis.HERMITE
#: M ∘ (e_a + e_b − 1): for ∂/∂h of h⁻¹ yᵀMy at fixed physical states.
_M_DH = M_VELOCITY * (_POW[:, None] + _POW[None, :] - 1.0)


class Factored:
    """States of the MJTF through ``points`` with durations ``h``, and the Cholesky factor
    of its banded Hessian (reused by the adjoint solve).

    Attributes:
        z: states (3, n, d): positions, velocities (m/s), accelerations (m/s²).
    """

    def __init__(self, h: np.ndarray, points: np.ndarray, start, end):
        self.h = h
        n, d = points.shape
        self.n = n
        z, ab, rhs = hard_system(h, points, start, end)
        self.z = z
        q = n - 2
        self.q = q
        if q == 0:
            self.factor = None
            return
        try:
            self.ab = ab
            self.factor = cholesky_banded(ab, lower=False, check_finite=False)
        except LinAlgError as exc:  # pragma: no cover - H is positive definite
            raise SolverError(f"the composed MJTF system is not positive definite ({exc})"
                              ) from None
        sol = self.solve(rhs).reshape(q, 2, d)
        z[1, 1:-1] = sol[:, 0]
        z[2, 1:-1] = sol[:, 1]

    def entries(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """H[rows, cols] (broadcast index arrays); zero outside the band."""
        lo, hi = np.minimum(rows, cols), np.maximum(rows, cols)
        bw = self.ab.shape[0] - 1
        inside = hi - lo <= bw
        out = np.zeros(np.broadcast(rows, cols).shape)
        out[inside] = self.ab[(bw - (hi - lo))[inside], hi[inside]]
        return out

    def times(self, x: np.ndarray) -> np.ndarray:
        """H @ x for x of shape (2(n−2), m)."""
        ab, bw = self.ab, self.ab.shape[0] - 1
        y = ab[bw][:, None] * x
        for k in range(1, bw + 1):
            band = ab[bw - k, k:][:, None]  # H[j−k, j] for j = k…
            y[:-k] += band * x[k:]
            y[k:] += band * x[:-k]
        return y

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """H⁻¹ rhs for rhs of shape (2(n−2), d)."""
        return cho_solve_banded((self.factor, False), rhs, check_finite=False)

    def segment_states(self, seg: np.ndarray) -> np.ndarray:
        """Normalized end states y (6, len(seg), d) of segments ``seg``."""
        h = self.h[seg][:, None]
        z = self.z
        y = np.empty((6, seg.size, z.shape[2]))
        y[0] = 0.0
        y[1] = h * z[1, seg]
        y[2] = h * h * z[2, seg]
        y[3] = z[0, seg + 1] - z[0, seg]
        y[4] = h * z[1, seg + 1]
        y[5] = h * h * z[2, seg + 1]
        return y


def transition_criterion(fac: Factored, seg: np.ndarray, vbar: np.ndarray,
                         norm2: np.ndarray, alpha: np.ndarray, *, gradient: bool = True,
                         hessian: bool = False):
    """Φ = Σ α J_V + (1 − α) τ over transition segments ``seg`` and dΦ/dτ (exact).

    Args:
        fac: the solved composed MJTF.
        seg: indices (k,) of the transition segments (all interior: both ends free).
        vbar: mean velocities v̄ (k, d), m/s (Eq. 4.1).
        norm2: the normalizers |v̄|² (k,), m²/s².
        alpha: weights (k,).

    Returns:
        (Φ, J_V (k,), dΦ/dτ (k,)) — the gradient only when ``gradient``; with ``hessian``
        a fourth entry, d²Φ/dτ² (k, k), exact (see `_hessian`), or with
        ``hessian="lazy"`` a function computing it.
    """
    h = fac.h[seg]
    y = fac.segment_states(seg)  # (6, k, d)
    my = np.einsum("ab,bkd->akd", M_VELOCITY, y)
    half_v2 = 0.5 * np.einsum("akd,akd->k", y, my) / h  # ½∫|ẋ|²
    dp = y[3]
    jv = (half_v2 - np.einsum("kd,kd->k", vbar, dp)) / norm2 + 0.5 * h
    phi = float(np.sum(alpha * jv + (1.0 - alpha) * h))
    if not gradient:
        return phi, jv, None
    # Direct ∂/∂τ at fixed physical states.
    d_half = 0.5 * np.einsum("akd,ab,bkd->k", y, _M_DH, y) / h**2
    direct = alpha * (d_half / norm2 + 0.5) + (1.0 - alpha)
    # ∂Φ/∂z_b = α/|v̄|² · h^(e_b − 1) (M y)_b for the free states b = v0, a0, v1, a1.
    scale = (alpha / norm2)[None, :, None] * h[None, :, None] ** (_POW[:, None, None] - 1.0)
    dz = scale * my  # (6, k, d)
    q, d = fac.q, fac.z.shape[2]
    g_u = np.zeros((q, 2, d))
    # Interior point i has unknown row i − 1; a segment s runs from point s to s + 1.
    np.add.at(g_u, (seg - 1, 0), dz[1])
    np.add.at(g_u, (seg - 1, 1), dz[2])
    np.add.at(g_u, (seg, 0), dz[4])
    np.add.at(g_u, (seg, 1), dz[5])
    lam = fac.solve(g_u.reshape(2 * q, d)).reshape(q, 2, d)
    # ∂/∂h of ∂J_s/∂z_b = h^(e_b − 6) [(K (e∘y))_b + (e_b − 5)(K y)_b].
    ky = np.einsum("ab,bkd->akd", _K, y)
    key = np.einsum("ab,bkd->akd", _K, y * _POW[:, None, None])
    mixed = (key + (_POW[:, None, None] - 5.0) * ky) * h[None, :, None] ** (
        _POW[:, None, None] - 6.0)
    adj = (np.einsum("kd,kd->k", lam[seg - 1, 0], mixed[1])
           + np.einsum("kd,kd->k", lam[seg - 1, 1], mixed[2])
           + np.einsum("kd,kd->k", lam[seg, 0], mixed[4])
           + np.einsum("kd,kd->k", lam[seg, 1], mixed[5]))
    grad = direct - adj
    if not hessian:
        return phi, jv, grad
    if hessian == "lazy":
        return phi, jv, grad, lambda: _hessian(fac, seg, h, y, my, ky, key, mixed, lam,
                                               norm2, alpha)
    return phi, jv, grad, _hessian(fac, seg, h, y, my, ky, key, mixed, lam, norm2, alpha)


_FREE = np.array([1, 2, 4, 5])  # v0, a0, v1, a1 of a segment's end states


def _hessian(fac, seg, h, y, my, ky, key, mixed, lam, norm2, alpha):
    """d²Φ/dτ_j dτ_k by the Lagrangian L = Φ + μᵀ∇_u F (μ = −λ, F quadratic in u):

        ∇²Φ = L_ττ + L_τu S + Sᵀ L_uτ + Sᵀ L_uu S,   S = du/dτ = −H⁻¹ ∂_τ∇_u F.

    Every term but S is local to a transition segment (transitions share no via point:
    an item has at least one segment), and only S at the transition states is needed:
    −(H⁻¹)_TT C, with (H⁻¹)_TT the inverse of the Schur complement on those states.
    """
    k, d = seg.size, fac.z.shape[2]
    e = _POW
    w = alpha / norm2  # weight of V in Φ, (k,)
    mu = np.zeros((6, k, d))
    mu[1], mu[2], mu[4], mu[5] = -lam[seg - 1, 0], -lam[seg - 1, 1], -lam[seg, 0], -lam[seg, 1]
    ee = e[:, None] + e[None, :]
    # ∂²V/∂h², ∂²V/∂z∂h, ∂²V/∂z² (physical states).
    v_hh = 0.5 * np.einsum("akd,ab,bkd->k", y, M_VELOCITY * (ee - 1) * (ee - 2), y) / h**3
    mey = np.einsum("ab,bkd->akd", M_VELOCITY, y * e[:, None, None])
    v_zh = (mey + (e[:, None, None] - 1.0) * my) * (h[None, :, None] ** (e[:, None, None] - 2))
    # ∂²G/∂h² (G = ∇_z J of the segment) and ∂(∂G/∂h)/∂z.
    ke2y = np.einsum("ab,bkd->akd", _K, y * (e**2)[:, None, None])
    g_hh = (ke2y + (2 * e[:, None, None] - 11) * key
            + ((e - 5) * (e - 6))[:, None, None] * ky) * h[None, :, None] ** (
        e[:, None, None] - 7.0)
    ell = w * v_hh + np.einsum("bkd,bkd->k", mu[_FREE], g_hh[_FREE])
    # d(∂G_b/∂h)/dz_a = K_ab (e_a + e_b − 5) h^(e_a + e_b − 6), over the free a, b.
    kab = (_K * (ee - 5.0))[np.ix_(_FREE, _FREE)]
    dexp = (ee - 6.0)[np.ix_(_FREE, _FREE)]
    dmat = kab[None] * h[:, None, None] ** dexp[None]  # (k, 4, 4)
    a = w[None, :, None] * v_zh[_FREE] + np.einsum("kab,akd->bkd", dmat, mu[_FREE])  # (4,k,d)
    # T[i, b, j, :]: sensitivity of transition i's free state b to τ_j, from the Schur
    # complement on the transition states (`_transition_inverse`).
    cbd = np.zeros((k, 4, k, d))  # C block diagonal: transition j's column on its rows
    cbd[np.arange(k), :, np.arange(k), :] = mixed[_FREE].transpose(1, 0, 2)
    t = -_transition_solve(fac, seg, cbd.reshape(4 * k, k * d)).reshape(k, 4, k, d)
    # Q_i = w_i ∂²V/∂z² on the free states: M_ab h^(e_a + e_b − 1).
    qmat = w[:, None, None] * M_VELOCITY[np.ix_(_FREE, _FREE)][None] * h[:, None, None] ** (
        (ee - 1.0)[np.ix_(_FREE, _FREE)][None])
    cross = np.einsum("bid,ibjd->ij", a, t)  # a_i · S_j at transition i
    qt = np.einsum("iab,ibkd->iakd", qmat, t)
    flat_t = t.transpose(0, 1, 3, 2).reshape(-1, k)
    quad = flat_t.T @ qt.transpose(0, 1, 3, 2).reshape(-1, k)
    return np.diag(ell) + cross + cross.T + quad


def _transition_inverse(fac: Factored, seg: np.ndarray) -> np.ndarray:
    """(H⁻¹)_TT, shape (4k, 4k) (see `_transition_solve`)."""
    return _transition_solve(fac, seg, np.eye(4 * seg.size))


def _transition_solve(fac: Factored, seg: np.ndarray, rhs_tt: np.ndarray) -> np.ndarray:
    """(H⁻¹)_TT @ rhs_tt, with (H⁻¹)_TT (4k, 4k) the block of the inverse Hessian on the
    transition states T (v, a at both ends of every transition segment; the same for
    every axis).

    The other states I (inside the items) couple only with their own item's entry and
    exit states, so H_II is block diagonal by item and one banded solve with four
    right-hand sides (entry v, entry a, exit v, exit a, every item's columns stacked in
    one: their supports are disjoint) gives H_II⁻¹ H_IT for all items. Then
    (H⁻¹)_TT = Σ⁻¹ with Σ = H_TT − H_TI H_II⁻¹ H_IT. A solve of H with dense
    right-hand sides would do too, but its columns decay geometrically along the chain
    into subnormal numbers, which made it 10–100× slower.
    """
    k = seg.size
    rows = np.stack([2 * (seg - 1), 2 * (seg - 1) + 1, 2 * seg, 2 * seg + 1], axis=1).ravel()
    nu = 2 * fac.q
    is_t = np.zeros(nu, dtype=bool)
    is_t[rows] = True
    # Ĥ: H with the T rows and columns replaced by the identity (block diagonal H_II).
    ab = fac.ab.copy()
    bw = ab.shape[0] - 1
    ab[bw, rows] = 1.0
    for off in range(1, bw + 1):
        cols = np.arange(off, nu)
        cut = is_t[cols] | is_t[cols - off]
        ab[bw - off, off:][cut] = 0.0
    factor = cholesky_banded(ab, lower=False, check_finite=False)
    # Right-hand sides: column c holds H[I, t] for the c-th entry/exit state t of every
    # item (entry = end of the transition before it, exit = start of the one after).
    rhs_t = np.zeros((nu, 4))
    entry = rows.reshape(k, 4)[:, 2:]  # item j+1's entry states: transition j's end
    exit_ = rows.reshape(k, 4)[:, :2]  # item j's exit states: transition j's start
    rhs_t[entry[:, 0], 0] = rhs_t[entry[:, 1], 1] = 1.0
    rhs_t[exit_[:, 0], 2] = rhs_t[exit_[:, 1], 3] = 1.0
    rhs = fac.times(rhs_t)
    rhs[is_t] = 0.0
    x = cho_solve_banded((factor, False), rhs, check_finite=False)
    x[is_t] = 0.0
    coupled = fac.times(x)  # H_TI H_II⁻¹ H_IT, item by item, at the T rows
    # H_TT: T states couple only within the band (rows sorted, so within 7 T indices).
    sigma = np.zeros((4 * k, 4 * k))
    for off in range(8):
        i = np.arange(4 * k - off)
        vals = fac.entries(rows[i], rows[i + off])
        sigma[i, i + off] = vals
        sigma[i + off, i] = vals
    # Item between transitions j and j+1: its states are T indices 4j+2, 4j+3 (entry,
    # from transition j) and 4(j+1), 4(j+1)+1 (exit, into transition j+1).
    for col, group in ((0, 2), (1, 3), (2, 0), (3, 1)):
        # Column ``col`` came from state ``group`` of each transition's layout.
        src = np.arange(k) * 4 + group
        for target in (2, 3, 0, 1):
            dst = np.arange(k) * 4 + target
            # Pair only states of the same item: entry states of transition j's end
            # (item j+1) with exit states of transition j+1's start (item j+1).
            if group >= 2 and target >= 2:
                a, b = dst, src
            elif group >= 2 and target < 2:
                a, b = dst[1:], src[:-1]
            elif group < 2 and target >= 2:
                a, b = dst[:-1], src[1:]
            else:
                a, b = dst, src
            sigma[a, b] -= coupled[rows[a], col]
    try:
        factor = cho_factor(sigma, check_finite=False)
    except LinAlgError as exc:  # pragma: no cover - Σ is positive definite
        raise SolverError(f"the transition Schur complement is not positive definite "
                          f"({exc})") from None
    return cho_solve(factor, rhs_tt, check_finite=False)
