"""The last gate before writing: the program checked as the controller will run it.

`check_written` takes the program as it is written (parsed back from its text by
`planner.export.readback`, so after the rounding of joint values to 0.001 deg and of times
to whole ms, ``min_step`` and the paging into several files), converts the controller
joints back to model radians (`planner.export.conventions`), joins the written points by
straight lines in joint space at the written times, and checks that motion:

- **positions** (and coupled limits such as FANUC's J3 = q3 − q2) at every written point
  and on samples of every move no more than `SAMPLE_STEP` apart in every joint;
- **speeds**: each move's Δq/Δt (the move's constant speed);
- **accelerations**, where limits are given: the program's speed is piecewise constant,
  so its acceleration is a change of speed, at each written point k (of the timed moves):
  a_k = (v_{k+1} − v_k) / ((Δt_k + Δt_{k+1}) / 2), the change of move speed over the mean
  of the two moves' durations; the program starts and ends at rest (``FINE``), so at the
  first and last point the speed changes from or to 0 over half a move;
- the **TCP's acceleration**, where its limit is given: at each written point the change
  of the TCP's chord speed (Δp/Δt of the moves, by forward kinematics of the points) over
  the same mean duration, from and to rest;
- **torques**, where limits are given: the inverse dynamics τ(q_k, v̄_k, a_k) at each
  written point, v̄_k the mean of the speeds of the two moves that meet there;
- **collisions**: the caller's check (e.g. the build's cell and self-collision check,
  `planner.robots.cell.collision.check_collisions`) on the same samples as the positions;
- the **deviation from the planned TCP path**: for each plan sample between written points
  a and b (by plan time), the TCP of the straight-line joints at the sample's proportional
  position between a and b (forward kinematics), against the planned TCP position of that
  sample; beyond ``tolerance`` (m; `TOLERANCE` by default) is a violation.

Limits are checked by `planner.robots.check_limits` (the plan's own check), with the same
`Limits`; what they hold is what is checked.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from planner.errors import CollisionError, InputError, LimitError
from planner.export.conventions import from_controller

#: Default tolerance of the written program's TCP deviation from the planned path, m.
TOLERANCE = 0.5e-3
#: Largest joint step between the samples of a move (positions, collisions), rad (0.5°).
SAMPLE_STEP = np.radians(0.5)

_POWER = {"velocity": 1.0, "acceleration": 2.0, "torque": 2.0, "tcp_acceleration": 2.0}


@dataclass(frozen=True, eq=False)
class WrittenReport:
    """The written program's check (`check_written`).

    Attributes:
        times: written time of each point, (M,) s from the first point (point 0 is where
            the approach move ends).
        q: written points, (M, 6) rad, model convention.
        plan_times: the plan time of each written point, (M,) s.
        limits: the `LimitReport` of the written motion (times are program times, s).
        sample_times, deviation: the plan's sample times (N,) s and the TCP deviation of
            the written motion from the planned TCP there, (N,) m.
        tolerance: the deviation allowed, m.
        collisions: the `CollisionReport` on the written motion, or ``None`` (not checked).
        planned_duration: the plan's duration, s.
    """

    times: np.ndarray
    q: np.ndarray
    plan_times: np.ndarray
    limits: object
    sample_times: np.ndarray
    deviation: np.ndarray
    tolerance: float
    collisions: object
    planned_duration: float

    @property
    def duration(self) -> float:
        """The written program's duration, s."""
        return float(self.times[-1])

    @property
    def max_deviation(self) -> float:
        """The largest TCP deviation from the planned path, m."""
        return float(self.deviation.max())

    @property
    def max_deviation_time(self) -> float:
        """Plan time of the largest TCP deviation, s."""
        return float(self.sample_times[int(np.argmax(self.deviation))])

    @property
    def ok(self) -> bool:
        """Within every checked limit and the tolerance, and free of collisions."""
        return (self.limits.ok and self.max_deviation <= self.tolerance and
                not (self.collisions is not None and self.collisions.collides))

    def move_at(self, t: float) -> int:
        """The move (1-based, as in the program; move 0 is the approach) running at program
        time ``t`` s (at a written point: the move that starts there)."""
        return int(np.clip(np.searchsorted(self.times, t, side="right"), 1,
                           self.times.size - 1))

    def _deviations(self) -> list[tuple[float, str]]:
        """(time, line) per move whose deviation exceeds the tolerance (its worst sample)."""
        bad = np.flatnonzero(self.deviation > self.tolerance)
        if not bad.size:
            return []
        t0 = self.plan_times[0]
        move = np.clip(np.searchsorted(self.plan_times, self.sample_times[bad], side="left"),
                       1, self.plan_times.size - 1)
        out = []
        for k in np.unique(move):
            i = bad[move == k][int(np.argmax(self.deviation[bad[move == k]]))]
            t = float(self.sample_times[i] - t0)
            out.append((t, f"t={t:.4f} s (move {int(k)}, {self.times[k - 1]:.3f}…"
                           f"{self.times[k]:.3f} s) TCP deviation: value "
                           f"{self.deviation[i] * 1e3:.4g} mm from the planned path, "
                           f"tolerance {self.tolerance * 1e3:g} mm"))
        return out

    def _lines(self) -> list[tuple[float, str]]:
        from planner.export.gate import violation_lines

        out = []
        for line, v in zip(violation_lines(self.limits),
                           sorted(self.limits.violations, key=lambda v: (v.t_start, v.joint)),
                           strict=True):
            head, rest = line.split(" ", 1)
            out.append((v.t_start, f"{head} (move {self.move_at(v.t_peak)}) {rest}"))
        out += self._deviations()
        c = self.collisions
        if c is not None and c.collides:
            out.append((c.first_time, f"t={c.first_time:.4f} s (move "
                        f"{self.move_at(c.first_time)}) collision: "
                        f"{' and '.join(c.first_pair)} (signed distance "
                        f"{c.clearance[c.first_index] * 1e3:.1f} mm)"))
        return sorted(out, key=lambda x: x[0])

    def deviation_lines(self) -> list[str]:
        """One line per move whose deviation exceeds the tolerance (at its worst sample)."""
        return [line for _, line in self._deviations()]

    def lines(self) -> list[str]:
        """One line per violation, in time order: limits (with the move), deviations (per
        move), the first collision."""
        return [line for _, line in self._lines()]

    def worst(self) -> float:
        """The uniform slow-down the worst figure alone would need (≥ 1): rate ratios as in
        `planner.export.fit_limits`; the deviation (chord sag) falls as the square of the
        slow-down; a collision asks for a little more."""
        worst = 1.0
        for kind, ratios in self.limits.peak_ratio.items():
            worst = max(worst, float(np.max(ratios)) ** (1.0 / _POWER[kind]))
        worst = max(worst, (self.max_deviation / self.tolerance) ** 0.5)
        if self.collisions is not None and self.collisions.collides:
            worst = max(worst, 1.01)
        return worst

    def raise_if_failing(self, what: str = "the written program") -> WrittenReport:
        """Raise unless `ok`: `LimitError` with one line per violation (`CollisionError`
        when a collision is the only one); otherwise return the report."""
        if self.ok:
            return self
        lines = self.lines()
        c = self.collisions
        if self.limits.ok and self.max_deviation <= self.tolerance:
            raise CollisionError(f"{what} collides", time=c.first_time, pair=c.first_pair,
                                 distance=float(c.clearance[c.first_index]), report=c)
        first = self.limits.first()
        hint = ("; the moves are too long for the path's curvature: lower min_step or "
                "raise the tolerance (outputs.min_step, outputs.tolerance)"
                if self.deviation_lines() else "")
        raise LimitError(f"{len(lines)} violation(s) in {what}, as the controller runs it "
                         f"(points joined by straight joint moves at the written times){hint}"
                         ":\n  " + "\n  ".join(lines), time=self._lines()[0][0],
                         joint=None if first is None else first.joint)

    def figures(self) -> dict:
        """For report.json: durations (s), deviation (mm), peak ratios per joint, position
        margin (deg), the smallest clearance (m) and what was not checked."""
        c = self.collisions
        near = None if c is None else c.nearest_approach()
        return {
            "ok": self.ok,
            "moves": int(self.times.size - 1),
            "duration": self.duration,
            "planned_duration": self.planned_duration,
            "stretch_ms": max(0.0, round(1e3 * (self.duration - self.planned_duration), 6)),
            "max_tcp_deviation_mm": 1e3 * self.max_deviation,
            "max_tcp_deviation_time": self.max_deviation_time - float(self.plan_times[0]),
            "tolerance_mm": 1e3 * self.tolerance,
            "peak_ratio": {k: [float(r) for r in v] for k, v in
                           self.limits.peak_ratio.items()},
            "violations": len(self.lines()),
            "min_clearance": None if near is None or not np.isfinite(near.distance)
            else near.distance,
            "min_clearance_pair": None if near is None or near.pair is None
            else list(near.pair),
            "unchecked": sorted(self.limits.unchecked) +
            (["collisions"] if c is None else []),
        }

    def summary(self) -> str:
        """A few lines for limits.txt and the build summary."""
        ratios = "; ".join(f"{k} " + " ".join(f"{r:.3f}" for r in v)
                           for k, v in self.limits.peak_ratio.items())
        lines = [f"written program: {self.times.size - 1} moves over {self.duration:.3f} s "
                 f"(the plan's {self.planned_duration:.4f} s), "
                 + ("within every checked limit and the tolerance" if self.ok else
                    f"{len(self.lines())} violation(s)"),
                 f"  TCP deviation from the planned path ≤ {self.max_deviation * 1e3:.3g} mm "
                 f"(at t={self.max_deviation_time - self.plan_times[0]:.3f} s; tolerance "
                 f"{self.tolerance * 1e3:g} mm)",
                 f"  peak |value|/limit per joint: {ratios or 'none checked'}"]
        c = self.collisions
        if c is None:
            lines.append("  collisions: not checked on the written program")
        else:
            lines.append(f"  collisions (written program): {c.summary()}")
        lines += [f"  {line}" for line in self.lines()]
        for kind, why in self.limits.unchecked.items():
            lines.append(f"  NOT checked {kind}: {why}")
        return "\n".join(lines)


def check_written(joint_trajectory, program, plan_times, *, robot, limits=None,
                  tolerance: float = TOLERANCE, payload=None,
                  collisions: Callable | None = None) -> WrittenReport:
    """Check a written program as the controller runs it (see the module docstring).

    Args:
        joint_trajectory: the plan, a `planner.robots.mapping.JointTrajectory` (its sample
            times and TCP targets ``X_BT``).
        program: the program read back, a `planner.export.readback.Program` (move 0 the
            approach; durations ms, joints deg in the controller's convention).
        plan_times: the plan time of each written point, (M,) s (`InstructionList.times`).
        robot: the `planner.robots.Robot` with the plan's TCP (forward kinematics, inverse
            dynamics).
        limits: the `planner.robots.Limits` to check (default: the robot's own).
        tolerance: the TCP deviation allowed, m (> 0).
        payload: ``(mass kg, p_FP m)`` for the torques, as for `map_trajectory`.
        collisions: ``(times (K,) s, q (K, 6) rad) ↦ CollisionReport``, or ``None`` (not
            checked).

    Raises:
        InputError: a program whose point count differs from ``plan_times``, a bad
            tolerance.
    """
    from planner.robots import Limits, check_limits
    from planner.robots.mapping.map import joint_torques

    jt = joint_trajectory
    tol = float(tolerance)
    if not (np.isfinite(tol) and tol > 0):
        raise InputError("must be a distance > 0 (m)", name="tolerance", value=tolerance)
    plan_times = np.asarray(plan_times, dtype=float)
    d = np.asarray(program.durations_ms, dtype=float)[1:] / 1000.0
    if plan_times.shape != (d.size + 1,) or d.size < 1 or np.any(d <= 0):
        raise InputError("the program's points do not match the plan's kept points",
                         name="program", value=int(d.size + 1), valid=plan_times.size)
    limits = Limits.of(robot) if limits is None else limits
    q = from_controller(jt.robot_name, program.joints)
    times = np.concatenate([[0.0], np.cumsum(d)])
    v = np.diff(q, axis=0) / d[:, None]                        # (M−1, 6) rad/s

    # positions, speeds, collisions: samples along each move (the move's speed)
    n = np.maximum(1, np.ceil(np.abs(np.diff(q, axis=0)).max(axis=1) / SAMPLE_STEP))
    n = n.astype(int)
    move = np.repeat(np.arange(d.size), n)
    first = np.cumsum(n) - n                                   # each move's first sample
    frac = (np.arange(move.size) - first[move]) / n[move]      # 0, 1/k, …, (k−1)/k
    ts = np.append(times[move] + frac * d[move], times[-1])
    qs = np.vstack([q[move] + frac[:, None] * (q[move + 1] - q[move]), q[-1]])
    vs = np.vstack([v[move], v[-1]])
    rates = dataclasses.replace(limits, acceleration=None, torque=None)
    a_report = check_limits(robot, ts, qs, vs, limits=rates)

    # accelerations and torques at the points: from rest, to rest
    vel = np.vstack([np.zeros(6), v, np.zeros(6)])             # speed before/after point k
    span = np.concatenate([[d[0] / 2], (d[:-1] + d[1:]) / 2, [d[-1] / 2]])
    acc = np.diff(vel, axis=0) / span[:, None]
    mean = (vel[:-1] + vel[1:]) / 2
    tau = None
    if limits.torque is not None:
        tau = joint_torques(robot, q, mean, acc, payload)
    tcp_acc = None
    if limits.tcp_acceleration is not None:
        # the TCP's acceleration the same way: the change of the chord speed at each point
        p_k = robot.fk(q)[:, :3, 3]
        chord = np.vstack([np.zeros(3), np.diff(p_k, axis=0) / d[:, None], np.zeros(3)])
        tcp_acc = np.diff(chord, axis=0) / span[:, None]
    points = dataclasses.replace(limits, lower=None, upper=None, coupled=(), velocity=None)
    b_report = check_limits(robot, times, q, mean, acc, tau, limits=points,
                            tcp_acceleration=tcp_acc)

    order = {"position": 0, "velocity": 1, "acceleration": 2, "torque": 3,
             "tcp_acceleration": 4}
    at_points = ("acceleration", "torque", "tcp_acceleration")
    violations = tuple(sorted(
        [x for x in a_report.violations if x.kind in ("position", "velocity")] +
        [x for x in b_report.violations if x.kind in at_points],
        key=lambda x: (order[x.kind], x.joint, x.t_start)))
    peak = {k: src.peak_ratio[k] for k, src in (("velocity", a_report),
                                                ("acceleration", b_report),
                                                ("torque", b_report),
                                                ("tcp_acceleration", b_report))
            if k in src.peak_ratio}
    report = type(a_report)(violations=violations, checked=dict(limits.sources),
                            unchecked=limits.unchecked(), peak_ratio=peak)

    # the deviation of the TCP from the planned path
    st = np.asarray(jt.times, dtype=float)
    seg = np.clip(np.searchsorted(plan_times, st, side="right") - 1, 0, d.size - 1)
    w = np.clip((st - plan_times[seg]) / (plan_times[seg + 1] - plan_times[seg]), 0, 1)
    q_line = q[seg] + w[:, None] * (q[seg + 1] - q[seg])
    p = robot.fk(q_line)[:, :3, 3]
    deviation = np.linalg.norm(p - np.asarray(jt.X_BT)[:, :3, 3], axis=1)

    col = None if collisions is None else collisions(ts, qs)
    return WrittenReport(times=times, q=q, plan_times=plan_times, limits=report,
                         sample_times=st, deviation=deviation, tolerance=tol,
                         collisions=col, planned_duration=float(st[-1] - st[0]))


def check_written_samples(joint_trajectory, data: bytes, *, robot, limits=None) -> None:
    """Check ``trajectory.xml`` as written (``data``, its bytes, read back by
    `planner.export.readback.parse_xml`): one point per sample of the plan, at the plan's
    times, each joint within the file's rounding (`XML_ROUNDING`) of the checked plan
    (so its speeds are the plan's), and every position within ``limits`` (the rounding
    can carry a value at its limit past it).

    Raises:
        LimitError: a written position beyond a limit (one line per violation).
        InputError: the file's points, times or joints are not the plan's.
    """
    from planner.export.gate import violation_lines
    from planner.export.readback import parse_xml
    from planner.robots import Limits, check_limits

    jt = joint_trajectory
    _, _, t, q_deg = parse_xml(data)
    plan_t = np.asarray(jt.times, dtype=float) - float(jt.times[0])
    if t.shape != plan_t.shape:
        raise InputError("trajectory.xml as written has not one point per sample of the "
                         "plan; nothing written", name="trajectory.xml", value=t.size,
                         valid=plan_t.size)
    dt = float(np.abs(t - plan_t).max())
    dq = float(np.abs(q_deg - np.degrees(jt.q)).max())
    if dt > XML_ROUNDING["t"] or dq > XML_ROUNDING["q"]:
        raise InputError("trajectory.xml as written is not the checked plan; nothing "
                         "written", name="trajectory.xml",
                         value=f"times off by {dt:.3g} s, joints by {dq:.3g} deg",
                         valid=f"within {XML_ROUNDING['t']:g} s and "
                         f"{XML_ROUNDING['q']:g} deg (its rounding)")
    limits = Limits.of(robot) if limits is None else limits
    positions = dataclasses.replace(limits, velocity=None, acceleration=None, torque=None,
                                    tcp_acceleration=None)
    report = check_limits(robot, t, np.radians(q_deg), limits=positions)
    if not report.ok:
        first = report.first()
        raise LimitError("trajectory.xml as written goes past a position limit (its "
                         "rounding to 0.0001 deg); nothing written:\n  "
                         + "\n  ".join(violation_lines(report)), time=first.t_start,
                         joint=first.joint)


#: How far trajectory.xml's numbers may be from the plan's: half the last digit written
#: (times to 1e-6 s, joints to 1e-4 deg), with room for the binary-to-decimal rounding.
XML_ROUNDING = {"t": 0.5e-6 * (1 + 1e-6), "q": 0.5e-4 * (1 + 1e-6)}


__all__ = ["SAMPLE_STEP", "TOLERANCE", "XML_ROUNDING", "WrittenReport", "check_written",
           "check_written_samples"]
