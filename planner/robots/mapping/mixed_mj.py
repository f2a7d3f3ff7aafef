"""Mixed Cartesian/joint minimum jerk (§5.4, Eqs. 5.5–5.11).

Given via points x_k of the TCP position at via times t_k, and the tool orientation:

* x_c(t): the Cartesian minimum-jerk trajectory (MJTF through the x_k, at rest at both
  ends, `planner.mj.mjtf`), with optimal Cartesian jerk J_c* = ½∫‖x⃛_c‖² dt;
* q_c(t): its joint trajectory (`planner.robots.mapping.map_trajectory`, analytic IK with
  the given orientation);
* q_a(t): the joint-space minimum-jerk trajectory through the joint configurations
  q_k = q_c(t_k) (the IK of the via poses on q_c's branch), with optimal joint jerk
  J_a* = ½∫‖q⃛_a‖² dt;
* q(t): RMR (`planner.robots.mapping.rmr`, Eq. 5.4) that follows x_c exactly (T = position) and
  uses the redundant orientation to follow the hybrid criterion (Eq. 5.9)

      h = α K (q_c − q) + (1 − α) K (q_a − q)         (K_c = K_a = K, as the seed takes)

  with α = 1 favouring Cartesian MJ and α = 0 joint MJ.

Properties (the tests check them on an example, numbers in robots/README.md): the position
of FK(q) equals x_c to the RMR tolerance, so the Cartesian jerk is unchanged,
J_c[q] = J_c* (Eq. 5.10); and J_a* ≤ J_a[q] ≤ J_a[q_c] (Eq. 5.11). Eq. 5.11 is not a theorem:
q(t_k) need not equal q_k (the orientation at the via points is free), so q is not a
competitor of q_a's problem; it is the seed's observation (Fig. 5.11), which the example
reproduces.

Jerk costs of sampled paths (`sampled_jerk_cost`) use second-order finite
differences for the third derivative on a uniform grid, evaluated every ``stride`` samples
to keep the rounding noise of the samples (≈ 1e-12 / h³) small; the tests check the scheme
against the exact `Trajectory.jerk_cost` of MJ trajectories.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InputError
from planner.robots.kinematics.fk import Kinematics
from planner.robots.kinematics.orientation import as_orientation
from planner.robots.mapping.map import DEFAULT_DT, JointTrajectory, map_trajectory
from planner.robots.mapping.rmr import RMRResult, TargetTracking, track

#: RMR convergence tolerance used for q (m): tight, because jerk is a third derivative.
MIXED_MJ_TOLERANCE = 1e-12

#: Default step (s) of the grid on which sampled jerk costs are evaluated.
JERK_STEP = 0.01


def sampled_jerk_cost(times, values, *, stride: int = 1) -> float:
    """½ ∫ ‖x⃛(t)‖² dt of a path sampled on a uniform grid (times (N,) s, values (N, d)),
    using every ``stride``-th sample: third derivatives by second-order central
    differences (one-sided second-order ones at the ends), then the trapezoidal rule.

    Raises:
        InputError: non-uniform steps, or fewer than 5 samples on the strided grid.
    """
    t = np.asarray(times, dtype=float)[::stride]
    x = np.asarray(values, dtype=float)[::stride]
    if x.ndim == 1:
        x = x[:, None]
    n = t.size
    if n < 5:
        raise InputError("need at least 5 samples on the strided grid", name="times",
                         value=n, valid=">= 5")
    steps = np.diff(t)
    h = float(steps.mean())
    if np.abs(steps - h).max() > 1e-9 * max(1.0, abs(t[-1])):
        raise InputError("sample times must be uniformly spaced", name="times",
                         value=float(np.abs(steps - h).max()))
    j = np.empty_like(x)
    j[2:-2] = (x[4:] - 2 * x[3:-1] + 2 * x[1:-3] - x[:-4]) / (2 * h**3)
    for i in (0, 1):
        j[i] = (-5 * x[i] + 18 * x[i + 1] - 24 * x[i + 2] + 14 * x[i + 3] - 3 * x[i + 4]) \
            / (2 * h**3)
        k = n - 1 - i
        j[k] = (5 * x[k] - 18 * x[k - 1] + 24 * x[k - 2] - 14 * x[k - 3] + 3 * x[k - 4]) \
            / (2 * h**3)
    sq = np.einsum("nd,nd->n", j, j)
    return 0.5 * float(np.sum(0.5 * (sq[1:] + sq[:-1])) * h)


@dataclass(frozen=True, eq=False)
class MixedMJResult:
    """The three joint paths of §5.4 and their jerk costs.

    Attributes:
        times: (N,), s (a uniform grid).
        alpha, gain: the weight α and the gain K (1/s) used.
        cartesian: x_c, the Cartesian MJ position trajectory (`planner.mj.Trajectory`).
        joint: q_a, the joint MJ trajectory through the via configurations.
        via_joints: q_k, (n, 6), rad.
        q: the mixed solution, (N, 6), rad.
        q_c: the joint path of x_c, (N, 6), rad (`mapped` holds its full mapping).
        q_a: q_a sampled, (N, 6), rad.
        position_error: ‖p(FK(q)) − x_c‖, (N,), m.
        orientation_change: rotation angle between the orientation of q and of q_c, (N,),
            rad: how much of the redundant orientation the optimization used.
        cartesian_jerk: J_c of x_c (exact, "x_c"), of FK(q) ("q"), of FK(q_a) ("q_a"),
            m²/s⁵ (the last two sampled).
        joint_jerk: J_a of q_a (exact, "q_a*"; and sampled, "q_a"), of q ("q") and of q_c
            ("q_c"), rad²/s⁵ (sampled with the same scheme, so comparable).
        rmr: the RMR diagnostics of q.
        mapped: the mapping of x_c (q_c with its derivatives, torques and limit report).
    """

    times: np.ndarray
    alpha: float
    gain: float
    cartesian: object
    joint: object
    via_joints: np.ndarray
    q: np.ndarray
    q_c: np.ndarray
    q_a: np.ndarray
    position_error: np.ndarray
    orientation_change: np.ndarray
    cartesian_jerk: dict
    joint_jerk: dict
    rmr: RMRResult
    mapped: JointTrajectory

    def summary(self) -> str:
        c, a = self.cartesian_jerk, self.joint_jerk
        return "\n".join([
            f"mixed Cartesian/joint MJ (alpha={self.alpha:g}, K={self.gain:g} 1/s), "
            f"{self.times.size} samples",
            f"  Cartesian jerk J_c: x_c {c['x_c']:.6g}, q {c['q']:.6g}, q_a {c['q_a']:.6g} "
            "m²/s⁵",
            f"  joint jerk J_a: q_a* {a['q_a*']:.6g} (sampled {a['q_a']:.6g}), q {a['q']:.6g},"
            f" q_c {a['q_c']:.6g} rad²/s⁵",
            f"  max position error {self.position_error.max():.2e} m, max orientation "
            f"change {np.degrees(self.orientation_change.max()):.2f} deg",
        ])


def mixed_minimum_jerk(robot, times, points, orientation, *, alpha: float = 0.0,
                       gain: float = 10.0, dt: float = DEFAULT_DT, branch="offline",
                       q_start=None, feedforward: bool = False,
                       formulation: str = "projected",
                       tolerance: float = MIXED_MJ_TOLERANCE,
                       jerk_step: float = JERK_STEP) -> MixedMJResult:
    """The mixed Cartesian/joint minimum-jerk trajectory of §5.4.

    Args:
        robot: a `planner.robots.model.robot.Robot`.
        times: via times t_k, (n,), strictly increasing, s.
        points: TCP via positions x_k, (n, 3), m (in B).
        orientation: the tool orientation of the Cartesian path (anything
            `map_trajectory` accepts: constant, keys at times, a function); it gives q_c
            and, at the via times, the via configurations q_k.
        alpha: weight α ∈ [0, 1] of Eq. 5.9 (1: Cartesian MJ, 0: joint MJ).
        gain: K (1/s) of both criteria; K·dt must be < 1.
        dt: sampling step (s); adjusted down so the duration is a whole number of steps.
        branch, q_start: the start branch choice of q_c (see `map_trajectory`).
        feedforward: add the targets' rates (α q̇_c + (1 − α) q̇_a) to h, removing the lag
            of the plain criterion (an extension; the seed's Eq. 5.9 has none).
        formulation: the RMR form, ``"projected"`` (default) or ``"seed"`` (Eq. 5.4 as
            printed), see `planner.robots.mapping.rmr`.
        tolerance: RMR convergence tolerance (m), tight because jerk is a third derivative.
        jerk_step: grid step (s) of the sampled jerk costs (a multiple of dt is used).
    """
    from planner.mj import mjtf

    alpha = float(alpha)
    if not 0.0 <= alpha <= 1.0:
        raise InputError("weight out of range", name="alpha", value=alpha, valid="[0, 1]")
    gain = float(gain)
    t_via = np.asarray(times, dtype=float)
    x_c = mjtf(t_via, points)
    if x_c.dim != 3:
        raise InputError("via points must be 3-D positions (m)", name="points",
                         value=x_c.dim, valid="shape (n, 3)")
    duration = x_c.duration
    dt = float(dt)
    if not (np.isfinite(dt) and 0 < dt <= duration):
        raise InputError("sampling step out of range", name="dt", value=dt,
                         valid=f"0 < dt <= {duration:.9g} s")
    steps = int(np.ceil(duration / dt - 1e-9))
    dt = duration / steps
    if not (np.isfinite(gain) and gain > 0 and gain * dt < 1.0):
        raise InputError("gain out of range", name="gain", value=gain,
                         valid=f"0 < K < 1/dt = {1.0 / dt:.6g} 1/s")
    orient = as_orientation(orientation)
    mapped = map_trajectory(robot, x_c, orient, dt=dt, branch=branch, q_start=q_start)
    t, q_c = mapped.times, np.asarray(mapped.q)
    # Via configurations: the IK of the via poses on q_c's branch, continuous with q_c.
    X_via = np.zeros((t_via.size, 4, 4))
    X_via[:, :3, :3] = orient.eval(np.clip(t_via, t[0], t[-1])).R
    X_via[:, :3, 3] = np.asarray(points, dtype=float)
    X_via[:, 3, 3] = 1.0
    nearest = np.clip(np.round((t_via - t[0]) / dt).astype(int), 0, t.size - 1)
    sols = robot.reachability(X_via, q_ref=q_c[nearest]).q  # (n, 8, 6)
    d = np.linalg.norm(sols - q_c[nearest][:, None, :], axis=2)
    d = np.where(np.isnan(d), np.inf, d)
    q_via = sols[np.arange(t_via.size), np.argmin(d, axis=1)]
    q_a_traj = mjtf(t_via, q_via)
    q_a, qd_a = q_a_traj.eval(t), q_a_traj.eval(t, 1)
    target_rate_c = np.asarray(mapped.qd) if feedforward else None
    criteria = []
    if alpha > 0:
        criteria.append(TargetTracking(q_c, gain=alpha * gain,
                                       rate=None if target_rate_c is None
                                       else alpha * target_rate_c))
    if alpha < 1:
        criteria.append(TargetTracking(q_a, gain=(1.0 - alpha) * gain,
                                       rate=None if not feedforward
                                       else (1.0 - alpha) * qd_a))
    rmr = track(robot, t, mapped.X_BT, q_c[0], task="position", criteria=criteria,
                tolerance=tolerance, formulation=formulation)
    q = np.asarray(rmr.q)
    kin = Kinematics.of(robot)
    X_q, X_a = kin.pose(q), kin.pose(q_a)
    stride = max(1, int(round(jerk_step / dt)))
    cart = {"x_c": x_c.jerk_cost(),
            "q": sampled_jerk_cost(t, X_q[:, :3, 3], stride=stride),
            "q_a": sampled_jerk_cost(t, X_a[:, :3, 3], stride=stride)}
    joint = {"q_a*": q_a_traj.jerk_cost(),
             "q_a": sampled_jerk_cost(t, q_a, stride=stride),
             "q": sampled_jerk_cost(t, q, stride=stride),
             "q_c": sampled_jerk_cost(t, q_c, stride=stride)}
    from planner.robots.kinematics.so3 import log_so3

    R_c = np.asarray(mapped.X_BT)[:, :3, :3]
    change = np.linalg.norm(log_so3(np.swapaxes(R_c, 1, 2) @ X_q[:, :3, :3]), axis=1)
    pos_err = np.linalg.norm(X_q[:, :3, 3] - np.asarray(mapped.X_BT)[:, :3, 3], axis=1)
    return MixedMJResult(times=t, alpha=alpha, gain=gain, cartesian=x_c, joint=q_a_traj,
                         via_joints=q_via, q=q, q_c=q_c, q_a=q_a, position_error=pos_err,
                         orientation_change=change, cartesian_jerk=cart, joint_jerk=joint,
                         rmr=rmr, mapped=mapped)


__all__ = ["JERK_STEP", "MIXED_MJ_TOLERANCE", "MixedMJResult", "mixed_minimum_jerk",
           "sampled_jerk_cost"]
