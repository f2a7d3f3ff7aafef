"""Building a show (what ``planner build`` runs): compose, solve, write the build folder.

`build_show(show, out)` checks what can be checked without solving (`planner.show.check`),
composes the show's items with `planner.compose` in the workspace frame W, time-scales it
by ``speed`` (§4.5: exact), maps it into the robot's base frame B
(p_B = X_BW·p_W; velocities, accelerations and jerks turn by R_BW) and writes:

- ``trajectory.csv``: ``t,x,y,z,vx,vy,vz,ax,ay,az,jx,jy,jz`` every ``outputs.step`` s
  (s, m, m/s, m/s², m/s³), the TCP in B;
- ``via_points.csv``: ``t,x,y,z,item,label,kind``: each via point in B at its time, the
  index of the composed item it belongs to (a text's letters are items of their own), its
  label, and the kind of the segment that starts there (``primitive`` or ``transition``;
  ``end`` for the last point);
- ``report.json``: method, duration, via points, jerk cost, solve time, robot, files, and
  more (see `build_show`); with ``compare`` every method's jerk cost, duration and solve
  time under ``methods``.

Later stages (joint mapping, export, preview) plug in as `Stage` functions that add files
and report entries to the `BuildContext`; without them the build stops after the Cartesian
stage and says so. The folder is written all at once: into a temporary sibling folder,
then swapped in, so that a build stopped midway leaves the previous outputs or the
complete new ones, never a mixture.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import io
import json
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from planner.errors import InputError
from planner.show.schema import Show

TRAJECTORY_COLUMNS = ("t", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "jx", "jy",
                      "jz")
VIA_COLUMNS = ("t", "x", "y", "z", "item", "label", "kind")
TRAJECTORY_UNITS = ("# TCP in the robot base frame B; t in s; x,y,z in m; vx,vy,vz in "
                    "m/s; ax,ay,az in m/s²; jx,jy,jz in m/s³")
VIA_UNITS = ("# via points in the robot base frame B; t in s; x,y,z in m; item: index of "
             "the composed item; kind: the segment that starts here")
#: Significant digits of the CSV numbers.
DIGITS = 12


@dataclass
class BuildContext:
    """What a build stage sees and adds to.

    Attributes:
        show: the `Show`.
        composition: the composed, time-scaled `planner.compose.Composition` (in W).
        X_BW: pose of W in B, 4×4, m.
        speed: the time-scale factor applied (2 = twice as fast).
        files: file name → contents (str or bytes) to write into the build folder.
        report: the report.json dictionary.
        stages: names of the stages done so far.
        progress: ``progress(message)``, or ``None``.
    """

    show: Show
    composition: object
    X_BW: np.ndarray
    speed: float
    files: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)
    stages: list = field(default_factory=list)
    progress: Callable[[str], None] | None = None

    def position_in_base(self):
        """The TCP trajectory in B (`planner.mj.Trajectory`, m, from 0 s)."""
        return transform_trajectory(self.composition.trajectory, self.X_BW)


#: A stage: takes the context, adds files and report entries, appends its name.
Stage = Callable[[BuildContext], None]
#: The stages after the Cartesian one (joints, export, preview plug in here).
DEFAULT_STAGES: tuple[Stage, ...] = ()


@dataclass(frozen=True)
class BuildResult:
    """What a build wrote.

    Attributes:
        folder: the build folder.
        files: the file names written, in order.
        report: the report.json contents.
        composition: the composed, time-scaled composition (in W).
        stages: the stages done (``"cartesian"`` first).
        seconds: wall time of the build, s.
    """

    folder: Path
    files: tuple[str, ...]
    report: dict
    composition: object
    stages: tuple[str, ...]
    seconds: float

    def summary(self) -> str:
        """A few lines: what was built, the figures, and where the build stopped."""
        r = self.report
        lines = [f"built {r['show']} → {self.folder}: {r['items']} item(s), "
                 f"{r['via_points']} via points, {r['duration']:.4g} s at speed "
                 f"{r['speed']:g} (method {r['method']}, jerk cost {r['jerk_cost']:.6g} "
                 f"m²/s⁵); wrote {', '.join(self.files)}"]
        for name, m in r.get("methods", {}).items():
            lines.append(f"  {name:>12}: jerk cost {m['jerk_cost']:.6g} m²/s⁵, "
                         f"duration {m['duration']:.4g} s")
        if r.get("stopped_after"):
            lines.append(r["stopped_after"])
        return "\n".join(lines)


def build_show(show: Show, out, *, compare: bool = False, speed: float = 1.0,
               force: bool = False, progress: Callable[[str], None] | None = None,
               stages: tuple[Stage, ...] | None = None) -> BuildResult:
    """Build ``show`` into the folder ``out``.

    Args:
        show: a loaded `Show` (`planner.show.load_show`).
        out: the build folder; created, or replaced when ``force`` (a non-empty folder is
            never overwritten without it).
        compare: also compose with every method and record ``methods`` in the report.
        speed: perform the show ``speed`` times as fast (2: twice as fast, half the
            duration; exact time scaling, §4.5).
        force: replace a non-empty ``out``.
        progress: called with a short message as each stage starts.
        stages: the stages after the Cartesian one (default `DEFAULT_STAGES`).

    Returns:
        the `BuildResult`.

    Raises:
        InputError: an unusable ``out`` or ``speed``, a show that fails the checks.
        PlannerError: the composition or a later stage failed (nothing is written).
    """
    from planner.compose import METHODS
    from planner.show.check import check_items
    from planner.show.items import compose_show, show_items
    from planner.show.loader import ShowFileErrors

    began = time.perf_counter()
    out = Path(out)
    _check_out(out, show, force)
    speed = _speed(speed)
    say = progress or (lambda message: None)
    say("checking")
    items = show_items(show)
    _, problems = check_items(show, items)
    if problems:
        raise problems[0] if len(problems) == 1 else ShowFileErrors(problems)
    say(f"composing ({show.method})")
    composition = compose_show(show, items)
    scaled = composition.scaled(speed) if speed != 1.0 else composition
    X_BW = np.array(show.workspace.X_BW)
    ctx = BuildContext(show=show, composition=scaled, X_BW=X_BW, speed=speed,
                       progress=progress)
    methods = {}
    if compare:
        for method in METHODS:
            if method == show.method:
                other = scaled
            else:
                say(f"composing ({method}, for --compare)")
                other = compose_show(show, items, method=method)
                other = other.scaled(speed) if speed != 1.0 else other
            methods[method] = {"jerk_cost": float(other.jerk_cost),
                               "duration": float(other.duration),
                               "solve_seconds": float(other.solve_seconds)}
    say("writing the Cartesian outputs")
    ctx.files["trajectory.csv"] = trajectory_csv(scaled, X_BW, show.outputs.step)
    ctx.files["via_points.csv"] = via_points_csv(scaled, X_BW)
    ctx.stages.append("cartesian")
    ctx.report.update(_report(show, scaled, items, speed, X_BW, methods))
    for stage in (DEFAULT_STAGES if stages is None else stages):
        stage(ctx)
    if ctx.stages == ["cartesian"]:
        ctx.report["stopped_after"] = ("stopped after the Cartesian stage: joint mapping, "
                                       "limit checks, export and preview are not plugged "
                                       "in yet")
    names = [*ctx.files, "report.json"]
    ctx.report["files"] = names
    ctx.report["stages"] = list(ctx.stages)
    ctx.files["report.json"] = json.dumps(ctx.report, indent=2, ensure_ascii=False) + "\n"
    say(f"writing {out}")
    write_folder(out, ctx.files, force=force)
    return BuildResult(folder=out, files=tuple(names), report=ctx.report,
                       composition=scaled, stages=tuple(ctx.stages),
                       seconds=time.perf_counter() - began)


# ------------------------------------------------------------------------------ outputs
def transform_trajectory(trajectory, X_BW):
    """``trajectory`` (3-D, in W) expressed in B: p_B = R_BW·p_W + p_BW, each derivative
    turned by R_BW (the coefficients of a piecewise polynomial transform alike)."""
    from planner.mj import Trajectory

    R = np.asarray(X_BW)[:3, :3]
    c = trajectory.coefficients @ R.T
    c[:, 0, :] += np.asarray(X_BW)[:3, 3]
    return Trajectory(trajectory.breaks, c)


def trajectory_csv(composition, X_BW, step: float) -> str:
    """trajectory.csv's text: the TCP in B sampled every ``step`` s with velocity,
    acceleration and jerk."""
    traj = transform_trajectory(composition.trajectory, X_BW)
    t, values = traj.sample(step, derivatives=3)
    data = np.column_stack([t - traj.start_time, values[0], values[1], values[2],
                            values[3]])
    buffer = io.StringIO()
    buffer.write(TRAJECTORY_UNITS + "\n")
    buffer.write(",".join(TRAJECTORY_COLUMNS) + "\n")
    np.savetxt(buffer, data, fmt=f"%.{DIGITS}g", delimiter=",")
    return buffer.getvalue()


def via_points_csv(composition, X_BW) -> str:
    """via_points.csv's text: time, position in B, item, label, segment kind."""
    import csv

    R, p = np.asarray(X_BW)[:3, :3], np.asarray(X_BW)[:3, 3]
    points = composition.via_points @ R.T + p
    kinds = list(composition.segment_kind) + ["end"]
    labels = composition.labels
    buffer = io.StringIO()
    buffer.write(VIA_UNITS + "\n")
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(VIA_COLUMNS)
    for t, x, k, kind in zip(composition.via_times, points, composition.via_item, kinds,
                             strict=True):
        label = labels[int(k)] if int(k) < len(labels) else ""
        writer.writerow([_g(t), _g(x[0]), _g(x[1]), _g(x[2]), int(k), label, str(kind)])
    return buffer.getvalue()


def _g(x) -> str:
    return f"{float(x):.{DIGITS}g}"


def _report(show, composition, items, speed, X_BW, methods) -> dict:
    from planner import __version__

    report = {
        "planner": __version__,
        "show": show.file,
        "robot": show.robot,
        "method": composition.method,
        "speed": speed,
        "duration": float(composition.duration),
        "via_points": int(len(composition.via_times)),
        "items": len(items.items),
        "jerk_cost": float(composition.jerk_cost),
        "solve_seconds": float(composition.solve_seconds),
        "step": show.outputs.step,
        "frame": "robot base B (X_BW applied)",
        "X_BW": (np.asarray(X_BW) + 0.0).tolist(),
        "transition_durations": [float(d) for d in composition.transition_durations],
        "item_spans": [
            {"item": k, "sequence": items.sequence_index[k], "label": items.items[k].label,
             "start": float(a), "end": float(b)}
            for k, (a, b) in enumerate(composition.item_spans)],
        "units": {"time": "s", "length": "m", "jerk_cost": "m²/s⁵"},
    }
    if methods:
        report["methods"] = methods
    return report


def _speed(speed) -> float:
    try:
        value = float(speed)
    except (TypeError, ValueError):
        raise InputError("not a number", name="speed", value=speed) from None
    if not np.isfinite(value) or not 0 < value <= 100:
        raise InputError("out of range", name="speed", value=value,
                         valid="> 0 and ≤ 100 (2 = twice as fast)")
    return value


# ----------------------------------------------------------------------- the folder
def _check_out(out: Path, show: Show, force: bool) -> None:
    """Refuses an ``out`` that is a file, a non-empty folder without ``force``, or a
    folder holding (or inside) the show's inputs."""
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder", name="--out", value=str(out))
    target = out.resolve()
    inputs = [Path(show.file).resolve()] if show.file else []
    inputs += [Path(p) for p in show.libraries.values()]
    if show.robot not in ("fanuc_lrmate200ic", "abb_irb120"):
        inputs.append(Path(show.robot))
    for path in inputs:
        if path == target or target in path.parents or path in target.parents:
            raise InputError("the build folder would replace or be inside an input",
                             name="--out", value=str(out), valid=f"a folder apart from "
                             f"{path}")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise InputError("the build folder is not empty; pass --force to replace it",
                         name="--out", value=str(out))


def write_folder(out, files: dict, *, force: bool = False) -> None:
    """Write ``files`` (name → str | bytes) as the folder ``out``, all or nothing.

    The files go into a temporary sibling folder first; that folder then takes ``out``'s
    place (an atomic exchange where the system has one, else two renames), and the old
    contents are deleted. A non-empty ``out`` is replaced only with ``force``.
    """
    out = Path(out)
    parent = out.parent if str(out.parent) else Path(".")
    parent.mkdir(parents=True, exist_ok=True)
    if out.is_dir() and any(out.iterdir()) and not force:
        raise InputError("the build folder is not empty; pass --force to replace it",
                         name="--out", value=str(out))
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".new", dir=parent))
    try:
        for name, content in files.items():
            if Path(name).name != name:
                raise InputError("output file names have no folders", name="files",
                                 value=name)
            data = content.encode("utf-8") if isinstance(content, str) else content
            with open(tmp / name, "wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
        os.chmod(tmp, 0o777 & ~_umask())
        if not out.exists():
            os.replace(tmp, out)
            return
        if not any(out.iterdir()):
            out.rmdir()
            os.replace(tmp, out)
            return
        if _exchange(tmp, out):
            shutil.rmtree(tmp)      # tmp now holds the old outputs
            return
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.", suffix=".old", dir=parent))
        old.rmdir()
        os.replace(out, old)
        os.replace(tmp, out)
        shutil.rmtree(old)
    except BaseException:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux renameat2 RENAME_EXCHANGE); False if unavailable."""
    try:
        libc = ctypes.CDLL(ctypes.util.find_library("c") or None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    AT_FDCWD, RENAME_EXCHANGE = -100, 2
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    result = renameat2(AT_FDCWD, os.fsencode(a), AT_FDCWD, os.fsencode(b), RENAME_EXCHANGE)
    return result == 0


__all__ = ["BuildContext", "BuildResult", "DEFAULT_STAGES", "Stage", "TRAJECTORY_COLUMNS",
           "VIA_COLUMNS", "build_show", "transform_trajectory", "trajectory_csv",
           "via_points_csv", "write_folder"]
