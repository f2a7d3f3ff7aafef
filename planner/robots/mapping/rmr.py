"""Iterative inverse kinematics by Resolved Motion Rate (§5.2, Eq. 5.4; Annexes C and D).

Along a pose path X_BT(t_i), each sample is reached from the previous joints q_{i−1} by one
step, then corrected until the task error is below the tolerance. The seed's step is

    Δq = J†T Δx + J†(I − T) J h Δt                               (Eq. 5.4, ``"seed"``)

* J is the TCP Jacobian at q_{i−1} (rows [ω; v], see `planner.robots.kinematics.fk`), J† its
  damped least-squares inverse (Annexe C, `planner.robots.mapping.dls`: exact below ω_cond =
  ω_max, damped above).
* Δx = [log(R_d Rᵀ); p_d − p] is the pose error from the current TCP pose (R, p) to the
  target (R_d, p_d), both in B (rad, m). It contains the path's displacement and any
  residual error, so errors never accumulate: the IK does not drift.
* T is the task projector (6×6, in the Jacobian's row order [ω; v]): ``"full"`` (both
  exact), ``"position"`` (position exact, orientation redundant: the seed's
  T = diag(I, 0) in its [p; φ] order), ``"orientation"`` (the reverse), or your own.
* h (rad/s) is the sum of the null-space criteria (below), evaluated at q_{i−1}. The seed
  writes Eq. 5.4 per step with a dimensionless h; here it is a rate (gains K in 1/s)
  multiplied by the sample step Δt, so the result does not depend on the sampling (the
  seed's form is K·Δt). Keep K·Δt (and K_s·ω_ps·Δt) well below 1.

With a square, invertible J, the first term of Eq. 5.4 gives J Δq = T Δx: the redundant
components are *held* (ω = 0 for ``task="position"``) and move only through h, along the
oblique projector J†(I − T)J. Near a wrist singularity holding the orientation is exactly
what makes q4 and q6 blow up (tested: 330 rad/s on a straight line passing 1 mrad from
q5 = 0, 8.7 rad/s with the damping). The default ``"projected"`` form is the classical one
of Whitney (1969) and Liégeois (1977), which the seed cites:

    Δq = J_T† Δx_T + (I − J_T† J_T) h Δt,     J_T = Uᵀ J, Δx_T = Uᵀ Δx, T = U Uᵀ  (``"projected"``)

it resolves only the task rows (minimum joint motion; the redundant components are free)
and projects h orthogonally onto their null space. On the same line its joint speeds stay
below 0.4 rad/s with the position exact. Both forms are identical for ``task="full"``.

Correction: after the step, Δq = J_T† Δx_T (no null-space term) is repeated — reusing the
inverse while the error falls at least 10× per iteration (the chord method), refreshing it
otherwise — until the task position error is ≤ ``tolerance`` m and the task rotation error
≤ ``tolerance`` rad, or ``max_iterations`` iterations were made in the sample. Away from
singularities the step leaves an error of order ‖Δq‖² (≈ 1e-6 at 1 kHz) and one or two
corrections bring it to ~1e-13. Where damping is active (ω_cond > ω_max) the error cannot
vanish: it is recorded (`RMRResult.converged` is False there), not hidden.

Null-space criteria (each a frozen dataclass; their `start` returns a fresh evaluator):

* `JointLimitAvoidance` (D.1–D.2): h = K_j (q̄ − q), q̄ the middle of each joint range.
* `SingularityAvoidance` (D.3–D.5): h = K_s ω_ps (q_TS − q) while ω_ps > ω_ps,max, else 0;
  q_TS is latched: the last joints at which ω_ps was at or below the threshold.
* `TargetTracking`: h = K (q_target(t_i) − q), toward a sampled joint path (used by the
  mixed Cartesian/joint minimum jerk of §5.4, `planner.robots.mapping.mixed_mj`); optionally with
  the target's rate as a feed-forward term.

RMR is sequential (each sample starts from the previous one): about 50–100 µs per sample
in this implementation (plain-Python kinematics for one sample, numpy SVD), against
≈ 10 µs for the vectorized analytic IK. `planner.robots.mapping.mixed_ik` uses it only near
singularities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from planner._checks import positive, positive_array
from planner.errors import InputError
from planner.robots import validate
from planner.robots.kinematics.fk import Kinematics
from planner.robots.mapping.dls import LAMBDA_MAX, OMEGA_MAX, check_damping

#: Default convergence tolerance of the per-sample corrections: task position error (m)
#: and task rotation error (rad).
RMR_TOLERANCE = 1e-10

#: Default largest number of iterations (step + corrections) per sample.
RMR_MAX_ITERATIONS = 6

#: The seed's ω_ps threshold (§5.3, Annexe D.2).
OMEGA_PS_MAX = 50.0

#: How the task and the null space are resolved (see the module docstring).
FORMULATIONS = ("projected", "seed")

TASKS = {
    "full": np.ones(6),
    "position": np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0]),
    "orientation": np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0]),
}


def task_projector(task) -> np.ndarray:
    """The 6×6 task projector T (rows and columns in the Jacobian's order [ω; v]).

    Args:
        task: ``"full"``, ``"position"`` (position exact, orientation redundant),
            ``"orientation"`` (the reverse), a length-6 diagonal of 0s and 1s, or a
            symmetric idempotent 6×6 matrix (T = Tᵀ = T², within 1e-12).
    """
    if isinstance(task, str):
        if task not in TASKS:
            raise InputError("unknown task", name="task", value=task,
                             valid="'full', 'position', 'orientation', a 0/1 diagonal of "
                                   "length 6 or a 6×6 projector")
        return np.diag(TASKS[task])
    try:
        arr = np.asarray(task, dtype=float)
    except (TypeError, ValueError):
        raise InputError("not numeric", name="task") from None
    if arr.shape == (6,):
        if not np.all((arr == 0) | (arr == 1)):
            raise InputError("a diagonal task projector has entries 0 or 1", name="task",
                             value=arr)
        return np.diag(arr)
    if arr.shape != (6, 6) or not np.isfinite(arr).all():
        raise InputError("must be a 6×6 matrix", name="task", value=arr.shape)
    if np.abs(arr - arr.T).max() > 1e-12 or np.abs(arr @ arr - arr).max() > 1e-12:
        raise InputError("a task projector must be symmetric and idempotent (T = Tᵀ = T²)",
                         name="task", value=float(max(np.abs(arr - arr.T).max(),
                                                      np.abs(arr @ arr - arr).max())))
    return arr.copy()


def _gain(value, name: str) -> np.ndarray:
    try:
        arr = np.broadcast_to(np.asarray(value, dtype=float), (6,)).copy()
    except (TypeError, ValueError):
        raise InputError("must be a number or 6 numbers (1/s)", name=name,
                         value=repr(value)[:60]) from None
    if not np.isfinite(arr).all() or (arr < 0).any():
        raise InputError("gains must be finite and >= 0 (1/s)", name=name, value=arr)
    arr.setflags(write=False)
    return arr


# Null-space criteria --------------------------------------------------------------------
@dataclass(frozen=True)
class JointLimitAvoidance:
    """Joint-limit avoidance (Eqs. D.1–D.2): h = K_j (q̄ − q), q̄ = (q_max + q_min)/2.

    Attributes:
        lower, upper: joint limits, (6,), rad.
        gain: K_j, scalar or (6,), 1/s.
    """

    lower: np.ndarray
    upper: np.ndarray
    gain: np.ndarray = 1.0

    def __post_init__(self):
        for name in ("lower", "upper"):
            arr = np.asarray(getattr(self, name), dtype=float)
            if arr.shape != (6,) or not np.isfinite(arr).all():
                raise InputError("must be 6 finite joint limits (rad)", name=name,
                                 value=arr.shape)
            object.__setattr__(self, name, arr)
        object.__setattr__(self, "gain", _gain(self.gain, "gain"))

    @classmethod
    def of(cls, robot, gain=1.0) -> JointLimitAvoidance:
        """The criterion for a robot's position limits (model file)."""
        lo, hi = robot.joint_limits
        return cls(lower=lo, upper=hi, gain=gain)

    def start(self, q0: np.ndarray):
        middle = 0.5 * (self.lower + self.upper)
        K = self.gain

        def h(i: int, q: np.ndarray, omega_ps: float) -> np.ndarray:
            return K * (middle - q)

        return h


@dataclass(frozen=True)
class SingularityAvoidance:
    """Singularity avoidance (Eqs. D.3–D.5): h = K_s ω_ps (q_TS − q) while
    ω_ps > ``omega_ps_max``, else 0; q_TS is the last joints at which ω_ps was at or below
    the threshold (latched when it is crossed).

    Attributes:
        gain: K_s, scalar or (6,), 1/s (multiplied by ω_ps: keep K_s·ω_ps·Δt < 1).
        omega_ps_max: the threshold on ω_ps = √(ω_cond/ω_mom) (seed: 50).
    """

    gain: np.ndarray = 0.01
    omega_ps_max: float = OMEGA_PS_MAX

    def __post_init__(self):
        object.__setattr__(self, "gain", _gain(self.gain, "gain"))
        object.__setattr__(self, "omega_ps_max", positive(self.omega_ps_max, "omega_ps_max"))

    def start(self, q0: np.ndarray):
        state = {"q_TS": np.array(q0, dtype=float)}
        K, limit = self.gain, self.omega_ps_max

        def h(i: int, q: np.ndarray, omega_ps: float) -> np.ndarray:
            if omega_ps > limit:
                return K * omega_ps * (state["q_TS"] - q)
            state["q_TS"] = q.copy()
            return np.zeros(6)

        return h


@dataclass(frozen=True)
class TargetTracking:
    """Tracking a joint path through the null space: h = K (q_target(t_i) − q), plus the
    target's own rate q̇_target(t_i) when ``rate`` is given (feed-forward: without it the
    null-space motion lags a moving target by about q̇_target/K).

    Attributes:
        target: joint values at the path's samples, (N, 6), rad.
        gain: K, scalar or (6,), 1/s.
        rate: optional q̇_target at the samples, (N, 6), rad/s.
    """

    target: np.ndarray
    gain: np.ndarray = 1.0
    rate: np.ndarray | None = None

    def __post_init__(self):
        arr, _ = validate.joints(self.target, "target")
        arr.setflags(write=False)
        object.__setattr__(self, "target", arr)
        object.__setattr__(self, "gain", _gain(self.gain, "gain"))
        if self.rate is not None:
            rate, _ = validate.joints(self.rate, "rate")
            if rate.shape != arr.shape:
                raise InputError("must have the same shape as target", name="rate",
                                 value=rate.shape, valid=f"shape {arr.shape}")
            rate.setflags(write=False)
            object.__setattr__(self, "rate", rate)

    def start(self, q0: np.ndarray):
        target, K, rate = self.target, self.gain, self.rate

        if rate is None:
            def h(i: int, q: np.ndarray, omega_ps: float) -> np.ndarray:
                return K * (target[i] - q)
        else:
            def h(i: int, q: np.ndarray, omega_ps: float) -> np.ndarray:
                return rate[i] + K * (target[i] - q)

        return h


# Result -----------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class RMRResult:
    """Joints along a path from RMR and what happened at each sample.

    Attributes:
        times: (N,), s.
        q: joints, (N, 6), rad.
        task: the task projector T, (6, 6).
        position_error: ‖p_d − p(q)‖ at each sample, (N,), m (all components, redundant
            ones included: with ``task="orientation"`` this is the position drift).
        rotation_error: rotation angle of R_d R(q)ᵀ, (N,), rad (likewise).
        converged: the task error met the tolerance, (N,) bool.
        iterations: iterations used per sample, (N,).
        condition: ω_cond of J at q, (N,).
        omega_ps: ω_ps of J at q (Eq. D.4), (N,).
        damped: damping was active (ω_cond > ω_max) at q, (N,) bool.
        speed_limited: the joint step was scaled down to ``max_joint_speed``, (N,) bool.
        tolerance: the convergence tolerance used (m and rad).
    """

    times: np.ndarray
    q: np.ndarray
    task: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    condition: np.ndarray
    omega_ps: np.ndarray
    damped: np.ndarray
    speed_limited: np.ndarray
    tolerance: float

    @property
    def task_error(self) -> np.ndarray:
        """The larger of the task components' errors per sample, (N,) (m or rad)."""
        d = np.diag(self.task)
        rot = self.rotation_error if d[:3].any() else np.zeros_like(self.rotation_error)
        pos = self.position_error if d[3:].any() else np.zeros_like(self.position_error)
        return np.maximum(rot, pos)


# The stepper ----------------------------------------------------------------------------
@dataclass(eq=False)
class Stepper:
    """One RMR solve per sample along a pose path; records the per-sample diagnostics.

    Used by `track` and by `planner.robots.mapping.mixed_ik` (which runs it on sub-intervals).
    Build it, call `start(i, q)` at the first sample of a run, then `solve(i)` for each
    following sample.
    """

    kin: Kinematics
    times: np.ndarray
    X: np.ndarray
    T: np.ndarray
    criteria: tuple = ()
    omega_max: float = OMEGA_MAX
    lambda_max: float = LAMBDA_MAX
    tolerance: float = RMR_TOLERANCE
    max_iterations: int = RMR_MAX_ITERATIONS
    max_joint_speed: np.ndarray | None = None
    formulation: str = "projected"
    _fk: object = field(init=False, repr=False)

    def __post_init__(self):
        self.omega_max, self.lambda_max = check_damping(self.omega_max, self.lambda_max)
        self.tolerance = positive(self.tolerance, "tolerance", "m and rad")
        if int(self.max_iterations) != self.max_iterations or self.max_iterations < 1:
            raise InputError("must be a positive integer", name="max_iterations",
                             value=self.max_iterations)
        if self.max_joint_speed is not None:
            self.max_joint_speed = positive_array(self.max_joint_speed, "max_joint_speed",
                                                  (6,), "rad/s")
        N = self.times.size
        self.q = np.full((N, 6), np.nan)
        self.position_error = np.full(N, np.nan)
        self.rotation_error = np.full(N, np.nan)
        self.converged = np.zeros(N, dtype=bool)
        self.iterations = np.zeros(N, dtype=np.int64)
        self.condition = np.full(N, np.nan)
        self.omega_ps = np.full(N, np.nan)
        self.damped = np.zeros(N, dtype=bool)
        self.speed_limited = np.zeros(N, dtype=bool)
        self._fk = self.kin.single()
        self._task_rot = bool(np.diag(self.T)[:3].any()) or not np.allclose(
            self.T, np.diag(np.diag(self.T)))
        self._task_pos = bool(np.diag(self.T)[3:].any()) or not np.allclose(
            self.T, np.diag(np.diag(self.T)))
        if self.formulation not in FORMULATIONS:
            raise InputError("unknown RMR formulation", name="formulation",
                             value=self.formulation, valid=", ".join(FORMULATIONS))
        self._null = np.eye(6) - self.T
        self._full = bool(np.abs(self._null).max() <= 1e-12)
        self._has_null = not self._full and bool(self.criteria)
        # Orthonormal basis U of the task space (T = U Uᵀ), for the projected form.
        w, vecs = np.linalg.eigh(self.T)
        self._U = vecs[:, w > 0.5]
        self._h = []
        self._Rd = self.X[:, :3, :3]
        self._pd = self.X[:, :3, 3]

    # Public -----------------------------------------------------------------------------
    def start(self, i: int, q: np.ndarray) -> np.ndarray:
        """Begin a run at sample i from joints q (rad): criteria are (re)started and q is
        corrected onto the task at sample i. Returns the joints recorded for sample i."""
        q = np.array(q, dtype=float)
        self._h = [c.start(q) for c in self.criteria]
        self._q = q
        self._eval(q)
        self._cache = self._pinv()
        return self._converge(i, None)

    def solve(self, i: int) -> np.ndarray:
        """Joints at sample i from the previous sample's (Eq. 5.4 step, then corrections)."""
        dt = float(self.times[i] - self.times[i - 1])
        return self._converge(i, dt)

    # Internals --------------------------------------------------------------------------
    def _eval(self, q: np.ndarray) -> None:
        X, J = self._fk(q)
        self._X, self._J = X, J

    def _pinv(self) -> _Inverse:
        """The damped inverse used for the step at the current J, with ω_cond, ω_ps."""
        J = self._J
        if self._full or self.formulation == "seed":
            U, s, Vt = np.linalg.svd(J)
            cond, ps = _measures(s)
            lam2 = self._damping(cond)
            inv = s / (s * s + lam2) if lam2 > 0 else 1.0 / s
            Jp = (Vt.T * inv) @ U.T
            if self._full:
                return _Inverse(task=Jp, null=None, cond=cond, ps=ps, damped=lam2 > 0)
            return _Inverse(task=Jp @ self.T, null=Jp @ self._null @ J, cond=cond, ps=ps,
                            damped=lam2 > 0)
        # Projected: the task rows J_T = Uᵀ J (k × 6), their damped inverse, and the
        # orthogonal projector onto their null space (Whitney 1969, Liégeois 1977).
        cond, ps = _measures(np.linalg.svd(J, compute_uv=False))
        JT = self._U.T @ J
        U, s, Vt = np.linalg.svd(JT, full_matrices=False)
        cond_T = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
        lam2 = self._damping(cond_T)
        inv = s / (s * s + lam2) if lam2 > 0 else 1.0 / s
        JTp = (Vt.T * inv) @ U.T
        return _Inverse(task=JTp @ self._U.T, null=np.eye(6) - JTp @ JT, cond=cond, ps=ps,
                        damped=lam2 > 0)

    def _damping(self, cond: float) -> float:
        # Eq. C.3 (modified), as `planner.robots.mapping.dls.condition_damping`, for one value.
        if cond < self.omega_max:
            return 0.0
        return (1.0 - (self.omega_max / cond) ** 2) * self.lambda_max**2

    def _error(self, i: int) -> tuple[np.ndarray, float, float]:
        X = self._X
        e = np.empty(6)
        e[:3], angle = _rotation_error(self._Rd[i], X[:3, :3])
        e[3:] = self._pd[i] - X[:3, 3]
        return e, angle, float(np.sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]))

    def _converge(self, i: int, dt: float | None) -> np.ndarray:
        q_prev = self._q
        e, rot, pos = self._error(i)
        inv = self._cache  # at q_{i−1}
        tol = self.tolerance
        it = 0
        limited = False
        last = math.inf
        while True:
            task_err = max(rot if self._task_rot else 0.0, pos if self._task_pos else 0.0)
            if (it > 0 or dt is None) and task_err <= tol:
                break
            if it >= self.max_iterations:
                break
            if it > 0 and task_err > 0.1 * last:
                inv = self._pinv()  # the chord converges too slowly: refresh the inverse
            last = task_err
            dq = inv.task @ e
            if it == 0 and dt is not None and self._has_null:
                h = sum(f(i, self._q, inv.ps) for f in self._h)
                dq = dq + (inv.null @ h) * dt
            q = self._q + dq
            if dt is not None and self.max_joint_speed is not None:
                step = q - q_prev
                ratio = float(np.max(np.abs(step) / (self.max_joint_speed * dt)))
                if ratio > 1.0:
                    q = q_prev + step / ratio
                    limited = True
            self._q = q
            self._eval(q)
            e, rot, pos = self._error(i)
            it += 1
            if limited:
                break
        # Diagnostics at the final joints of sample i (and the inverse for the next step).
        self._cache = inv = self._pinv()
        self.q[i] = self._q
        self.position_error[i] = pos
        self.rotation_error[i] = rot
        self.converged[i] = max(rot if self._task_rot else 0.0,
                                pos if self._task_pos else 0.0) <= tol
        self.iterations[i] = it
        self.condition[i] = inv.cond
        self.omega_ps[i] = inv.ps
        self.damped[i] = inv.damped
        self.speed_limited[i] = limited
        return self._q

    def result(self) -> RMRResult:
        out = RMRResult(times=self.times, q=self.q, task=self.T,
                        position_error=self.position_error,
                        rotation_error=self.rotation_error, converged=self.converged,
                        iterations=self.iterations, condition=self.condition,
                        omega_ps=self.omega_ps, damped=self.damped,
                        speed_limited=self.speed_limited, tolerance=self.tolerance)
        for arr in (out.q, out.position_error, out.rotation_error, out.converged,
                    out.iterations, out.condition, out.omega_ps, out.damped,
                    out.speed_limited):
            arr.setflags(write=False)
        return out


@dataclass(frozen=True, eq=False)
class _Inverse:
    """What one step needs: Δq = task @ Δx + (null @ h) Δt, and the measures at J."""

    task: np.ndarray
    null: np.ndarray | None
    cond: float
    ps: float
    damped: bool


def _measures(s: np.ndarray) -> tuple[float, float]:
    """ω_cond and ω_ps (Eq. D.4) from singular values, largest first."""
    cond = float(s[0] / s[-1]) if s[-1] > 0 else math.inf
    mom = float(np.prod(s))
    return cond, (math.sqrt(cond / mom) if mom > 0 else math.inf)


def _rotation_error(Rd: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, float]:
    """log(R_d Rᵀ) in B (rad) and its angle, for one pair of rotations (plain floats)."""
    a = Rd.tolist()
    b = R.tolist()
    A = [[a[r][0] * b[c][0] + a[r][1] * b[c][1] + a[r][2] * b[c][2] for c in range(3)]
         for r in range(3)]
    wx, wy, wz = 0.5 * (A[2][1] - A[1][2]), 0.5 * (A[0][2] - A[2][0]), \
        0.5 * (A[1][0] - A[0][1])
    s = math.sqrt(wx * wx + wy * wy + wz * wz)
    c = 0.5 * (A[0][0] + A[1][1] + A[2][2] - 1.0)
    th = math.atan2(s, c)
    if s < 1e-3 and c < 0:  # near π: the robust vectorized path
        from planner.robots.kinematics.so3 import log_so3

        r = log_so3(np.array(A))
        return r, float(np.linalg.norm(r))
    f = 1.0 + th * th / 6.0 if s < 1e-6 else th / s
    return np.array([f * wx, f * wy, f * wz]), th


def track(robot, times, X_BT, q_start, *, task="full", criteria=(),
          formulation: str = "projected", omega_max: float = OMEGA_MAX,
          lambda_max: float = LAMBDA_MAX, tolerance: float = RMR_TOLERANCE,
          max_iterations: int = RMR_MAX_ITERATIONS, max_joint_speed=None) -> RMRResult:
    """Iterative IK along a pose path by Resolved Motion Rate (Eq. 5.4).

    Args:
        robot: a `planner.robots.model.robot.Robot` (with a DH table).
        times: sample times, (N,), strictly increasing, s.
        X_BT: target TCP poses, (N, 4, 4), m.
        q_start: joints at t0 (rad, (6,)); corrected onto the task at the first sample.
        task: the task projector (see `task_projector`).
        criteria: null-space criteria (`JointLimitAvoidance`, `SingularityAvoidance`,
            `TargetTracking`, or any object with ``start(q0) -> h(i, q, omega_ps)``);
            their h (rad/s) are summed. Ignored with ``task="full"`` (no redundancy).
        formulation: ``"projected"`` (default) or ``"seed"`` (Eq. 5.4 as printed); the
            same for ``task="full"``. See the module docstring.
        omega_max, lambda_max: damped least squares (Annexe C).
        tolerance: convergence tolerance of the task error per sample (m and rad).
        max_iterations: iterations (step + corrections) allowed per sample.
        max_joint_speed: optional cap (rad/s, scalar or (6,)) on each joint's step per
            sample; where it acts the sample is reported `speed_limited` and may not
            converge. Default: no cap.

    Returns:
        An `RMRResult` (never NaN; samples that did not converge are flagged).
    """
    X, _ = validate.poses(X_BT)
    t = validate.times(times, X.shape[0])
    q0 = validate.joint_vector(q_start, "q_start")
    stepper = Stepper(kin=Kinematics.of(robot), times=t, X=X, T=task_projector(task),
                      criteria=tuple(criteria), omega_max=omega_max, lambda_max=lambda_max,
                      tolerance=tolerance, max_iterations=max_iterations,
                      max_joint_speed=max_joint_speed, formulation=formulation)
    stepper.start(0, q0)
    for i in range(1, t.size):
        stepper.solve(i)
    return stepper.result()


__all__ = [
    "OMEGA_PS_MAX",
    "RMR_MAX_ITERATIONS",
    "RMR_TOLERANCE",
    "JointLimitAvoidance",
    "RMRResult",
    "SingularityAvoidance",
    "Stepper",
    "TargetTracking",
    "task_projector",
    "track",
]
