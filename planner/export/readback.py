"""Readers of what the exporters and the build write, for round trips and the preview.

Programs: TP ``.ls``, RAPID ``.mod`` and the XML of Fig. 7.10; they read only the subset
the planner writes and raise `InputError` on anything else.

A build folder's outputs (``planner build``; units in a ``#`` comment line before the
header; comment lines are skipped): ``joints.csv`` ``t,q1..q6`` (s, rad, model
convention); ``via_points.csv`` ``t,x,y,z,item,label,kind`` (s, m, item index, free label,
"primitive" | "transition", or "end" on the last row, where no segment starts);
``trajectory.csv`` ``t,x,y,z,vx,…`` (s, m, …; only t, x, y, z are read here);
``report.json`` an object with at least ``robot``. Extra columns are ignored; every error
names the file, the line and the column.
"""

from __future__ import annotations

import csv
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner import files
from planner._checks import increasing
from planner.errors import InputError


@dataclass(frozen=True)
class Program:
    """Moves read back from a program: durations (M,) ms (the first, the approach, 0),
    joints (M, 6) degrees (controller convention), zones (M,), the approach speed as
    written (``"10%"``, ``"v100"``), and the program/module names in call order."""

    durations_ms: np.ndarray
    joints: np.ndarray
    zones: tuple[str, ...]
    approach: str
    names: tuple[str, ...]

    @property
    def time_ms(self) -> np.ndarray:
        """Cumulative time of each point, ms from the first."""
        return np.cumsum(self.durations_ms)


_TP_MOVE = re.compile(r" *(\d+):J P\[(\d+)\] (\d+)(%|msec) (FINE|CNT\d+) ;")
_TP_CALL = re.compile(r" *\d+:  CALL ([A-Z][A-Z0-9_]*) ;")
_TP_POS = re.compile(r"P\[(\d+)\]\{\n   GP1:\n\tUF : \d+, UT : \d+,\n(.*?)\n\};", re.S)
_TP_J = re.compile(r"J(\d)=\s*(-?\d+\.\d+) deg")
#: A position's joints as `planner.export.tp` writes them (read as `_TP_J` reads them).
_TP_J_AS_WRITTEN = re.compile(
    r"\tJ1= *(-?\d+\.\d+) deg,\tJ2= *(-?\d+\.\d+) deg,\tJ3= *(-?\d+\.\d+) deg,\n"
    r"\tJ4= *(-?\d+\.\d+) deg,\tJ5= *(-?\d+\.\d+) deg,\tJ6= *(-?\d+\.\d+) deg")


def _sections(text: str) -> dict:
    if not text.startswith("/PROG  "):
        raise InputError("not a TP ASCII program (no /PROG line)", name="text")
    out = {"name": text.split("\n", 1)[0][7:].strip()}
    for tag in ("/ATTR", "/MN", "/POS", "/END"):
        if f"\n{tag}\n" not in text and not text.endswith(f"\n{tag}\n"):
            raise InputError(f"missing the {tag} section", name=out["name"])
    out["mn"] = text.split("\n/MN\n", 1)[1].split("\n/POS\n", 1)[0]
    out["pos"] = text.split("\n/POS\n", 1)[1].rsplit("/END", 1)[0]
    out["attr"] = text.split("\n/ATTR\n", 1)[1].split("\n/MN\n", 1)[0]
    return out


def parse_tp(program) -> Program:
    """Moves of a TP program (text), or of a paged set ({file name: text}, main ``NAME.ls``
    first in the dict as `format_tp` returns it)."""
    if isinstance(program, dict):
        texts = {_sections(t)["name"]: t for t in program.values()}
        main = _sections(next(iter(program.values())))
        pages = [m.group(1) for m in map(_TP_CALL.fullmatch, main["mn"].split("\n")) if m]
        if not pages:
            raise InputError("the main program calls no page", name=main["name"])
        parts = [parse_tp(texts[p]) for p in pages]
        return Program(np.concatenate([p.durations_ms for p in parts]),
                       np.concatenate([p.joints for p in parts]),
                       sum((p.zones for p in parts), ()), parts[0].approach,
                       (main["name"], *pages))
    s = _sections(program)
    fast = _tp_as_written(s)
    if fast is not None:
        return fast
    durations, zones, refs, approach = [], [], [], ""
    for k, line in enumerate(s["mn"].split("\n"), start=1):
        m = _TP_MOVE.fullmatch(line)
        if not m or int(m.group(1)) != k:
            raise InputError("not a numbered joint move of the planner", name=s["name"],
                             index=k, value=line)
        refs.append(int(m.group(2)))
        if m.group(4) == "%":
            approach = m.group(3) + "%"
            durations.append(0)
        else:
            durations.append(int(m.group(3)))
        zones.append(m.group(5))
    pos = {}
    for m in _TP_POS.finditer(s["pos"]):
        written = _TP_J_AS_WRITTEN.fullmatch(m.group(2))   # J1…J6 in order, once each
        if written is not None:
            pos[int(m.group(1))] = [float(v) for v in written.groups()]
            continue
        vals = dict((int(a), float(b)) for a, b in _TP_J.findall(m.group(2)))
        if sorted(vals) != [1, 2, 3, 4, 5, 6]:
            raise InputError("a position without J1…J6", name=s["name"], index=m.group(1))
        pos[int(m.group(1))] = [vals[i] for i in range(1, 7)]
    try:
        joints = np.array([pos[r] for r in refs], dtype=float).reshape(-1, 6)
    except KeyError as exc:
        raise InputError("a move refers to a missing position", name=s["name"],
                         value=exc.args[0]) from None
    return Program(np.array(durations, dtype=np.int64), joints, tuple(zones), approach,
                   (s["name"],))


#: A position block exactly as `planner.export.tp` writes it (J1…J6 in order, as
#: `_TP_J_AS_WRITTEN` reads them; groups: P, J1, …, J6).
_TP_BLOCK = re.compile(_TP_POS.pattern.replace("(.*?)", _TP_J_AS_WRITTEN.pattern))


def _tiles(pattern: re.Pattern, text: str, last_newline: bool) -> list | None:
    """The groups of each match of ``pattern`` when ``text`` is nothing but its matches,
    one a line (and a last newline if ``last_newline``), else ``None``."""
    out, at = [], 0
    for m in pattern.finditer(text):
        if m.start() != at or (m.end() < len(text) and text[m.end()] != "\n"):
            return None
        out.append(m.groups())
        at = m.end() + 1
    return out if out and at - 1 + last_newline == len(text) else None


def _tp_as_written(s: dict) -> Program | None:
    """`parse_tp`'s `Program` of one program's sections ``s`` when its /MN and /POS
    sections are exactly as `planner.export.tp` writes them (every line a `_TP_MOVE`,
    every block a `_TP_BLOCK`, nothing else): the numbers `parse_tp` reads line by line
    and block by block, read in one pass of each section; ``None`` otherwise (then read
    line by line, naming what is wrong)."""
    moves = _tiles(_TP_MOVE, s["mn"], False)     # (line, P, speed, unit, zone) each
    blocks = _tiles(_TP_BLOCK, s["pos"], True)   # (P, J1, …, J6) each
    if moves is None or blocks is None or \
            [int(m[0]) for m in moves] != list(range(1, len(moves) + 1)):
        return None
    row = {int(b[0]): k for k, b in enumerate(blocks)}   # the last of a P, as parse_tp
    try:
        take = [row[int(m[1])] for m in moves]
    except KeyError:
        return None
    values = np.array([b[1:] for b in blocks], dtype=float).reshape(-1, 6)
    approach = next((m[2] + "%" for m in reversed(moves) if m[3] == "%"), "")
    durations = [0 if m[3] == "%" else int(m[2]) for m in moves]
    return Program(np.array(durations, dtype=np.int64), values[take],
                   tuple(m[4] for m in moves), approach, (s["name"],))


_R_TARGET = re.compile(r"  CONST jointtarget (jt\d+) := \[\[([^\]]*)\],\[([^\]]*)\]\];")
_R_MOVE = re.compile(r"    MoveAbsJ (jt\d+), (v\w+)(?:\\T:=(\d+\.\d+))?, (\w+), (\w+);")
_R_CALL = re.compile(r"    (\w+);")
_R_PROC = re.compile(r"  PROC (\w+)\(\)\n(.*?)\n  ENDPROC", re.S)


def parse_rapid(module) -> Program:
    """Moves of a RAPID module (text), or of a split set ({file name: text}, the main module
    first as `format_rapid` returns it)."""
    texts = list(module.values()) if isinstance(module, dict) else [module]
    targets, procs, names = {}, {}, []
    for text in texts:
        if not text.startswith("MODULE ") or not text.rstrip().endswith("ENDMODULE"):
            raise InputError("not a RAPID module", name="module")
        names.append(text.split("\n", 1)[0][7:].strip())
        for m in _R_TARGET.finditer(text):
            targets[m.group(1)] = [float(v) for v in m.group(2).split(",")]
            if len(targets[m.group(1)]) != 6 or m.group(3).count(",") != 5:
                raise InputError("a jointtarget without 6 + 6 values", name=m.group(1))
        for m in _R_PROC.finditer(text):
            procs[m.group(1)] = m.group(2).split("\n")
    if "main" not in procs:
        raise InputError("no PROC main()", name=names[0])
    durations, joints, zones, approach = [], [], [], ""

    def run(proc, depth=0):
        nonlocal approach
        for line in procs[proc]:
            m = _R_MOVE.fullmatch(line)
            if m:
                if m.group(3) is None:
                    approach = m.group(2)
                    durations.append(0)
                else:
                    durations.append(int(round(float(m.group(3)) * 1000)))
                joints.append(targets[m.group(1)])
                zones.append(m.group(4))
                continue
            c = _R_CALL.fullmatch(line)
            if c and c.group(1) in procs and depth < 2:
                run(c.group(1), depth + 1)

    run("main")
    return Program(np.array(durations, dtype=np.int64), np.array(joints, dtype=float)
                   .reshape(-1, 6), tuple(zones), approach, tuple(names))


def parse_xml(data: bytes):
    """(dt s, tf s, times (N,) s, joints (N, 6) degrees) of a Fig. 7.10 XML file.

    A file exactly as `planner.export.files.format_xml` writes it is read without the XML
    parser (`_read_as_written`, 3–4 times faster): its numbers are read from between its
    quotes and the file must then be, byte for byte, what `format_xml` writes of those
    numbers (`planner.export.files.xml_document`: a well-formed document of the planner's
    elements and attributes, nothing else). Any other file is read by the XML parser.
    Both give the same numbers."""
    fast = _read_as_written(data) if isinstance(data, bytes) else None
    if fast is not None:
        return fast
    from lxml import etree

    root = etree.fromstring(data)
    if root.tag != "trajectory" or root[0].tag != "data":
        raise InputError("not a <trajectory> with <data> first", name="xml")
    dt, tf = float(root[0].get("dt")), float(root[0].get("tf"))
    pts = root.findall("point")
    # the strings converted by numpy at once (float() per value took twice as long)
    rows = np.array([[p.get(k) for k in _XML_POINT] for p in pts], dtype=float)
    rows = rows.reshape(-1, len(_XML_POINT))
    return dt, tf, rows[:, 0], rows[:, 1:]


_XML_POINT = ("t", "q1", "q2", "q3", "q4", "q5", "q6")
_XML_NUMBER = rb'-?[0-9]+\.[0-9]+'
#: trajectory.xml's first lines as written (groups: dt, tf).
_XML_HEAD = re.compile(rb"<\?xml version='1\.0' encoding='UTF-8'\?>\n<trajectory>\n"
                       rb'  <data dt="(' + _XML_NUMBER + rb')" tf="(' + _XML_NUMBER +
                       rb')"/>\n')
_XML_TAIL = b"</trajectory>\n"
#: The longest number read from between quotes without the XML parser (characters).
_XML_WIDTH = 15


def _read_as_written(data: bytes):
    """`parse_xml`'s result for a file exactly as `format_xml` writes it, else ``None``.

    The point lines' numbers are the text between their quotes (14 quotes a line), each
    read as an integer of its digits over a power of ten (both exact in binary, so the
    quotient is the correctly rounded number, as ``float`` reads it); the file must then
    equal `planner.export.files.xml_document` of the numbers read, which proves that
    they are all of it and written as `format_xml` writes them."""
    from planner.export.files import xml_document

    head = _XML_HEAD.match(data)
    if head is None or not data.endswith(_XML_TAIL):
        return None
    body = np.frombuffer(data, dtype=np.uint8)[head.end():len(data) - len(_XML_TAIL)]
    quotes = np.flatnonzero(body == ord('"'))
    per_line = 2 * len(_XML_POINT)
    if quotes.size % per_line:
        return None
    start, end = quotes[0::2] + 1, quotes[1::2]
    width = end - start
    if width.size and not (width.min() >= 3 and width.max() <= _XML_WIDTH):
        return None
    values = _decimals(body, end, width).reshape(-1, len(_XML_POINT))
    dt, tf = float(head.group(1)), float(head.group(2))
    if xml_document(dt, tf, values[:, 0], values[:, 1:]) != data:
        return None
    return dt, tf, values[:, 0], values[:, 1:]


def _decimals(text: np.ndarray, end: np.ndarray, width: np.ndarray) -> np.ndarray:
    """The numbers ``-?[0-9]+.[0-9]+`` of the bytes ``text`` ending before ``end`` (K,)
    and ``width`` (K,) characters long (≤ `_XML_WIDTH`: the digits' integer is below
    2**53); nonsense (any number) for other text, which the caller's comparison refuses.
    Read a column of characters at a time, from the right."""
    mantissa = np.zeros(end.size, dtype=np.int64)
    scale = np.ones(end.size, dtype=np.int64)
    places = np.full(end.size, -1)
    negative = np.zeros(end.size, dtype=bool)
    for j in range(int(width.max(initial=0))):
        c = np.where(j < width, text[np.maximum(end - 1 - j, 0)], ord("0"))
        dot, minus = c == ord("."), c == ord("-")
        places[dot & (places < 0)] = j
        negative |= minus
        mantissa += np.where(dot | minus, 0, c.astype(np.int64) - ord("0")) * scale
        scale = np.where(dot, scale, scale * 10)
    value = mantissa / _POWERS[np.maximum(places, 0)]
    return np.where(negative, -value, value)


#: 10**k, k = 0 … `_XML_WIDTH` (exact in binary).
_POWERS = np.array([float(10 ** k) for k in range(_XML_WIDTH + 1)])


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


def _read_text(path: Path) -> str:
    try:
        return files.read_regular(path, limit=files.TABLE_LIMIT,
                                  what="a build's output file").decode("utf-8")
    except OSError as exc:
        raise InputError(f"cannot read: {exc.strerror}", source=str(path)) from None


def _rows(text: str, path: str, required: tuple[str, ...]):
    """(header, [(lineno, cells)]) of a CSV whose header holds the required columns;
    ``path`` names the file in errors."""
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


def _numbers(path: str, header, rows, columns) -> np.ndarray:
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


def _increasing(path: str, rows, t: np.ndarray) -> None:
    increasing(t, "t", source=lambda i: f"{path}:{rows[i][0]}")


def parse_joints_csv(text: str, path: str = "joints.csv") -> tuple[np.ndarray, np.ndarray]:
    """The text of a ``joints.csv`` → (times (N,) s, q (N, 6) rad); ``path`` names the
    file in errors."""
    header, rows = _rows(text, path, JOINT_COLUMNS)
    data = _numbers(path, header, rows, JOINT_COLUMNS)
    _increasing(path, rows, data[:, 0])
    return data[:, 0], data[:, 1:]


def read_joints_csv(path) -> tuple[np.ndarray, np.ndarray]:
    """``joints.csv`` → (times (N,) s, q (N, 6) rad)."""
    return parse_joints_csv(_read_text(Path(path)), str(path))


def read_trajectory_csv(path) -> tuple[np.ndarray, np.ndarray]:
    """``trajectory.csv`` → (times (N,) s, TCP positions (N, 3) m in the base frame)."""
    path = Path(path)
    header, rows = _rows(_read_text(path), str(path), TRAJECTORY_COLUMNS)
    data = _numbers(path, header, rows, TRAJECTORY_COLUMNS)
    _increasing(path, rows, data[:, 0])
    return data[:, 0], data[:, 1:]


def read_via_points_csv(path) -> ViaPoints:
    """``via_points.csv`` → `ViaPoints`."""
    path = Path(path)
    header, rows = _rows(_read_text(path), str(path), VIA_COLUMNS)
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
        report = json.loads(_read_text(path))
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


__all__ = ["JOINT_COLUMNS", "TRAJECTORY_COLUMNS", "VIA_COLUMNS", "Program", "ViaPoints",
           "parse_joints_csv", "parse_rapid", "parse_tp", "parse_xml", "read_joints_csv",
           "read_report", "read_trajectory_csv", "read_via_points_csv"]
