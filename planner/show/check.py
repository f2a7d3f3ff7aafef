"""Everything about a show that can be known without solving (what ``planner check`` runs).

`check_show(path)` loads the show strictly (`planner.show.loader`), expands its items
(letters of texts included) and checks that every placed via point is within the robot's
reach (`check_reach`): with a fixed tool orientation, that the closed-form IK has a
solution within the joint limits there (`planner.robots.Robot.reachability`); with key
orientations (the orientation between keys is only known after solving), that its
distance from the shoulder (the J2 axis) is at most the arm's reach a2 + ρ + |d6| + |p_FT|
(DH lengths of the model file). It also checks that pen-down via points lie on the sheet
and that no via point lies inside a box of the cell (`check_placement`). Every problem
is reported, one per line, with its file, line and key path.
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
                f"{n_items} primitive(s), {n_via} primitive via points, {max(n_items - 1, 0)} "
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
    reach, problems = check_items(show, items)
    if problems:
        _raise(problems)
    return CheckResult(show=show, items=items, reach=reach,
                       seconds=time.perf_counter() - began)


def _raise(errors):
    errors = sorted(errors, key=lambda e: e.line or 0)
    if len(errors) == 1:
        raise errors[0]
    raise ShowFileErrors(errors)


def check_items(show: Show, items) -> tuple[Reach, list[ShowFileError]]:
    """All the checks of the placed items: reach (`check_reach`), the sheet and the boxes
    (`check_placement`)."""
    reach, problems = check_reach(show, items)
    return reach, problems + check_placement(show, items)


#: How far (m) a pen-down via point may lie off the sheet's plane.
SHEET_TOLERANCE = 1e-6


def check_placement(show: Show, items) -> list[ShowFileError]:
    """Pen-down via points (segments in contact, of primitives drawn in the writing
    plane) must lie on the sheet when the workspace has one: 0 ≤ x ≤ width,
    0 ≤ y ≤ height, z = 0 in W (± `SHEET_TOLERANCE`); and no via point may lie inside
    a box of the cell unless ``[tool, box]`` is in ``cell.contact_allowed``."""
    from planner.robots import pose

    problems: list[ShowFileError] = []
    sheet = show.workspace.sheet
    allowed = {frozenset(pair) for pair in show.cell.contact_allowed}
    boxes = [(box, np.linalg.inv(pose(box.translation, box.rotation, degrees=True)))
             for box in show.cell.boxes if frozenset(("tool", box.name)) not in allowed]
    off_sheet: dict[int, tuple] = {}
    in_box: dict[int, tuple] = {}
    for k, item in enumerate(items.items):
        i = items.sequence_index[k]
        p_W = items.placed_points(k)
        prim = item.primitive
        if sheet is not None and prim.frame == "writing_plane" and prim.contact is not None:
            down = np.zeros(len(p_W), dtype=bool)
            down[:-1] |= prim.contact
            down[1:] |= prim.contact
            tol = SHEET_TOLERANCE
            off = down & ((p_W[:, 0] < -tol) | (p_W[:, 0] > sheet.width + tol) |
                          (p_W[:, 1] < -tol) | (p_W[:, 1] > sheet.height + tol) |
                          (np.abs(p_W[:, 2]) > tol))
            if off.any() and i not in off_sheet:
                v = int(np.argmax(off))
                off_sheet[i] = (item.label, v, p_W[v], int(off.sum()))
        for box, X_box_W in boxes:
            p_box = p_W @ X_box_W[:3, :3].T + X_box_W[:3, 3]
            inside = np.all(np.abs(p_box) < np.asarray(box.size) / 2, axis=1)
            if inside.any() and i not in in_box:
                v = int(np.argmax(inside))
                in_box[i] = (item.label, v, p_W[v], box.name)
    for i, (label, v, p, count) in off_sheet.items():
        problems.append(ShowFileError(
            f"{count} pen-down via point(s) off the sheet; the first: {label!r} via point "
            f"{v} at p_W = ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m", file=show.file,
            line=show.line(f"sequence[{i}].place"), key=f"sequence[{i}].place",
            valid=f"0 ≤ x ≤ {sheet.width:g} m, 0 ≤ y ≤ {sheet.height:g} m, z = 0 in W "
            "(workspace.sheet)"))
    for i, (label, v, p, name) in in_box.items():
        problems.append(ShowFileError(
            f"{label!r} via point {v} at p_W = ({p[0]:.4f}, {p[1]:.4f}, {p[2]:.4f}) m is "
            f"inside the box {name!r}", file=show.file,
            line=show.line(f"sequence[{i}].place"), key=f"sequence[{i}].place",
            valid=f"outside the box, or [tool, {name}] in cell.contact_allowed"))
    return problems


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


__all__ = ["CheckResult", "Reach", "ShowFileError", "ShowFileErrors", "check_items",
           "check_placement", "check_reach", "check_show"]
