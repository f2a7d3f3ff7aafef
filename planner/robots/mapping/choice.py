"""Choosing one analytic IK solution per sample along a pose path (seed §5.1.3).

Both methods take sample times (N,) in s and TCP poses X_BT (N, 4, 4) in m, and return a
`PathSolution`: the joint path (N, 6) in rad, the unsaturated path q_free, the branch used at
each sample, and a report of every saturation (joint, bound, start and end time, largest
excess) and branch switch. Saturation is never silent: it is in the report, and
``on_limit="raise"`` turns it into a `LimitError`.

Continuity: at each sample every branch's solution is moved by multiples of 2π to the
representative nearest the previous *unsaturated* joints q_free(t_{i−1}) (Fig. 5.3), on
every joint — this is the seed's "joint 6 compared modulo 2π" — and the distance is the
Euclidean norm of the joint difference (rad). Tracking picks the nearest solution, which is
the same branch away from singularities and crosses over correctly where two branches meet.

* Online (`choose_online`): at t0 the solution within limits nearest to ``q_start``; then at
  each sample the nearest solution to q_free(t_{i−1}). If it is beyond a limit the
  configuration is kept and the joints are saturated, tracking q_free, rather than jumping
  to another configuration that happens to be within limits. Only when the configuration
  goes out of reach does it move to the nearest reachable one, reported as a jump.
* Offline (`choose_offline`): each of the 8 branches at t0 is tracked over the whole path
  without limits (q_free,i), saturated (q_limited,i), and scored by Eq. 5.3,
  e_i = ½ ∫ ‖q_free,i − q_limited,i‖ dt (trapezoidal rule over the samples, rad·s); the
  branch with the least e_i wins. A branch that needs a jump (some joint moving more than
  ``jump_threshold`` between two samples, e.g. because its configuration goes out of reach)
  is not a path the arm can follow: its e_i is +inf.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InputError, LimitError, UnreachableError
from planner.robots import validate
from planner.robots.kinematics.ik import BRANCH_NAMES, N_BRANCHES, nearest_representative
from planner.tolerances import JUMP_THRESHOLD, LIMIT_TOL

#: |sin q5| below which a sample's solutions are recomputed with the previous joints as the
#: IK reference (q4 at the wrist singularity); above it, q4 is well defined by the pose.
WRIST_NEAR_SINGULAR = 1e-9


@dataclass(frozen=True)
class SaturationEvent:
    """One joint held at a limit over a time interval.

    Attributes:
        joint: joint number, 1-based (J1…J6).
        joint_name: the model's joint name.
        bound: ``"lower"``, ``"upper"``, or the name of the coupled limit that held it.
        t_start, t_end: first and last sample time at the limit, s.
        max_excess: largest |q_free − q| over the interval, rad.
    """

    joint: int
    joint_name: str
    bound: str
    t_start: float
    t_end: float
    max_excess: float


@dataclass(frozen=True)
class BranchSwitch:
    """The branch label changed between two samples (at a singularity, or a jump).

    Attributes:
        time: time of the sample where the new branch starts, s.
        from_branch, to_branch: branch numbers (see `planner.robots.kinematics.ik`).
        step: largest joint change between the two samples, rad.
        jump: whether ``step`` exceeds the jump threshold (a discontinuity).
    """

    time: float
    from_branch: int
    to_branch: int
    step: float
    jump: bool


@dataclass(frozen=True, eq=False)
class PathSolution:
    """Joints along a path and the report of how they were chosen.

    Attributes:
        method: ``"online"`` or ``"offline"``.
        times: sample times, (N,), s.
        q: the joint path sent to the arm (saturated), (N, 6), rad.
        q_free: the unsaturated path it tracks, (N, 6), rad.
        branch: branch number of q_free at each sample, (N,).
        saturated: where q differs from q_free by more than `LIMIT_TOL`, (N, 6) bool.
        events: every saturation interval, by joint then time.
        switches: every change of branch label.
        start_branch: the branch at t0.
        errors: offline only: e_i of Eq. 5.3 for the 8 starting branches, (8,), rad·s
            (+inf for a branch that is out of reach at t0 or needs a jump); else ``None``.
        joint_names: the model's joint names.
    """

    method: str
    times: np.ndarray
    q: np.ndarray
    q_free: np.ndarray
    branch: np.ndarray
    saturated: np.ndarray
    events: tuple[SaturationEvent, ...]
    switches: tuple[BranchSwitch, ...]
    start_branch: int
    errors: np.ndarray | None
    joint_names: tuple[str, ...]

    @property
    def any_saturated(self) -> bool:
        """Whether any joint was saturated anywhere."""
        return bool(self.saturated.any())

    def summary(self) -> str:
        """A short human-readable report (degrees for readability)."""
        lines = [f"{self.method} solution choice: start branch {self.start_branch} "
                 f"({BRANCH_NAMES[self.start_branch]}), {len(self.times)} samples"]
        if self.errors is not None:
            errs = ", ".join("inf" if not np.isfinite(e) else f"{e:.4g}" for e in self.errors)
            lines.append(f"  e_i (rad·s) by start branch: {errs}")
        for ev in self.events:
            lines.append(f"  saturated J{ev.joint} ({ev.joint_name}) at {ev.bound} from "
                         f"t={ev.t_start:.4f} s to t={ev.t_end:.4f} s, max excess "
                         f"{np.degrees(ev.max_excess):.3f} deg")
        for sw in self.switches:
            kind = "JUMP" if sw.jump else "switch"
            lines.append(f"  {kind} branch {sw.from_branch} -> {sw.to_branch} at "
                         f"t={sw.time:.4f} s (step {np.degrees(sw.step):.3f} deg)")
        if not self.events:
            lines.append("  no saturation")
        return "\n".join(lines)


def choose_online(robot, times, X_BT, *, q_start=None, on_limit: str = "saturate",
                  jump_threshold: float = JUMP_THRESHOLD) -> PathSolution:
    """Online choice (§5.1.3): nearest solution to the previous unsaturated joints, keeping
    the configuration and saturating when it leaves the limits.

    Args:
        robot: a `planner.robots.model.robot.Robot`.
        times: sample times, (N,), strictly increasing, s.
        X_BT: TCP poses, (N, 4, 4), m.
        q_start: the joints before t0 (rad, (6,)); default the zero pose.
        on_limit: ``"saturate"`` (report) or ``"raise"`` (`LimitError` at the first sample
            where a joint would be saturated).
        jump_threshold: a step larger than this on some joint (rad) is reported as a jump.

    Raises:
        UnreachableError: some pose has no IK solution at all (time of the first one).
        LimitError: with ``on_limit="raise"``, the first saturation (time and joint).
    """
    t, X, result, start = _prepare(robot, times, X_BT, q_start, on_limit)
    limits = robot.limits
    N = t.size
    q_free = np.empty((N, 6))
    branch = np.empty(N, dtype=int)
    cands0 = result.q[0]
    dist0 = _distance(cands0, start)
    usable = result.mask[0]
    b = int(np.argmin(np.where(usable, dist0, np.inf))) if usable.any() \
        else int(np.argmin(dist0))
    q_free[0], branch[0] = cands0[b], b
    for i in range(1, N):
        cands = nearest_representative(_solutions(robot, X, result, i, q_free[i - 1]),
                                       q_free[i - 1])
        b = int(np.argmin(_distance(cands, q_free[i - 1])))
        q_free[i], branch[i] = cands[b], b
    return _finish("online", robot, t, q_free, branch, None, on_limit, jump_threshold,
                   limits)


def choose_offline(robot, times, X_BT, *, q_start=None, on_limit: str = "saturate",
                   jump_threshold: float = JUMP_THRESHOLD) -> PathSolution:
    """Offline choice (§5.1.3, Eq. 5.3): track each of the 8 starting branches over the whole
    path, saturate, and keep the one with the least e_i = ½ ∫ ‖q_free − q_limited‖ dt.

    Args and raises: as `choose_online`; ``q_start`` (rad) picks, for each branch at t0, the
    representative (±2π) within limits nearest to it (default the zero pose). Also raises
    `UnreachableError` when no starting branch can follow the path without a jump.
    """
    t, X, result, start = _prepare(robot, times, X_BT, q_start, on_limit)
    limits = robot.limits
    N = t.size
    free = np.full((N_BRANCHES, N, 6), np.nan)
    labels = np.zeros((N_BRANCHES, N), dtype=int)
    free[:, 0] = result.q[0]
    labels[:, 0] = np.arange(N_BRANCHES)
    feasible = result.reachable[0].copy()
    for i in range(1, N):
        prev = free[:, i - 1]  # (starts, 6)
        if _singular(result.q[i]):
            raw = np.stack([_solutions(robot, X, result, i, p) if np.isfinite(p).all()
                            else result.q[i] for p in prev])
        else:
            raw = result.q[i][None, :, :]
        cands = nearest_representative(raw, prev[:, None, :])
        dist = _distance(cands, prev[:, None, :])  # (starts, candidates)
        b = np.argmin(dist, axis=1)
        free[:, i] = cands[np.arange(N_BRANCHES), b]
        labels[:, i] = b
    with np.errstate(invalid="ignore"):
        steps = np.abs(np.diff(free, axis=1)).max(axis=2)  # (starts, N-1)
    feasible &= ~(steps > jump_threshold).any(axis=1) & ~np.isnan(free).any(axis=(1, 2))
    errors = np.full(N_BRANCHES, np.inf)
    for s in np.flatnonzero(feasible):
        limited = limits.saturate(free[s])
        gap = np.linalg.norm(free[s] - limited, axis=1)
        errors[s] = 0.5 * float(np.sum(0.5 * (gap[1:] + gap[:-1]) * np.diff(t)))
    if not np.isfinite(errors).any():
        raise UnreachableError(
            "no starting branch can follow the whole path without a jump (a configuration "
            "goes out of reach); use choose_online, which reports the jump", time=float(t[0]))
    s = int(np.argmin(errors))
    return _finish("offline", robot, t, free[s], labels[s], errors, on_limit, jump_threshold,
                   limits)


# Internals ------------------------------------------------------------------------------
def _prepare(robot, times, X_BT, q_start, on_limit):
    if on_limit not in ("saturate", "raise"):
        raise InputError("unknown policy", name="on_limit", value=on_limit,
                         valid="'saturate' or 'raise'")
    X, _ = validate.poses(X_BT)
    t = validate.times(times, X.shape[0])
    start = np.zeros(6) if q_start is None else validate.joint_vector(q_start, "q_start")
    return t, X, reachable_everywhere(robot, t, X, start), start


def reachable_everywhere(robot, t: np.ndarray, X: np.ndarray, q_ref: np.ndarray):
    """`Robot.reachability` of every pose of a path, or `UnreachableError` (with its time
    and pose) for the first pose that no IK branch reaches."""
    result = robot.reachability(X, q_ref=q_ref)
    none = ~result.reachable.any(axis=1)
    if none.any():
        i = int(np.argmax(none))
        j = i + int(np.argmax(~none[i:])) - 1 if (~none[i:]).any() else none.size - 1
        more = int(none[j + 1:].sum())
        rest = (f"; {more} more unreachable sample(s) after t={t[j]:.4f} s" if more else "")
        raise UnreachableError(
            f"{j - i + 1} pose(s) out of the arm's reach on every IK branch, from position "
            f"{np.round(X[i, :3, 3], 4).tolist()} m to {np.round(X[j, :3, 3], 4).tolist()} m"
            f"{rest}", time=float(t[i]), end_time=float(t[j]), pose=X[i])
    return result


def _singular(q: np.ndarray) -> bool:
    """Whether some solution of a sample is (nearly) at the wrist singularity, where q4
    comes from the reference and must follow the path's previous joints instead."""
    with np.errstate(invalid="ignore"):
        return bool((np.abs(np.sin(q[..., 4])) < WRIST_NEAR_SINGULAR).any())


def _solutions(robot, X, result, i, prev):
    """The 8 solutions of sample i; recomputed with the previous joints as the reference
    near the wrist singularity."""
    if _singular(result.q[i]):
        return robot.reachability(X[i], q_ref=prev).q[0]
    return result.q[i]


def _distance(cands: np.ndarray, ref: np.ndarray) -> np.ndarray:
    d = np.linalg.norm(cands - ref, axis=-1)
    return np.where(np.isnan(d), np.inf, d)


def _finish(method, robot, t, q_free, branch, errors, on_limit, jump_threshold, limits):
    q = limits.saturate(q_free)
    # Moves within the limit tolerance (rounding at a bound) are applied but not reported.
    saturated = np.abs(q - q_free) > LIMIT_TOL
    if on_limit == "raise" and saturated.any():
        i, j = np.argwhere(saturated)[0]
        raise LimitError(f"{robot.joint_names[j]} = {np.degrees(q_free[i, j]):.4f} deg is "
                         f"beyond its limits [{np.degrees(limits.lower[j]):.4f}, "
                         f"{np.degrees(limits.upper[j]):.4f}] deg (or a coupled limit)",
                         time=float(t[i]), joint=int(j) + 1)
    events = _events(robot, t, q, q_free, saturated, limits)
    switches = []
    step = np.r_[0.0, np.abs(np.diff(q_free, axis=0)).max(axis=1)]
    for i in range(1, t.size):
        if branch[i] != branch[i - 1] or step[i] > jump_threshold:
            switches.append(BranchSwitch(time=float(t[i]), from_branch=int(branch[i - 1]),
                                         to_branch=int(branch[i]), step=float(step[i]),
                                         jump=bool(step[i] > jump_threshold)))
    for arr in (q, q_free, saturated, branch):
        arr.setflags(write=False)
    return PathSolution(method=method, times=t, q=q, q_free=q_free, branch=branch,
                        saturated=saturated, events=tuple(events), switches=tuple(switches),
                        start_branch=int(branch[0]), errors=errors,
                        joint_names=robot.joint_names)


def _events(robot, t, q, q_free, saturated, limits):
    events = []
    for j in range(6):
        col = saturated[:, j]
        if not col.any():
            continue
        edges = np.flatnonzero(np.diff(np.r_[0, col.astype(int), 0]))
        for a, b in zip(edges[::2], edges[1::2] - 1, strict=True):
            seg = slice(a, b + 1)
            if (q_free[seg, j] > limits.upper[j]).any():
                bound = "upper"
            elif (q_free[seg, j] < limits.lower[j]).any():
                bound = "lower"
            else:
                names = [c.name for c in limits.coupled if c.adjust == j]
                bound = names[0] if names else "coupled"
            events.append(SaturationEvent(
                joint=j + 1, joint_name=robot.joint_names[j], bound=bound,
                t_start=float(t[a]), t_end=float(t[b]),
                max_excess=float(np.abs(q_free[seg, j] - q[seg, j]).max())))
    return events
