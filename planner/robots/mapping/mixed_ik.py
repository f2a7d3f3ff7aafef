"""Mixed inverse kinematics (§5.3): analytic far from singularities, RMR near them.

Along a pose path the analytic IK (vectorized, `planner.robots.kinematics.ik`) is followed on one
branch (the start chosen as in §5.1.3, then the nearest solution at each sample). Where the
analytic solution nears a singularity — by default where the condition number ω_cond of its
Jacobian exceeds ``switch_condition`` = ω_max / 2; with ``switch="omega_ps"`` where the
seed's index ω_ps = √(ω_cond/ω_mom) exceeds ``omega_ps_max`` (50, Fig. 5.7) — the path
switches to Resolved Motion Rate (`planner.robots.mapping.rmr`)
starting from the last analytic joints, so the joints stay continuous. RMR tracks the full
pose (T = I) with damped least squares (Annexe C): it equals the analytic solution where J
is well conditioned — the seed's Fig. 5.8 finds mixed, analytic and iterative results
identical — and stays bounded where the analytic one blows up (ω_cond > ω_max), at the
price of a recorded tracking error there. The path returns to the analytic IK at the first
sample where the measure is below its threshold again and an analytic solution lies within
``join_tolerance`` (rad, every joint modulo 2π) of the RMR joints — the nearest branch,
which may differ from the one before the singularity (crossing the wrist singularity
changes the q5 sign bit). The result reports every RMR interval.

Why the condition number by default: with ω_ps in the seed's units (J rows in rad/s and
m/s; our σ_1 ≈ 1.8 as the seed's 1.817), ω_ps > 50 holds in 46% (FANUC) and 58% (ABB) of
uniformly random configurations, including well-conditioned ones (ω_cond ≈ 30), where the
undamped RMR reproduces the analytic joints exactly at about 5× the cost. RMR changes the
result only where damped least squares acts (ω_cond > ω_max), so the default hands over
at half that, before the damping starts (`tools/measure_mixed_switch.py` measures both
rules).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner._checks import positive
from planner.errors import InputError
from planner.robots import validate
from planner.robots.kinematics.fk import Kinematics
from planner.robots.kinematics.ik import BRANCH_NAMES
from planner.robots.mapping.choice import reachable_everywhere
from planner.robots.mapping.dls import LAMBDA_MAX, OMEGA_MAX, singularity_measures
from planner.robots.mapping.rmr import (
    OMEGA_PS_MAX,
    RMR_MAX_ITERATIONS,
    RMR_TOLERANCE,
    Stepper,
    task_projector,
)
from planner.robots.mapping.tracking import Tracks, choose_start, wrap
from planner.tolerances import JUMP_THRESHOLD

#: Default switching threshold on the Jacobian's condition number: RMR takes over at half
#: the damping threshold ω_max of Annexe C, before damping starts (see `mixed_ik`).
SWITCH_CONDITION = OMEGA_MAX / 2

#: An RMR sample rejoins the analytic IK when a solution is this close (rad, each joint).
JOIN_TOLERANCE = 1e-6

#: Analytic samples are checked for ω_ps in blocks of this many (then the block doubles).
_LOOKAHEAD = 2048


@dataclass(frozen=True, eq=False)
class MixedIKResult:
    """Joints along a path from the mixed IK, and where RMR was active.

    Attributes:
        times: (N,), s.
        q: joints, (N, 6), rad; continuous (every step below the jump threshold).
        rmr_active: samples solved by RMR, (N,) bool.
        intervals: (t_start, t_end) of each RMR interval, s (first and last RMR sample).
        branch: analytic branch label per sample, (N,) (−1 where RMR was active).
        start_branch: the branch at t0.
        omega_ps: ω_ps at each sample's joints, (N,).
        condition: ω_cond at each sample's joints, (N,).
        position_error: ‖p_d − p(q)‖, (N,), m (≈ 1e-15 on analytic samples).
        rotation_error: rotation angle of R_d R(q)ᵀ, (N,), rad.
        damped: RMR samples where damping was active (ω_cond > ω_max), (N,) bool.
        converged: RMR met its tolerance (True on analytic samples), (N,) bool.
        omega_ps_max: the ω_ps threshold given (used with ``switch="omega_ps"``).
        errors: e_i (Eq. 5.3) of the offline start choice, or None.
        switch, switch_threshold: the switching rule used and its threshold.
    """

    times: np.ndarray
    q: np.ndarray
    rmr_active: np.ndarray
    intervals: tuple[tuple[float, float], ...]
    branch: np.ndarray
    start_branch: int
    omega_ps: np.ndarray
    condition: np.ndarray
    position_error: np.ndarray
    rotation_error: np.ndarray
    damped: np.ndarray
    converged: np.ndarray
    omega_ps_max: float
    errors: np.ndarray | None
    switch: str = "condition"
    switch_threshold: float = SWITCH_CONDITION

    @property
    def rmr_fraction(self) -> float:
        """Share of the samples solved by RMR."""
        return float(self.rmr_active.mean())

    def summary(self) -> str:
        """A short human-readable report."""
        lines = [f"mixed IK: start branch {self.start_branch} "
                 f"({BRANCH_NAMES[self.start_branch]}), {self.times.size} samples, "
                 f"RMR on {100 * self.rmr_fraction:.1f}% ("
                 f"{'omega_ps' if self.switch == 'omega_ps' else 'condition'} > "
                 f"{self.switch_threshold:g})"]
        for a, b in self.intervals:
            lines.append(f"  RMR from t={a:.4f} s to t={b:.4f} s")
        if self.damped.any():
            i = int(np.argmax(self.position_error + self.rotation_error))
            lines.append(f"  damped least squares active on {int(self.damped.sum())} samples; "
                         f"largest error {self.position_error[i]:.3g} m, "
                         f"{self.rotation_error[i]:.3g} rad at t={self.times[i]:.4f} s")
        return "\n".join(lines)


def mixed_ik(robot, times, X_BT, *, q_start=None, branch="offline",
             switch: str = "condition", switch_condition: float = SWITCH_CONDITION,
             omega_ps_max: float = OMEGA_PS_MAX, omega_max: float = OMEGA_MAX,
             lambda_max: float = LAMBDA_MAX, tolerance: float = RMR_TOLERANCE,
             max_iterations: int = RMR_MAX_ITERATIONS,
             join_tolerance: float = JOIN_TOLERANCE,
             jump_threshold: float = JUMP_THRESHOLD,
             max_joint_speed=None) -> MixedIKResult:
    """Mixed analytic/RMR inverse kinematics along a pose path (§5.3).

    Args:
        robot: a `planner.robots.model.robot.Robot` with a DH table.
        times: sample times, (N,), strictly increasing, s.
        X_BT: TCP poses, (N, 4, 4), m.
        q_start: joints before t0 (rad), for the start choice; default the zero pose.
        branch: start branch rule: ``"offline"`` (Eq. 5.3 over the analytic paths; if no
            analytic path can be followed without a jump, falls back to ``"online"``),
            ``"online"`` (nearest to q_start within limits) or a branch number 0…7.
        switch: where RMR takes over: ``"condition"`` (default) where the condition
            number ω_cond of the analytic solution's Jacobian exceeds ``switch_condition``,
            i.e. shortly before damped least squares would start acting (below ω_max the
            undamped RMR of the full pose *is* the analytic solution, at about 5× the
            cost); or ``"omega_ps"``, the seed's rule (§5.3): where ω_ps > omega_ps_max.
        switch_condition: the ω_cond threshold of ``switch="condition"`` (default
            ω_max / 2 = 500).
        omega_ps_max: the ω_ps threshold of ``switch="omega_ps"`` (the seed's 50).
        omega_max, lambda_max: damped least squares of the RMR (Annexe C).
        tolerance, max_iterations: RMR convergence per sample (m and rad).
        join_tolerance: largest joint difference (rad) at which RMR hands back to the
            analytic IK.
        jump_threshold: an analytic step larger than this (rad) is a discontinuity: RMR
            takes over there too.
        max_joint_speed: optional cap on the RMR joint steps (rad/s, scalar or (6,); e.g.
            ``robot.velocity_limits``). After a damped stretch the undamped corrections
            close the accumulated pose error in one sample, a joint-speed spike; with the
            cap it is closed at that speed instead, over more samples (recorded as
            tracking error). Default: no cap.

    Raises:
        UnreachableError: some pose has no IK solution (time and pose of the first).
    """
    X, _ = validate.poses(X_BT)
    t = validate.times(times, X.shape[0])
    start = np.zeros(6) if q_start is None else validate.joint_vector(q_start, "q_start")
    if switch not in ("condition", "omega_ps"):
        raise InputError("unknown switching rule", name="switch", value=switch,
                         valid="'condition' or 'omega_ps'")
    omega_ps_max = positive(omega_ps_max, "omega_ps_max")
    switch_condition = positive(switch_condition, "switch_condition")
    if switch_condition < 1:
        raise InputError("a condition number is at least 1", name="switch_condition",
                         value=switch_condition, valid=">= 1")
    threshold = switch_condition if switch == "condition" else omega_ps_max

    def measure(m):
        return m.condition if switch == "condition" else m.omega_ps
    join_tolerance = positive(join_tolerance, "join_tolerance", "rad")
    result = reachable_everywhere(robot, t, X, start)
    tracks = Tracks.build(X, result.q)
    choice = choose_start(robot, t, tracks, start, branch, jump_threshold=jump_threshold)
    if choice.branch < 0:
        choice = choose_start(robot, t, tracks, start, "online")
    kin = Kinematics.of(robot)
    stepper = Stepper(kin=kin, times=t, X=X, T=task_projector("full"), omega_max=omega_max,
                      lambda_max=lambda_max, tolerance=tolerance,
                      max_iterations=max_iterations, max_joint_speed=max_joint_speed)
    N = t.size
    q = np.empty((N, 6))
    labels = np.full(N, -1, dtype=np.int64)
    active = np.zeros(N, dtype=bool)
    ps_all = np.empty(N)
    cond_all = np.empty(N)
    i, b = 0, choice.branch
    qi = tracks.Q[0, b]
    first = 0  # samples at the start of an analytic run that it must keep (a rejoin: 1)
    while i < N:
        # Analytic from sample i on branch b, in growing blocks, until ω_ps > threshold or
        # the branch cannot be followed (out of reach, or a jump).
        s = None
        block = _LOOKAHEAD
        while i < N:
            stop = min(N, i + block)
            q_an, lab, end = tracks.follow(robot, i, qi, b, stop=stop,
                                           jump_threshold=jump_threshold)
            m = singularity_measures(kin.jacobian(q_an))
            over = np.flatnonzero(measure(m)[first:] > threshold) + first
            k = int(over[0]) if over.size else end - i
            first = 0
            q[i:i + k], labels[i:i + k] = q_an[:k], lab[:k]
            ps_all[i:i + k], cond_all[i:i + k] = m.omega_ps[:k], m.condition[:k]
            if k < stop - i:
                s = i + k
                break
            # Whole block analytic: continue from its last sample.
            i, b, qi = stop - 1, int(lab[-1]), q_an[-1]
            if stop == N:
                i = N
                break
            block *= 2
        if s is None:
            break
        # RMR from sample s, starting at the last analytic joints.
        if s == 0:
            stepper.start(0, qi)
            j = 1
        else:
            stepper.start(s - 1, q[s - 1])
            j = s
        if s == 0:
            active[0] = True
            q[0] = stepper.q[0]
        rejoined = False
        while j < N:
            qj = stepper.solve(j)
            q[j], active[j] = qj, True
            level = stepper.condition[j] if switch == "condition" else stepper.omega_ps[j]
            if level <= threshold and stepper.converged[j]:
                d = np.abs(wrap(tracks.Q[j] - qj)).max(axis=1)
                d = np.where(np.isnan(d), np.inf, d)
                c = int(np.argmin(d))
                if d[c] <= join_tolerance:
                    i, b, qi = j, c, qj + wrap(tracks.Q[j, c] - qj)
                    active[j] = False
                    first = 1
                    rejoined = True
                    break
            j += 1
        if not rejoined:
            break
    # RMR diagnostics where it ran; exact analytic values elsewhere.
    ps_all[active] = stepper.omega_ps[active]
    cond_all[active] = stepper.condition[active]
    X_q = kin.pose(q)
    pos_err = np.linalg.norm(X_q[:, :3, 3] - X[:, :3, 3], axis=1)
    from planner.robots.kinematics.so3 import log_so3

    rot_err = np.linalg.norm(log_so3(X[:, :3, :3] @ np.swapaxes(X_q[:, :3, :3], 1, 2)),
                             axis=1)
    converged = np.where(active, stepper.converged, True)
    damped = active & stepper.damped
    edges = np.flatnonzero(np.diff(np.r_[0, active.astype(int), 0]))
    intervals = tuple((float(t[a]), float(t[e - 1])) for a, e in zip(edges[::2], edges[1::2],
                                                                       strict=True))
    out = MixedIKResult(times=t, q=q, rmr_active=active, intervals=intervals, branch=labels,
                        start_branch=int(choice.branch), omega_ps=ps_all,
                        condition=cond_all, position_error=pos_err, rotation_error=rot_err,
                        damped=damped, converged=converged, omega_ps_max=omega_ps_max,
                        errors=choice.errors, switch=switch, switch_threshold=threshold)
    for arr in (q, active, labels, ps_all, cond_all, pos_err, rot_err, converged, damped):
        arr.setflags(write=False)
    return out


__all__ = ["JOIN_TOLERANCE", "MixedIKResult", "mixed_ik"]
