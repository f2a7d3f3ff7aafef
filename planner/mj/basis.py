"""Constant matrices of the quintic minimum-jerk segment, in normalized local time.

A segment of duration h is written in local time s = (t - t_i)/h ∈ [0, 1] as
x(s) = Σ_j c_j s^j. Its *normalized end state* is
y = (p0, h·v0, h²·a0, p1, h·v1, h²·a1) (position, velocity, acceleration at both ends,
velocity and acceleration scaled to the unit interval). Then

- c = HERMITE @ y                       (Eq. 3.5 of the seed with t_f = 1)
- ½∫₀ʰ x⃛(t)² dt = ½ h⁻⁵ cᵀ G c = ½ h⁻⁵ yᵀ K y   with K = HERMITEᵀ G HERMITE

All entries are small integers or halves, exact in floating point. Working with
normalized coefficients keeps the cost of very short segments precise.
"""

from __future__ import annotations

from math import factorial

import numpy as np

#: Normalized quintic coefficients from the normalized end state (rows c0..c5, columns
#: p0, V0, A0, p1, V1, A1 with V = h·v and A = h²·a).
HERMITE = np.array(
    [
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.5, 0.0, 0.0, 0.0],
        [-10.0, -6.0, -1.5, 10.0, -4.0, 0.5],
        [15.0, 8.0, 1.5, -15.0, 7.0, -1.0],
        [-6.0, -3.0, -0.5, 6.0, -3.0, 0.5],
    ]
)

#: Powers of h that turn physical end states into normalized ones: y = z·h**STATE_POWER.
STATE_POWER = np.array([0, 1, 2, 0, 1, 2])


def jerk_gram(degree: int) -> np.ndarray:
    """G[j, k] = ∫₀¹ (d³sʲ/ds³)(d³sᵏ/ds³) ds for 0 ≤ j, k ≤ degree."""
    g = np.zeros((degree + 1, degree + 1))
    for j in range(3, degree + 1):
        for k in range(3, degree + 1):
            fj = factorial(j) // factorial(j - 3)
            fk = factorial(k) // factorial(k - 3)
            g[j, k] = fj * fk / (j + k - 5)
    return g


#: Jerk Gram matrix of the quintic (Eq. 3.15 with Δt = 1).
G5 = jerk_gram(5)

#: Segment cost in normalized end states: J = ½ h⁻⁵ yᵀ K y.
K = HERMITE.T @ G5 @ HERMITE

#: Exponent of h in each entry of the physical-state Hessian h⁻⁵·D K D (D = diag h^STATE_POWER).
EXPONENT = STATE_POWER[:, None] + STATE_POWER[None, :] - 5


def derivative_matrix(degree: int, order: int) -> np.ndarray:
    """D with (dʳ/dsʳ Σ c_j sʲ) = Σ_j (D c)_j sʲ, shape (degree+1, degree+1)."""
    d = np.zeros((degree + 1, degree + 1))
    for j in range(order, degree + 1):
        d[j - order, j] = factorial(j) / factorial(j - order)
    return d
