"""Readers of a build folder's outputs (``planner build``): joints, via points, TCP
trajectory and report.

Formats (units in a ``#`` comment line before the header; comment lines are skipped):
``joints.csv`` ``t,q1..q6`` (s, rad, model convention); ``via_points.csv``
``t,x,y,z,item,label,kind`` (s, m, item index, free label, "primitive" | "transition", or
"end" on the last row, where no segment starts);
``trajectory.csv`` ``t,x,y,z,vx,…`` (s, m, …; only t, x, y, z are read here);
``report.json`` an object with at least ``robot``. Extra columns are ignored; every error
names the file, the line and the column.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner.errors import InputError

JOINT_COLUMNS = ("t", "q1", "q2", "q3", "q4", "q5", "q6")
VIA_COLUMNS = ("t", "x", "y", "z", "item", "label", "kind")
TRAJECTORY_COLUMNS = ("t", "x", "y", "z")
KINDS = ("primitive", "transition")


@dataclass(frozen=True)
class ViaPoints:
    """Via points of a build: times (n,) s, points (n, 3) m, item (n,) int, label (n,) str,
    kind (n,) str ("primitive" or "transition": the segment that starts there)."""

    times: np.ndarray
    points: np.ndarray
    item: np.ndarray
    label: tuple[str, ...]
    kind: tuple[str, ...]


def _rows(path: Path, required: tuple[str, ...]):
    """(header, [(lineno, cells)]) of a CSV whose header holds the required columns."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", source=str(path)) from None
    header = None
    rows = []
    for lineno, row in enumerate(csv.reader(text.splitlines()), start=1):
        if not row or not "".join(row).strip() or row[0].lstrip().startswith("#"):
            continue
        cells = [c.strip() for c in row]
        if header is None:
            header = cells
            missing = [c for c in required if c not in header]
            if missing:
                raise InputError("missing columns", name="header", value=missing,
                                 valid=", ".join(required), source=f"{path}:{lineno}")
            continue
        if len(cells) != len(header):
            raise InputError(f"expected {len(header)} values, found {len(cells)}",
                             source=f"{path}:{lineno}")
        rows.append((lineno, cells))
    if header is None:
        raise InputError("empty file: expected a header row", source=str(path))
    if not rows:
        raise InputError("no data rows after the header", source=str(path))
    return header, rows


def _numbers(path: Path, header, rows, columns) -> np.ndarray:
    idx = [header.index(c) for c in columns]
    out = np.empty((len(rows), len(columns)))
    for r, (lineno, cells) in enumerate(rows):
        for k, (c, i) in enumerate(zip(columns, idx, strict=True)):
            try:
                v = float(cells[i])
            except ValueError:
                raise InputError("not a number", name=c, value=cells[i],
                                 source=f"{path}:{lineno}") from None
            if not math.isfinite(v):
                raise InputError("must be finite", name=c, value=cells[i],
                                 source=f"{path}:{lineno}")
            out[r, k] = v
    return out


def _increasing(path: Path, rows, t: np.ndarray) -> None:
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError("times must increase strictly", name="t", value=t[i],
                         source=f"{path}:{rows[i][0]}")


def read_joints_csv(path) -> tuple[np.ndarray, np.ndarray]:
    """``joints.csv`` → (times (N,) s, q (N, 6) rad)."""
    path = Path(path)
    header, rows = _rows(path, JOINT_COLUMNS)
    data = _numbers(path, header, rows, JOINT_COLUMNS)
    _increasing(path, rows, data[:, 0])
    return data[:, 0], data[:, 1:]


def read_trajectory_csv(path) -> tuple[np.ndarray, np.ndarray]:
    """``trajectory.csv`` → (times (N,) s, TCP positions (N, 3) m in the base frame)."""
    path = Path(path)
    header, rows = _rows(path, TRAJECTORY_COLUMNS)
    data = _numbers(path, header, rows, TRAJECTORY_COLUMNS)
    _increasing(path, rows, data[:, 0])
    return data[:, 0], data[:, 1:]


def read_via_points_csv(path) -> ViaPoints:
    """``via_points.csv`` → `ViaPoints`."""
    path = Path(path)
    header, rows = _rows(path, VIA_COLUMNS)
    data = _numbers(path, header, rows, ("t", "x", "y", "z", "item"))
    item = data[:, 4]
    for r, v in enumerate(item):
        if v != round(v) or v < 0:
            raise InputError("must be an item index (integer ≥ 0)", name="item", value=v,
                             source=f"{path}:{rows[r][0]}")
    i_label, i_kind = header.index("label"), header.index("kind")
    kinds = []
    for r, (lineno, cells) in enumerate(rows):
        kind = cells[i_kind]
        if kind == "end" and r == len(rows) - 1 and kinds:
            kind = kinds[-1]        # the last point closes the segment before it
        elif kind not in KINDS:
            raise InputError("unknown segment kind", name="kind", value=kind,
                             valid=" or ".join(KINDS) + " ('end' on the last row)",
                             source=f"{path}:{lineno}")
        kinds.append(kind)
    if data.shape[0] > 1 and np.any(np.diff(data[:, 0]) < 0):
        i = int(np.argmax(np.diff(data[:, 0]) < 0)) + 1
        raise InputError("times must not decrease", name="t", value=data[i, 0],
                         source=f"{path}:{rows[i][0]}")
    return ViaPoints(times=data[:, 0], points=data[:, 1:4], item=item.astype(int),
                     label=tuple(cells[i_label] for _, cells in rows), kind=tuple(kinds))


def read_report(path) -> dict:
    """``report.json`` → its object (a dict with at least ``robot``, a string)."""
    path = Path(path)
    try:
        report = json.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", source=str(path)) from None
    except json.JSONDecodeError as exc:
        raise InputError(f"not JSON: {exc.msg} at line {exc.lineno}",
                         source=str(path)) from None
    if not isinstance(report, dict):
        raise InputError("must hold a JSON object", value=type(report).__name__,
                         source=str(path))
    robot = report.get("robot")
    if not isinstance(robot, str) or not robot:
        raise InputError("missing or not a robot name", name="robot", value=robot,
                         source=str(path))
    return report


__all__ = ["ViaPoints", "read_joints_csv", "read_trajectory_csv", "read_via_points_csv",
           "read_report"]
