"""Damped least squares (Annexe C) and the singularity measures of Annexe D.

The pseudo-inverse of a Jacobian J = U Σ Vᵀ is J† = V Σ† Uᵀ. Near a singularity the
smallest singular value σ_n → 0 and 1/σ_n explodes; Chiaverini et al. (1994) damp every
inverted singular value as σ_i / (σ_i² + λ²). The seed replaces their fixed threshold on
σ_n by one on the condition number ω_cond = σ_1/σ_n (Eq. C.3 modified):

    λ² = 0                                    if ω_cond < ω_max,
    λ² = (1 − (ω_max/ω_cond)²) · λ_max²        otherwise,

with ω_max = 1000 and λ_max = 0.04 (the seed's values). λ² is continuous in ω_cond (0 at
ω_max), so the damped inverse is continuous along a path. Below ω_max, J† is the exact
Moore–Penrose pseudo-inverse (J⁻¹ for a square, full-rank J).

Singularity measures (Annexe D, Eq. D.4): ω_cond = σ_1/σ_m ≥ 1, the manipulability
ω_mom = √det(JJᵀ) = σ_1⋯σ_m, and ω_ps = √(ω_cond/ω_mom), which grows without bound at a
singularity. All are computed from the singular values of J as given: with the planner's
Jacobian (rows [ω; v] in rad/s and m/s per rad/s) they are in the seed's units (its σ_1 =
1.817 at the FANUC's start pose of Fig. C.1; ours is 1.80 at typical poses).

Everything is vectorized over a leading sample axis; pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InputError

#: The seed's condition-number threshold above which damping starts (Annexe C).
OMEGA_MAX = 1000.0

#: The seed's largest damping factor λ_max (Chiaverini et al. 1994), same unit as σ.
LAMBDA_MAX = 0.04


@dataclass(frozen=True, eq=False)
class DampedInverse:
    """A damped pseudo-inverse and the quantities it was built from.

    Attributes:
        pinv: J†, shape (..., n, m) for J of shape (..., m, n).
        sigma: singular values of J, largest first, shape (..., min(m, n)).
        condition: ω_cond = σ_1/σ_min, shape (...); +inf where σ_min = 0.
        damping: λ² applied, shape (...) (0 where ω_cond < ω_max).
    """

    pinv: np.ndarray
    sigma: np.ndarray
    condition: np.ndarray
    damping: np.ndarray

    @property
    def damped(self) -> np.ndarray:
        """Where damping was applied (λ² > 0), shape (...) bool."""
        return self.damping > 0


@dataclass(frozen=True, eq=False)
class SingularityMeasures:
    """Annexe D's indicators of a singularity, each of shape (...).

    Attributes:
        condition: ω_cond = σ_1/σ_min ≥ 1 (+inf at an exact singularity).
        manipulability: ω_mom = σ_1⋯σ_min = √det(JJᵀ).
        omega_ps: √(ω_cond/ω_mom) (+inf at an exact singularity).
    """

    condition: np.ndarray
    manipulability: np.ndarray
    omega_ps: np.ndarray


def check_damping(omega_max: float, lambda_max: float) -> tuple[float, float]:
    """The damping parameters as floats, checked: ω_max finite ≥ 1, λ_max finite ≥ 0."""
    omega_max, lambda_max = float(omega_max), float(lambda_max)
    if not (np.isfinite(omega_max) and omega_max >= 1.0):
        raise InputError("condition-number threshold must be a finite number >= 1",
                         name="omega_max", value=omega_max, valid=">= 1 (seed: 1000)")
    if not (np.isfinite(lambda_max) and lambda_max >= 0.0):
        raise InputError("largest damping must be finite and >= 0", name="lambda_max",
                         value=lambda_max, valid=">= 0 (seed: 0.04)")
    return omega_max, lambda_max


def _matrices(J) -> np.ndarray:
    try:
        arr = np.asarray(J, dtype=float)
    except (TypeError, ValueError):
        raise InputError("not numeric", name="J") from None
    if arr.ndim < 2:
        raise InputError("must be a matrix or a stack of matrices", name="J",
                         value=arr.shape, valid="shape (..., m, n)")
    if not np.isfinite(arr).all():
        raise InputError("must be finite", name="J")
    return arr


def condition_damping(condition, *, omega_max: float = OMEGA_MAX,
                      lambda_max: float = LAMBDA_MAX) -> np.ndarray:
    """λ² of Eq. C.3 (modified) for condition numbers ω_cond (any shape)."""
    omega_max, lambda_max = check_damping(omega_max, lambda_max)
    c = np.asarray(condition, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.isfinite(c), omega_max / c, 0.0)
    return np.where(c < omega_max, 0.0, (1.0 - ratio**2) * lambda_max**2)


def damped_pinv(J, *, omega_max: float = OMEGA_MAX,
                lambda_max: float = LAMBDA_MAX) -> DampedInverse:
    """The damped least-squares inverse of J (Annexe C), vectorized over leading axes.

    Args:
        J: Jacobian(s), shape (m, n) or (..., m, n).
        omega_max: condition number at which damping starts (dimensionless, ≥ 1).
        lambda_max: damping factor reached at an exact singularity (unit of σ).

    Returns:
        A `DampedInverse`; ``pinv`` has shape (..., n, m).
    """
    omega_max, lambda_max = check_damping(omega_max, lambda_max)
    arr = _matrices(J)
    U, s, Vt = np.linalg.svd(arr, full_matrices=False)
    condition = _condition(s)
    lam2 = condition_damping(condition, omega_max=omega_max, lambda_max=lambda_max)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = s**2 + lam2[..., None]
        inv = np.where(denom > 0, s / np.where(denom > 0, denom, 1.0), 0.0)
    pinv = np.swapaxes(Vt, -1, -2) @ (inv[..., :, None] * np.swapaxes(U, -1, -2))
    return DampedInverse(pinv=pinv, sigma=s, condition=condition, damping=lam2)


def singularity_measures(J=None, *, sigma=None) -> SingularityMeasures:
    """ω_cond, ω_mom and ω_ps (Eq. D.4) of J (..., m, n), or of its singular values
    ``sigma`` (..., k) (largest first) when they are already known."""
    if sigma is None:
        if J is None:
            raise InputError("give J or sigma", name="J")
        sigma = np.linalg.svd(_matrices(J), compute_uv=False)
    s = np.asarray(sigma, dtype=float)
    condition = _condition(s)
    manipulability = np.prod(s, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        omega_ps = np.where(manipulability > 0, np.sqrt(condition / manipulability), np.inf)
    return SingularityMeasures(condition=condition, manipulability=manipulability,
                               omega_ps=omega_ps)


def _condition(s: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(s[..., -1] > 0, s[..., 0] / np.where(s[..., -1] > 0, s[..., -1], 1.0),
                        np.inf)
