"""The planner's numerical contract, in one place: every tolerance the code relies on or
promises. The tests assert each one (tests/test_tolerances.py checks that every constant
here is used by a test), and the README's "Numerical guarantees" table is generated from
this module by ``python tools/gen_docs.py``.

Each constant is documented by the ``#:`` comment above it; relative tolerances are
relative to the scale of the quantity unless stated. Angles in radians, lengths in metres.
"""

# Minimum jerk (planner.mj) ------------------------------------------------------------

#: MJTF (banded) against scipy's ``make_interp_spline(k=5)``, positions and derivatives
#: 1–5, relative to the largest value of each derivative.
MJTF_MATCHES_SCIPY = 1e-10

#: MJTF (banded) against exact rational arithmetic over every accepted neighbouring-
#: duration ratio (≥ `planner.mj.banded.MIN_DURATION_RATIO`): via-point velocities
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

# Robots: poses, inverse kinematics, limits (planner.robots) ----------------------------

#: A pose is accepted as rigid when ‖RᵀR − I‖∞ ≤ RIGID_TOL, |det R − 1| ≤ RIGID_TOL and its
#: last row is exactly [0, 0, 0, 1].
RIGID_TOL = 1e-9

#: Analytic IK round trip, guaranteed on every valid branch away from the reach boundary:
#: ‖p(FK(IK(X))) − p(X)‖ ≤ IK_POSITION_TOL (m) and the rotation angle of
#: R(FK(IK(X)))ᵀ R(X) ≤ IK_ROTATION_TOL (rad).
IK_POSITION_TOL = 1e-9
IK_ROTATION_TOL = 1e-9

#: |cos| of the elbow angle may exceed 1 by this much (rounding) and still count as reachable
#: (it is clipped to ±1: the arm is fully stretched or folded).
REACH_TOL = 1e-12

#: Wrist singularity: when sin(q5) (the norm √(Q13² + Q23²) of the wrist matrix) is below
#: this, q4 is taken from the reference and q6 absorbs the rest of the rotation.
WRIST_SINGULAR_TOL = 1e-12

#: Shoulder singularity: when the wrist centre is this close (m) to the J1 axis, q1 is taken
#: from the reference.
SHOULDER_SINGULAR_TOL = 1e-12

#: A joint value counts as within its limits when lower − LIMIT_TOL ≤ q ≤ upper + LIMIT_TOL.
LIMIT_TOL = 1e-9

#: Solution choice: a step where some joint changes by more than this (rad) between two
#: samples is reported as a jump (a discontinuity the arm cannot follow).
JUMP_THRESHOLD = 1.5707963267948966

# Robots: mapping, RMR and dynamics ---------------------------------------------------

#: Closed-form Jacobian (rows [ω; v]) against Drake's `CalcJacobianSpatialVelocity`,
#: absolute (entries are O(1) m and dimensionless).
JACOBIAN_TOL = 1e-12

#: Closed-form J̇q̇ against Drake's `CalcBiasSpatialAcceleration`, relative to ‖q̇‖².
BIAS_RTOL = 1e-12

#: Vectorized RNEA against Drake's `CalcInverseDynamics`, relative to the largest |τ|.
RNEA_RTOL = 1e-12

#: `map_trajectory` with the analytic IK: FK(q) equals the input poses, position (m) and
#: rotation angle (rad).
MAPPING_POSE_TOL = 1e-9

#: `map_trajectory`: J q̇ = ẋ where J is well conditioned, relative to max |ẋ|.
MAPPING_RATE_RTOL = 1e-9
