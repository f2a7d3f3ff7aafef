"""The composed MJTF over all via points, and the transition criterion of §4.3 with its
exact gradient with respect to the transition durations.

The states z_i = (p_i, v_i, a_i) at the via points solve H(h) u = r(h) (u: the interior
velocities and accelerations; H banded, see `planner.mj.fixed_times`). The criterion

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
from scipy.linalg import LinAlgError, cho_solve_banded, cholesky_banded

from planner.errors import SolverError
from planner.mj import _basis

_K = _basis.K
_E = _basis.EXPONENT
_POW = _basis.STATE_POWER.astype(float)


def _velocity_gram() -> np.ndarray:
    g = np.zeros((6, 6))
    for j in range(1, 6):
        for k in range(1, 6):
            g[j, k] = j * k / (j + k - 1)
    return g


#: ½∫₀¹|x'(s)|² ds = ½ yᵀ M y for the normalized quintic with end state y.
M_VELOCITY = _basis.HERMITE.T @ _velocity_gram() @ _basis.HERMITE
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
        z = np.empty((3, n, d))
        z[0] = points
        z[1, 0], z[2, 0] = start
        z[1, -1], z[2, -1] = end
        self.z = z
        q = n - 2
        self.q = q
        if q == 0:
            self.factor = None
            return
        g = {p: h ** float(p) for p in (-1, -2, -3, -4, -5)}

        def w(j, i, sl=slice(None)):
            return _K[j, i] * g[_E[j, i]][sl]

        nu = 2 * q
        bw = min(3, nu - 1)
        ab = np.zeros((bw + 1, nu))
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
        step = (points[1:] - points[:-1]) * g[-3][:, None]
        step4 = step * g[-1][:, None]
        rhs = np.empty((q, 2, d))
        rhs[:, 0] = _K[4, 0] * step4[:-1] + _K[1, 0] * step4[1:]
        rhs[:, 1] = _K[5, 0] * step[:-1] + _K[2, 0] * step[1:]
        v0, a0 = start
        vf, af = end
        h0, hf = h[0], h[-1]
        rhs[0, 0] -= _K[4, 1] * h0 ** _E[4, 1] * v0 + _K[4, 2] * h0 ** _E[4, 2] * a0
        rhs[0, 1] -= _K[5, 1] * h0 ** _E[5, 1] * v0 + _K[5, 2] * h0 ** _E[5, 2] * a0
        rhs[-1, 0] -= _K[1, 4] * hf ** _E[1, 4] * vf + _K[1, 5] * hf ** _E[1, 5] * af
        rhs[-1, 1] -= _K[2, 4] * hf ** _E[2, 4] * vf + _K[2, 5] * hf ** _E[2, 5] * af
        try:
            self.factor = cholesky_banded(ab, lower=False, check_finite=False)
        except LinAlgError as exc:  # pragma: no cover - H is positive definite
            raise SolverError(f"the composed MJTF system is not positive definite ({exc})"
                              ) from None
        sol = self.solve(rhs.reshape(nu, d)).reshape(q, 2, d)
        z[1, 1:-1] = sol[:, 0]
        z[2, 1:-1] = sol[:, 1]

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
                         norm2: np.ndarray, alpha: np.ndarray, *, gradient: bool = True):
    """Φ = Σ α J_V + (1 − α) τ over transition segments ``seg`` and dΦ/dτ (exact).

    Args:
        fac: the solved composed MJTF.
        seg: indices (k,) of the transition segments (all interior: both ends free).
        vbar: mean velocities v̄ (k, d), m/s (Eq. 4.1).
        norm2: the normalizers |v̄|² (k,), m²/s².
        alpha: weights (k,).

    Returns:
        (Φ, J_V (k,), dΦ/dτ (k,)) — the gradient only when ``gradient``.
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
    return phi, jv, direct - adj
