"""Readers of what the exporters write, for round trips: TP ``.ls``, RAPID ``.mod``, the
XML of Fig. 7.10 and ``joints.csv``. They read only the subset the planner writes and
raise `InputError` on anything else."""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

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
    """(dt s, tf s, times (N,) s, joints (N, 6) degrees) of a Fig. 7.10 XML file."""
    from lxml import etree

    root = etree.fromstring(data)
    if root.tag != "trajectory" or root[0].tag != "data":
        raise InputError("not a <trajectory> with <data> first", name="xml")
    dt, tf = float(root[0].get("dt")), float(root[0].get("tf"))
    pts = root.findall("point")
    t = np.array([float(p.get("t")) for p in pts])
    q = np.array([[float(p.get(f"q{i}")) for i in range(1, 7)] for p in pts])
    return dt, tf, t, q


def parse_joints_csv(text: str):
    """(times (N,) s, q (N, 6) rad) of a ``joints.csv``."""
    lines = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    if lines[0] != "t,q1,q2,q3,q4,q5,q6":
        raise InputError("unexpected header", name="joints.csv", value=lines[0])
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]])
    return data[:, 0], data[:, 1:]
