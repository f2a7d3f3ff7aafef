"""Cartesian → joint mapping of a trajectory, with a report of the limits it exceeds.

`map_trajectory` samples a position `planner.mj.Trajectory` (3-D, m) and an orientation
description (`planner.robots.kinematics.orientation`) every ``dt`` seconds, solves the inverse
kinematics continuously along the whole path, and returns the joints with their
derivatives and torques (Annexes B and E):

    q̇ = J† ẋ,        q̈ = J† (ẍ − J̇ q̇),        τ = M(q) q̈ + C(q, q̇) q̇ − τ_g(q)

with ẋ = [ω; v] and ẍ = [α; a] the TCP's spatial velocity and acceleration in B (the
Jacobian's row order). J, J̇q̇ and τ are the closed-form, vectorized ones of
`planner.robots.kinematics.fk` and `planner.robots.dynamics` (tested equal to Drake's). Where J is
well conditioned (ω_cond below the damping threshold) J† = J⁻¹ exactly, so J q̇ = ẋ.

IK (``ik``): ``"analytic"`` — the closed-form solutions, one branch followed continuously
(start by ``branch``: ``"offline"`` = least e_i of Eq. 5.3, ``"online"`` = nearest to
``q_start`` within limits, or a branch number); or ``"mixed"`` — `planner.robots.mapping.mixed_ik`,
RMR near singularities (§5.3). The joints are never saturated: a position beyond a limit is
reported, like every other limit.

Failures are errors, never NaN: a pose out of reach raises `UnreachableError`, a singular
configuration (analytic: ω_cond > ``singular_condition``; mixed: an RMR tracking error above
``tracking_tolerance``) or a discontinuity (a joint jumping more than the jump threshold
between two samples) raises `SingularityError`; each carries the time (s) and the pose.

Limits (`Limits`): positions (and coupled limits such as FANUC's J3 = q3 − q2) and speeds
come from the model file; no acceleration or torque limits are published for either arm
(the URDFs carry no effort limits): joint accelerations are checked against the registry's
estimates (`planner.robots.registry`), torques only when supplied (``Limits.of(robot,
acceleration=…, torque=…)``); the report says what it could not check. The TCP's linear
acceleration along the commanded path (the sampled ẍ, exact) is checked against
``Limits.tcp_acceleration`` (default 1 g). q̈ = J⁻¹(ẍ − J̇q̇) is exact on the sampled path
too (no differencing), except on samples where RMR was damped or stopped by its speed
cap, where q̇ and q̈ are central differences of q.
"""

from __future__ import annotations

import functools
import os
import weakref
from dataclasses import dataclass, field

import numpy as np

from planner._blas import single_blas_thread
from planner._checks import positive
from planner.errors import InputError, LimitError, SingularityError, UnreachableError
from planner.robots import validate
from planner.robots.kinematics.fk import Kinematics
from planner.robots.kinematics.ik import BRANCH_NAMES
from planner.robots.kinematics.orientation import as_orientation
from planner.robots.kinematics.so3 import log_so3
from planner.robots.mapping.choice import reachable_everywhere
from planner.robots.mapping.dls import LAMBDA_MAX, OMEGA_MAX
from planner.robots.mapping.limits import LimitReport, check_limits
from planner.robots.mapping.rmr import OMEGA_PS_MAX
from planner.robots.mapping.tracking import Tracks, choose_start
from planner.robots.model.limits import Limits
from planner.tolerances import JUMP_THRESHOLD

#: Default sampling step of the mapping, s (1 kHz).
DEFAULT_DT = 1e-3

#: Default largest TCP error (m, and rad) accepted from RMR in the mixed IK.
TRACKING_TOLERANCE = 1e-6


def _check_robot(robot) -> None:
    from planner.robots.model.robot import Robot

    if not isinstance(robot, Robot):
        hint = (f"; load it first: planner.robots.load({robot!r})"
                if isinstance(robot, (str, os.PathLike)) else "")
        raise InputError(f"must be a loaded robot (planner.robots.Robot){hint}",
                         name="robot", value=type(robot).__name__)


# The mapping ------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """A Cartesian trajectory mapped to joint space, sampled every ``dt``.

    Attributes:
        robot_name, joint_names: the arm.
        times: (N,), s.
        q, qd, qdd: joints and their derivatives, (N, 6), rad, rad/s, rad/s².
        tau: joint torques (inverse dynamics, gravity included, no friction; the payload
            when one was given), (N, 6), N·m.
        X_BT: the target TCP poses, (N, 4, 4), m.
        velocity, acceleration: the TCP's spatial velocity [ω; v] and acceleration [α; a]
            in B, (N, 6) (rad/s, m/s; rad/s², m/s²).
        position_error, rotation_error: |FK(q) − X_BT| per sample, (N,), m and rad.
        condition: ω_cond of J at q, (N,).
        branch: analytic branch label per sample, (N,) (−1 where RMR was used).
        rmr_active: samples solved by RMR (mixed IK), (N,) bool.
        derivatives_from_differences: samples whose q̇, q̈ are finite differences of q
            (RMR samples with damping active or not converged, where J† ẋ is not the motion
            produced), (N,) bool.
        ik: ``"analytic"`` or ``"mixed"``.
        start_branch: the branch at t0; ``errors``: e_i of the offline choice or None.
        report: the `LimitReport`.
        timings: wall-clock seconds per stage of the mapping (for benchmarks).
    """

    robot_name: str
    joint_names: tuple[str, ...]
    times: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    X_BT: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    condition: np.ndarray
    branch: np.ndarray
    rmr_active: np.ndarray
    derivatives_from_differences: np.ndarray
    ik: str
    start_branch: int
    errors: np.ndarray | None
    report: LimitReport
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def dt(self) -> float:
        return float(self.times[1] - self.times[0]) if self.times.size > 1 else 0.0

    def summary(self) -> str:
        lines = [f"{self.robot_name}: {self.times.size} samples over "
                 f"{self.times[-1] - self.times[0]:.3f} s, IK {self.ik}, start branch "
                 f"{self.start_branch} ({BRANCH_NAMES[self.start_branch]})",
                 f"  TCP error max {self.position_error.max():.2e} m, "
                 f"{self.rotation_error.max():.2e} rad; max condition "
                 f"{self.condition.max():.3g}"]
        if self.rmr_active.any():
            lines.append(f"  RMR on {100 * self.rmr_active.mean():.1f}% of the samples")
        lines.append(self.report.summary())
        return "\n".join(lines)


def _at_one_blas_thread(mapping):
    """``mapping`` run with BLAS held at one thread (`planner._blas.single_blas_thread`).
    Its large products over every sample (poses, coupled limits) woke OpenBLAS's second
    thread: on a busy 2-CPU machine the page's mapping took 1.9 s of CPU instead of 1.5 s.
    The numbers are the same (the threads share out the products' outputs, each summed
    whole by one thread; tested)."""

    @functools.wraps(mapping)
    def run(*args, **kwargs):
        with single_blas_thread():
            return mapping(*args, **kwargs)

    return run


@_at_one_blas_thread
def map_trajectory(robot, position, orientation, *, dt: float = DEFAULT_DT,
                   ik: str = "analytic", branch="offline", q_start=None,
                   limits: Limits | None = None, on_limit: str = "report",
                   singular_condition: float = OMEGA_MAX,
                   tracking_tolerance: float = TRACKING_TOLERANCE,
                   switch: str = "condition", switch_condition: float | None = None,
                   omega_ps_max: float = OMEGA_PS_MAX, lambda_max: float = LAMBDA_MAX,
                   max_joint_speed=None,
                   jump_threshold: float = JUMP_THRESHOLD,
                   payload=None) -> JointTrajectory:
    """Map a Cartesian trajectory to joints, sampled every ``dt`` (see the module docstring).

    Args:
        robot: a `planner.robots.model.robot.Robot` (with a DH table; its TCP is the tool point).
        position: the TCP position, a 3-D `planner.mj.Trajectory` in B, m.
        orientation: the tool orientation R_BT: one rotation (constant), a
            ``(times, rotations)`` pair or `KeyOrientations` (minimum-jerk keys by default),
            a function of time, or a `FunctionOrientation`
            (`planner.robots.kinematics.orientation`). It must cover the position's time interval.
        dt: sampling step, s (the end time is always included).
        ik: ``"analytic"`` or ``"mixed"`` (RMR near singularities, §5.3).
        branch: start branch rule, ``"offline"`` (Eq. 5.3), ``"online"`` or 0…7.
        q_start: joints before t0 (rad), for the start choice; default zero.
        limits: what to check (default `Limits.of(robot)`: positions and speeds).
        on_limit: ``"report"`` (default) or ``"raise"`` (`LimitError` for the earliest
            violation, with its time and joint).
        singular_condition: analytic IK: ω_cond of J above this is a `SingularityError`
            (default ω_max = 1000, where damped least squares would start); mixed IK: the
            damping threshold ω_max of its RMR.
        tracking_tolerance: mixed IK: a TCP error above this (m, and rad) is a
            `SingularityError`.
        switch, switch_condition, omega_ps_max: mixed IK switching rule and thresholds
            (see `planner.robots.mapping.mixed_ik.mixed_ik`: by default RMR takes over where the
            condition number exceeds ω_max / 2; ``switch="omega_ps"`` is the seed's
            ω_ps > 50).
        lambda_max: mixed IK damping (Annexe C).
        max_joint_speed: mixed IK: optional cap on the RMR joint steps (rad/s), see
            `planner.robots.mapping.mixed_ik.mixed_ik`.
        jump_threshold: a joint step above this (rad) between samples is a discontinuity.
        payload: ``(mass kg, p_FP (3,) m)``: a point mass fixed in the flange frame F (a
            tool), included in the torques; ``None``: none.

    Raises:
        InputError: malformed inputs (names the value and the valid range).
        UnreachableError: a pose out of reach (time and pose of the first).
        SingularityError: a singular configuration or a discontinuity (time and pose).
        LimitError: with ``on_limit="raise"``, the earliest limit violation.
    """
    _check_robot(robot)
    if ik not in ("analytic", "mixed"):
        raise InputError("unknown IK", name="ik", value=ik, valid="'analytic' or 'mixed'")
    if on_limit not in ("report", "raise"):
        raise InputError("unknown policy", name="on_limit", value=on_limit,
                         valid="'report' or 'raise'")
    if limits is not None and not isinstance(limits, Limits):
        raise InputError("must be a planner.robots.Limits (e.g. Limits.of(robot, "
                         "acceleration=..., torque=...)) or None", name="limits",
                         value=type(limits).__name__)
    # NaN thresholds would switch the safety checks off (every comparison with NaN is
    # False); negative ones would blame the path for the caller's mistake.
    singular_condition = positive(singular_condition, "singular_condition")
    tracking_tolerance = positive(tracking_tolerance, "tracking_tolerance", "m and rad")
    jump_threshold = positive(jump_threshold, "jump_threshold", "rad")
    clock = _Clock()
    t, p, v, a = _sample_position(position, dt)
    clock.lap("sample position")
    o = _orientation_samples(orientation, t)
    clock.lap("orientation")
    N = t.size
    X = np.zeros((N, 4, 4))
    X[:, :3, :3] = o.R
    X[:, :3, 3] = p
    X[:, 3, 3] = 1.0
    V = np.concatenate([o.angular_velocity, v], axis=1)
    A = np.concatenate([o.angular_acceleration, a], axis=1)
    start = np.zeros(6) if q_start is None else validate.joint_vector(q_start, "q_start")
    kin = Kinematics.of(robot)
    if ik == "analytic":
        q, labels, start_branch, errors = _analytic(robot, t, X, start, branch,
                                                    jump_threshold, clock)
        rmr = np.zeros(N, dtype=bool)
        damped = np.zeros(N, dtype=bool)
    else:
        from planner.robots.mapping.mixed_ik import SWITCH_CONDITION, mixed_ik

        m = mixed_ik(robot, t, X, q_start=start, branch=branch, switch=switch,
                     switch_condition=(SWITCH_CONDITION if switch_condition is None
                                       else switch_condition),
                     omega_ps_max=omega_ps_max,
                     omega_max=singular_condition, lambda_max=lambda_max,
                     jump_threshold=jump_threshold, max_joint_speed=max_joint_speed)
        bad = (m.position_error > tracking_tolerance) | (m.rotation_error > tracking_tolerance)
        if bad.any():
            i = int(np.argmax(bad))
            raise SingularityError(
                f"the path passes too close to a singularity: RMR with damped least "
                f"squares deviates by {m.position_error[i]:.3g} m and "
                f"{m.rotation_error[i]:.3g} rad (tracking tolerance {tracking_tolerance:g}); "
                f"move the path away, or raise tracking_tolerance to accept the deviation",
                time=float(t[i]), pose=X[i])
        q, labels, start_branch, errors = m.q, m.branch, m.start_branch, m.errors
        # Where RMR was damped or did not converge (speed cap), J† ẋ is not the motion it
        # produced: those samples' rates are differences of q.
        rmr, damped = m.rmr_active, m.damped | (m.rmr_active & ~m.converged)
        clock.lap("mixed IK")
    steps = np.abs(np.diff(q, axis=0)).max(axis=1) if N > 1 else np.zeros(0)
    if (steps > jump_threshold).any():
        i = int(np.argmax(steps > jump_threshold)) + 1
        raise SingularityError(f"the joints jump by {steps[i - 1]:.3g} rad between two "
                               f"samples (threshold {jump_threshold:g})",
                               time=float(t[i]), pose=X[i])
    X_q, cond, qd, qdd = kin.resolve_rates(q, V, A)
    clock.lap("rates (J, q̇, q̈)")
    if ik == "analytic":
        bad = ~(cond <= singular_condition)
        if bad.any():
            i = int(np.argmax(bad))
            raise SingularityError(
                f"singular configuration: condition number {cond[i]:.3g} of the Jacobian "
                f"exceeds {singular_condition:g} (q = {np.round(q[i], 4).tolist()} rad); "
                "use ik='mixed' (RMR with damped least squares) or move the path",
                time=float(t[i]), pose=X[i])
    fd = damped | ~np.isfinite(qd).all(axis=1) | ~np.isfinite(qdd).all(axis=1)
    if fd.any():
        qd[fd] = _central_difference(t, q, 1)[fd]
        qdd[fd] = _central_difference(t, q, 2)[fd]
    tau = _torques(robot, q, qd, qdd, payload)
    clock.lap("torques (RNEA)")
    for name, arr in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        if not np.isfinite(arr).all():  # pragma: no cover - guarded by the checks above
            i = int(np.argmax(~np.isfinite(arr).all(axis=1)))
            raise SingularityError(f"{name} is not finite", time=float(t[i]), pose=X[i])
    report = check_limits(robot, t, q, qd, qdd, tau,
                          limits=Limits.of(robot) if limits is None else limits,
                          tcp_acceleration=a)
    if on_limit == "raise" and not report.ok:
        v = report.first()
        raise LimitError(v.describe(), time=v.t_start, joint=v.joint or None)
    clock.lap("limit report")
    pos_err = np.linalg.norm(X_q[:, :3, 3] - p, axis=1)
    rot_err = np.linalg.norm(log_so3(o.R @ np.swapaxes(X_q[:, :3, :3], 1, 2)), axis=1)
    clock.lap("pose errors")
    out = JointTrajectory(robot_name=robot.name, joint_names=robot.joint_names, times=t,
                          q=np.array(q), qd=qd, qdd=qdd, tau=tau, X_BT=X, velocity=V,
                          acceleration=A, position_error=pos_err, rotation_error=rot_err,
                          condition=cond, branch=np.array(labels), rmr_active=np.array(rmr),
                          derivatives_from_differences=fd, ik=ik,
                          start_branch=int(start_branch), errors=errors, report=report,
                          timings=clock.laps)
    for arr in (out.times, out.q, out.qd, out.qdd, out.tau, out.X_BT, out.velocity,
                out.acceleration, out.position_error, out.rotation_error, out.condition,
                out.branch, out.rmr_active, out.derivatives_from_differences):
        arr.setflags(write=False)
    return out


# Internals ------------------------------------------------------------------------------
class _Clock:
    """Wall-clock laps, s."""

    def __init__(self):
        import time

        self._now = time.perf_counter
        self._last = self._now()
        self.laps = {}

    def lap(self, name: str) -> None:
        now = self._now()
        self.laps[name] = self.laps.get(name, 0.0) + now - self._last
        self._last = now


def _sample_position(position, dt):
    for attr in ("eval", "sample", "dim", "start_time", "end_time"):
        if not hasattr(position, attr):
            raise InputError("must be a planner.mj.Trajectory (3-D positions, m)",
                             name="position", value=type(position).__name__)
    if position.dim != 3:
        raise InputError("the position trajectory must be 3-D (x, y, z in m)",
                         name="position", value=position.dim, valid="dim 3")
    dt = float(dt)
    duration = position.end_time - position.start_time
    if not (np.isfinite(dt) and 0 < dt <= duration):
        raise InputError("sampling step out of range", name="dt", value=dt,
                         valid=f"0 < dt <= {duration:.9g} s (the trajectory's duration)")
    t, values = position.sample(dt, derivatives=2)
    return t, values[0], values[1], values[2]


def _orientation_samples(orientation, t):
    spec = as_orientation(orientation)
    t0, t1 = getattr(spec, "start_time", None), getattr(spec, "end_time", None)
    tol = 1e-9 * max(1.0, abs(t[-1]))
    if t0 is not None and (t0 > t[0] + tol or t1 < t[-1] - tol):
        raise InputError("the orientation does not cover the position's time interval",
                         name="orientation", value=np.array([t0, t1]),
                         valid=f"an interval containing [{t[0]:.9g}, {t[-1]:.9g}] s")
    if t0 is not None:
        t = np.clip(t, t0, t1)
    return spec.eval(t)


def _analytic(robot, t, X, start, rule, jump_threshold, clock):
    result = reachable_everywhere(robot, t, X, start)
    clock.lap("IK closed form (8 branches)")
    tracks = Tracks.build(X, result.q)
    choice = choose_start(robot, t, tracks, start, rule, jump_threshold=jump_threshold)
    N = t.size
    if choice.branch < 0:
        # No start branch can follow the whole path: report where the best one stops.
        ends = {b: end for b, (_, _, end) in choice.paths.items()}
        b = max(ends, key=ends.get)
        _raise_stop(tracks, t, X, choice.paths[b][1], ends[b], jump_threshold)
    b = choice.branch
    if b in choice.paths:
        q, labels, end = choice.paths[b]
    else:
        q, labels, end = tracks.follow(robot, 0, tracks.Q[0, b], b,
                                       jump_threshold=jump_threshold)
    if end < N:
        _raise_stop(tracks, t, X, labels, end, jump_threshold)
    clock.lap("IK branch choice and tracking")
    return q, labels, b, choice.errors


def _raise_stop(tracks, t, X, labels, end, jump_threshold):
    """The branch followed stops at sample ``end`` (it would jump): raise the error that
    says why — its arm configuration leaves the workspace, or a singularity."""
    i = end
    last = int(labels[-1])
    arm_gone = bool(np.isnan(tracks.Q[i, last, 0]))
    if arm_gone:
        raise UnreachableError(
            f"the arm's configuration ({BRANCH_NAMES[last]}) goes out of reach and no other "
            "IK solution continues it without a jump", time=float(t[i]), pose=X[i])
    raise SingularityError(
        f"the IK solution cannot continue without a joint jump above {jump_threshold:g} rad "
        "between two samples: the path passes (too close to) a singularity; use "
        "ik='mixed' or move the path", time=float(t[i]), pose=X[i])


def _central_difference(t: np.ndarray, q: np.ndarray, order: int) -> np.ndarray:
    """First or second derivative of samples q(t) by central differences (second order in
    the step; one-sided at the ends). Non-uniform steps are handled."""
    return np.gradient(q, t, axis=0) if order == 1 else \
        np.gradient(np.gradient(q, t, axis=0), t, axis=0)


def joint_torques(robot, q, qd, qdd, payload=None) -> np.ndarray:
    """The torques `map_trajectory` reports, τ = M(q)q̈ + C(q, q̇)q̇ − τ_g(q), (N, 6) N·m, for
    q, q̇, q̈ (N, 6) rad, rad/s, rad/s², with the payload ``(mass kg, p_FP m)`` if given."""
    return _torques(robot, q, qd, qdd, payload)


#: The chain read from each robot's plant (`ChainDynamics.from_robot`, 0.4 ms per call),
#: kept for as long as the robot lives.
_CHAINS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _torques(robot, q, qd, qdd, payload=None):
    from planner.robots.dynamics import ChainDynamics

    chain = _CHAINS.get(robot)
    if chain is None:
        try:
            chain = ChainDynamics.from_robot(robot)
        except InputError:
            if payload is not None and float(payload[0]) > 0:
                raise
            return robot.inverse_dynamics(q, qd, qdd)
        _CHAINS[robot] = chain
    if payload is not None:
        mass, p_FP = payload
        chain = chain.with_payload(mass, _flange_to_last_link(robot, p_FP))
    return chain.inverse_dynamics(q, qd, qdd)


def _flange_to_last_link(robot, p_FP) -> np.ndarray:
    """A point given in the flange frame F, in the body frame of the last joint's child."""
    p = np.asarray(p_FP, dtype=float)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise InputError("must be a point (3,) m in the flange frame", name="payload",
                         value=p)
    plant = robot.plant
    last = plant.GetJointByName(robot.joint_names[-1]).child_body()
    X_LF = plant.CalcRelativeTransform(plant.CreateDefaultContext(), last.body_frame(),
                                       robot.flange_frame)
    return X_LF.multiply(p)


__all__ = [
    "DEFAULT_DT",
    "TRACKING_TOLERANCE",
    "JointTrajectory",
    "joint_torques",
    "map_trajectory",
]
