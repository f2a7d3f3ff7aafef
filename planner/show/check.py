"""Everything about a show that can be known without solving (what ``planner check`` runs).

`check_show(path)` loads the show strictly (`planner.show.loader`), expands its items
(letters of texts included) and checks that every placed via point is within the robot's
reach: with a fixed tool orientation, that the closed-form IK has a solution within the
joint limits there (`planner.robots.Robot.reachability`); with key orientations (the
orientation between keys is only known after solving), that its distance from the
shoulder (the J2 axis) is at most the arm's reach a2 + ρ + |d6| + |p_FT| (DH lengths of
the model file). Every problem is reported, one per line, with its file, line and key path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from planner.errors import InputError
from planner.show.loader import ShowFileError, ShowFileErrors, collect_errors
from planner.show.schema import Show


@dataclass(frozen=True)
class Reach:
    """The arm's reach figures for a show.

    Attributes:
        reach: the largest distance of the TCP from the shoulder, m.
        margin: the smallest (reach − distance from the shoulder) over all via points, m.
        worst: (sequence index, label) of the via point with that margin.
    """

    reach: float
    margin: float
    worst: tuple[int, str]


@dataclass(frozen=True)
class CheckResult:
    """A show that passed `check_show`.

    Attributes:
        show: the loaded `Show`.
        items: the composer's items (`planner.show.items.ShowItems`).
        reach: the reach figures (`Reach`).
        seconds: wall time of the check, s.
    """

    show: Show
    items: object
    reach: Reach
    seconds: float

    def summary(self) -> str:
        """One line: the show, its robot, items, via points, transitions and reach margin."""
        show = self.show
        n_items = len(self.items.items)
        n_via = sum(it.primitive.num_via_points for it in self.items.items)
        libs = ", ".join(f"{k} ({len(v)} primitives)" for k, v in show.primitives.items())
        return (f"{show.file}: ok: {show.robot}, {len(show.sequence)} sequence item(s) → "
                f"{n_items} primitive(s), {n_via} via points, {max(n_items - 1, 0)} "
                f"transition(s), method {show.method}; libraries {libs or '(none)'}; "
                f"reach margin {self.reach.margin * 1e3:.0f} mm (at "
                f"sequence[{self.reach.worst[0]}] {self.reach.worst[1]!r})")


def check_show(path) -> CheckResult:
    """Validate a show file without solving.

    Raises:
        ShowFileError: the one problem found; ShowFileErrors: all of them (one per line).
    """
    began = time.perf_counter()
    show, errors = collect_errors(path)
    if errors:
        _raise(errors)
    from planner.show.items import show_items

    items = show_items(show)
    reach, problems = check_reach(show, items)
    if problems:
        _raise(problems)
    return CheckResult(show=show, items=items, reach=reach,
                       seconds=time.perf_counter() - began)


def _raise(errors):
    errors = sorted(errors, key=lambda e: e.line or 0)
    if len(errors) == 1:
        raise errors[0]
    raise ShowFileErrors(errors)


def check_reach(show: Show, items) -> tuple[Reach, list[ShowFileError]]:
    """The reach figures of the placed via points, and one error per sequence item whose
    via points the arm cannot reach (see the module docstring)."""
    from planner import robots

    robot = robots.load(show.robot)
    X_FT = show.tool.X_FT
    robot = robot.with_tcp(X_FT)
    X_BW = show.workspace.X_BW
    dh = robot.dh
    if dh is None:
        raise InputError("the model has no planner:kinematics DH table; the reach check "
                         "and the IK need one", name="robot", value=show.robot,
                         source=show.file)
    reach = float(dh.a[1] + np.hypot(dh.a[2], dh.d[3]) + abs(dh.d[5])
                  + np.linalg.norm(X_FT[:3, 3]))
    problems: list[ShowFileError] = []
    margin, worst = np.inf, (0, "")
    fixed = show.orientation.mode == "fixed"
    R_BT = X_BW[:3, :3] @ show.orientation.R_WT
    by_sequence: dict[int, list] = {}
    for k, item in enumerate(items.items):
        p_B = items.placed_points(k) @ X_BW[:3, :3].T + X_BW[:3, 3]
        phi = np.arctan2(p_B[:, 1], p_B[:, 0])
        shoulder = np.column_stack([dh.a[0] * np.cos(phi), dh.a[0] * np.sin(phi),
                                    np.full(len(phi), dh.d[0])])
        distance = np.linalg.norm(p_B - shoulder, axis=1)
        m = reach - distance
        j = int(np.argmin(m))
        if m[j] < margin:
            margin, worst = float(m[j]), (items.sequence_index[k], item.label)
        bad = m < 0
        why = np.where(bad, "farther from the shoulder than the arm's reach", "")
        if fixed and not bad.all():
            X = np.tile(np.eye(4), (len(p_B), 1, 1))
            X[:, :3, :3] = R_BT
            X[:, :3, 3] = p_B
            result = robot.reachability(X)
            ok = result.mask.any(axis=1)
            exists = result.reachable.any(axis=1)
            why = np.where(bad, why, np.where(~exists, "no IK solution with the tool "
                                              "orientation", np.where(~ok, "beyond the joint"
                                                                      " limits on every IK "
                                                                      "branch", "")))
            bad = bad | ~ok
        for v in np.flatnonzero(bad):
            by_sequence.setdefault(items.sequence_index[k], []).append(
                (item.label, int(v), p_B[v], distance[v], str(why[v])))
    for i, found in sorted(by_sequence.items()):
        label, v, p, d, why = found[0]
        total = len(found)
        problems.append(ShowFileError(
            f"{total} placed via point(s) out of the robot's reach; the first: "
            f"{label!r} via point {v} at p_B = ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f}) m, "
            f"{d:.3f} m from the shoulder: {why}", file=show.file,
            line=show.line(f"sequence[{i}].place"), key=f"sequence[{i}].place",
            valid=f"within {reach:.3f} m of the shoulder and reachable with the tool's "
            "orientation"))
    return Reach(reach=reach, margin=float(margin), worst=worst), problems


__all__ = ["CheckResult", "Reach", "ShowFileError", "ShowFileErrors", "check_reach",
           "check_show"]
