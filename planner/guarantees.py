"""Numerical guarantees of the planner, in one place: the tests assert them and the README
quotes them. Tolerances are relative to the scale of the quantity unless stated.
"""

#: MJTF (banded) against scipy's ``make_interp_spline(k=5)``, positions and derivatives
#: 1–5, relative to the largest value of each derivative.
MJTF_MATCHES_SCIPY = 1e-10

#: MJTF (banded) against exact rational arithmetic over every accepted neighbouring-
#: duration ratio (≥ `planner.mj.fixed_times.MIN_DURATION_RATIO`): via-point velocities
#: and accelerations relative to their largest value, and J* relative.
MJTF_EXACT_STATES = 1e-7
MJTF_EXACT_COST = 1e-10

#: The banded, Clarabel and OSQP MJTF solvers agree (relative, positions and derivatives).
MJTF_SOLVERS_AGREE = 1e-9

#: An MJTF trajectory passes through its (hard) via points (relative to their extent).
VIA_POINT_ERROR = 1e-12

#: At an MJTO optimum the free components of ∂J*/∂h agree to this relative spread.
MJTO_GRADIENT_SPREAD = 1e-6

#: Where ∂J*/∂h is too imprecise for the spread test (via points on nearly flat stretches,
#: n ≳ 200), an MJTO optimum is certified instead when the exact Newton model of J* on
#: Σh = T is positive definite and predicts a relative decrease below this.
MJTO_PREDICTED_DECREASE = 1e-10

#: MJTO solvers (SNOPT, IPOPT, Newton) reach the same optimal cost (relative).
MJTO_SOLVERS_AGREE = 1e-8
