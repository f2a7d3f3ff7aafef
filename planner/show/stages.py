"""The build stages after the Cartesian one (what ``planner build`` runs after composing).

Each stage is a function of the `planner.show.build.BuildContext`: it reads what earlier
stages left there, adds files (name → str | bytes) and report entries, and raises a
`planner.errors.PlannerError` to stop the build before anything is written.

- `joint_stage`: the TCP trajectory in B and the show's tool orientation in B are mapped
  to joints (`planner.robots.map_trajectory`, every `MAP_DT` s or finer) with the show's
  tool as the robot's TCP, IK mode and start branch; positions, speeds, accelerations and
  torques are checked (`LimitReport`; acceleration and torque limits from the show's
  ``limits``). A violation stops the build (`LimitError`, one line per violation) and its
  limit report goes to the sibling folder ``<out>.refused/``; with ``fit_limits`` the show
  is slowed down by exact time scaling (§4.5, `planner.export.fit_limits`) until it fits.
- `collision_stage`: the cell (robot, pen, sheet, boxes) is built
  (`planner.viz.scene.build_scene`) and checked along the joint path decimated to
  `COLLISION_DT` (`planner.robots.collision.check_collisions`), the show's
  ``cell.contact_allowed`` pairs excepted; a collision stops the build.
- `export_stage`: the controller program (FANUC TP ``.ls`` or ABB RAPID ``.mod``),
  ``trajectory.xml``, ``joints.csv`` and ``limits.txt`` (`planner.export`), per the show's
  ``outputs``; dates from ``SOURCE_DATE_EPOCH`` or the show file's mtime.
- `plots_stage`: ``tcp.png``, ``joints.png`` (and ``compare.png`` with ``--compare``).
- `preview_stage`: ``preview.html`` (MeshCat, one self-contained file).

The tool's mass enters the torques as a point mass halfway between the flange and the
TCP (a uniform pen; `payload_of`); the show file gives no centre of mass.
"""

from __future__ import annotations

import math
import os
import tempfile
from pathlib import Path

import numpy as np

from planner.errors import InputError, LimitError, SingularityError, UnreachableError
from planner.export.files import subsample

#: Largest sampling step of the joint mapping and the limit checks, s (1 kHz).
MAP_DT = 1e-3
#: Sampling step of the collision check, s (100 Hz; the joint path is decimated to it).
COLLISION_DT = 0.01
#: Radius of the pen drawn and checked for collisions when the tool has a length, m.
PEN_RADIUS = 0.006
#: The collision check's pen tapers over its last `PEN_TIP` m to a ball of
#: `PEN_TIP_RADIUS` m at the TCP (`planner.viz.scene.Pen`'s ``tip_length``): a flat-ended
#: cylinder tilted by θ would dip radius·sin θ below its tip, through the sheet into
#: what lies beneath. Ending the cylinder one radius short keeps it above the tip's
#: plane for tilts up to 45°; the ball touches the sheet (declare [tool, sheet]).
PEN_TIP = PEN_RADIUS
PEN_TIP_RADIUS = 0.0005


# ------------------------------------------------------------------------------ helpers
def load_robot(show):
    """The show's robot with its TCP set to the show's tool (X_FT)."""
    from planner import robots

    return robots.load(show.robot).with_tcp(show.tool.X_FT)


def _at(show, key: str) -> str:
    """``file:line`` of ``key`` in the show file (or of its nearest enclosing key), for
    the messages of stages that run after the loader."""
    line = show.line(key)
    return show.file if line is None else f"{show.file}:{line}"


def map_step(step: float) -> float:
    """The mapping step: ``step`` divided into whole parts no longer than `MAP_DT`, so that
    the samples of ``joints.csv`` (every ``step``) are mapped samples."""
    return step / math.ceil(step / MAP_DT - 1e-9)


def orientation_of(show, X_BW, speed: float, duration: float):
    """The tool orientation R_BT for `planner.robots.map_trajectory`: one rotation
    (``orientation.mode: fixed``), or minimum-jerk key orientations at the key times
    divided by ``speed`` (the show played ``speed`` times as fast), held before the first
    key and after the last one over ``[0, duration]`` s.

    Raises:
        InputError: a key after the end of the show (names the key path).
    """
    from planner.robots.orientation import KeyOrientations
    from planner.show.schema import _rotation_rpy

    R_BW = np.asarray(X_BW)[:3, :3]
    o = show.orientation
    if o.mode == "fixed":
        return R_BW @ o.R_WT
    times = [k.time / speed for k in o.keys]
    for i, t in enumerate(times):
        if t > duration * (1 + 1e-12):
            key = f"orientation.keys[{i}].time"
            raise InputError("key orientation after the end of the show", name=key,
                             value=o.keys[i].time,
                             valid=f"≤ {duration * speed:.6g} s (the show's duration "
                             "before --speed)", source=_at(show, key))
    R = [R_BW @ _rotation_rpy(k.rpy) for k in o.keys]
    if times[0] > 0:
        times, R = [0.0, *times], [R[0], *R]
    if times[-1] < duration:
        times, R = [*times, duration], [*R, R[-1]]
    if len(times) == 1:
        return R[0]
    return KeyOrientations(np.array(times), np.array(R))


def _ik_options(show) -> dict:
    """``map_trajectory`` keywords for the show's ``ik`` section. Mode ``mixed`` is
    `planner.robots.mixed_ik` with its default switch (RMR where the analytic solution's
    condition number exceeds ω_max/2); mode ``rmr`` the same with the seed's ω_ps rule at
    a threshold every configuration exceeds: RMR (§5.2) on every sample, started from the
    analytic branch."""
    mode = show.ik.mode
    options = {"ik": "analytic" if mode == "analytic" else "mixed",
               "branch": show.ik.branch}
    if mode == "rmr":
        options["switch"] = "omega_ps"
        options["omega_ps_max"] = 1e-9
    return options


def limits_of(show, robot):
    """`planner.robots.Limits` of the robot plus the show's ``limits`` (deg/s² → rad/s²)."""
    import dataclasses

    from planner.robots import Limits

    acc = show.limits.acceleration
    limits = Limits.of(robot, acceleration=None if acc is None else np.radians(acc),
                       torque=show.limits.torque)
    hint = {"acceleration": "give limits.acceleration in the show file (deg/s², per "
                            "joint) to check them",
            "torque": "give limits.torque in the show file (N·m, per joint) to check them"}
    missing = {kind: why.split("; pass ")[0] + "; " + hint[kind] if kind in hint else why
               for kind, why in limits.missing.items()}
    sources = {kind: "show file" if src == "user" else src
               for kind, src in limits.sources.items()}
    return dataclasses.replace(limits, missing=missing, sources=sources)


def payload_of(show):
    """``(mass kg, p_FP m)`` for `map_trajectory`: the tool's mass at the middle of the
    flange–TCP segment (the show file gives no centre of mass), or ``None``."""
    if show.tool.mass <= 0:
        return None
    return float(show.tool.mass), np.asarray(show.tool.xyz, dtype=float) / 2


def notes_of(show) -> list[str]:
    """What the build assumed, as sentences for the report."""
    notes = []
    if show.tool.mass > 0:
        notes.append(f"the tool's {show.tool.mass:g} kg are in the torques as a point mass "
                     "halfway between the flange and the TCP")
    return notes


def _say(ctx, message: str) -> None:
    if ctx.progress is not None:
        ctx.progress(message)


# --------------------------------------------------------------------------- joints
def joint_stage(ctx) -> None:
    """Map the TCP trajectory to joints and check the limits (see the module docstring).

    Sets ``ctx.robot``, ``ctx.joints`` (the `JointTrajectory`), ``ctx.limits``; with
    ``ctx.fit_limits`` possibly ``ctx.composition`` and ``ctx.speed`` (slowed down).

    Raises:
        LimitError: a limit is exceeded (without ``fit_limits``), or cannot be fixed by
            slowing down; the limit report is written to ``<out>.refused/limits.txt``.
        UnreachableError, SingularityError: with the time and the pose.
    """
    from planner.export import fit_limits, violation_lines
    from planner.robots import map_trajectory

    show = ctx.show
    robot = load_robot(show)
    limits = limits_of(show, robot)
    dt = map_step(show.outputs.step)
    options = _ik_options(show)
    base = ctx.composition

    def remap(s: float):
        comp = base if s == 1.0 else base.scaled(1.0 / s)
        position = ctx.transform(comp.trajectory)
        orientation = orientation_of(show, ctx.X_BW, ctx.speed / s, comp.duration)
        return map_trajectory(robot, position, orientation, dt=dt, limits=limits,
                              payload=payload_of(show), **options)

    _say(ctx, f"mapping to joints (IK {show.ik.mode}, every {dt * 1e3:g} ms)")
    try:
        jt = remap(1.0)
    except (UnreachableError, SingularityError) as exc:
        raise _with_pose(exc, ctx.X_BW) from exc
    ctx.robot, ctx.limits = robot, limits
    if not jt.report.ok:
        if not ctx.fit_limits:
            _refuse(ctx, jt, "")
            lines = violation_lines(jt.report)
            first = jt.report.first()
            raise LimitError(
                f"{len(lines)} limit violation(s), nothing written (limit report in "
                f"{ctx.refused_folder}; --fit-limits slows the show down until it fits):\n  "
                + "\n  ".join(lines), time=first.t_start, joint=first.joint)
        _say(ctx, "slowing down to fit the limits (--fit-limits)")
        trials = []

        def remap_and_say(s: float):
            trials.append(s)
            _say(ctx, f"  trial {len(trials)}: durations × {s:.5g}")
            return remap(s)

        try:
            fit = fit_limits(remap_and_say)
        except LimitError as exc:
            _refuse(ctx, jt, str(exc))
            raise
        jt = fit.joint_trajectory
        ctx.composition = base.scaled(1.0 / fit.factor)
        ctx.speed = ctx.speed / fit.factor
        ctx.report["slow_down"] = {"factor": fit.factor, "percent": 100 * (fit.factor - 1),
                                   "mappings": len(fit.evaluations),
                                   "violations_before": len(fit.before.violations),
                                   "summary": fit.summary()}
        ctx.limit_text_extra = fit.summary() + "\n" + fit.before.summary()
    ctx.joints = jt
    ctx.timings["mapping"] = dict(jt.timings)
    ctx.report["joints"] = {
        "ik": show.ik.mode, "start_branch": jt.start_branch, "dt": dt,
        "samples": int(jt.times.size),
        "max_condition": float(jt.condition.max()),
        "max_tcp_error": float(jt.position_error.max()),
        "rmr_fraction": float(np.mean(jt.rmr_active)),
    }
    ctx.report["limits"] = {
        "ok": jt.report.ok,
        "checked": dict(jt.report.checked),
        "unchecked": dict(jt.report.unchecked),
        "peak_ratio": {k: float(np.max(v)) for k, v in jt.report.peak_ratio.items()},
        "position_margin_deg": float(np.degrees(position_margin(jt, limits))),
    }
    notes = notes_of(show)
    if notes:
        ctx.report["notes"] = notes
    ctx.stages.append("joints")


def _with_pose(exc, X_BW):
    """The same error, its message ending with the TCP pose (in B and in W): one line."""
    from pydrake.math import RollPitchYaw, RotationMatrix

    message = str(exc)
    if exc.time is not None:
        message = message.split(": ", 1)[1] if message.startswith("t=") else message
    X = exc.pose
    if X is not None:
        X = np.asarray(X)
        p_B = X[:3, 3]
        p_W = (p_B - X_BW[:3, 3]) @ X_BW[:3, :3]
        rpy = 0.0 + np.degrees(RollPitchYaw(RotationMatrix(X_BW[:3, :3].T @ X[:3, :3]))
                         .vector())
        message = (f"{message.rstrip('.')}; TCP at p_B = ({p_B[0]:.4f}, {p_B[1]:.4f}, "
                   f"{p_B[2]:.4f}) m, p_W = ({p_W[0]:.4f}, {p_W[1]:.4f}, {p_W[2]:.4f}) m, "
                   f"rpy in W ({rpy[0]:.1f}, {rpy[1]:.1f}, {rpy[2]:.1f})°")
    return type(exc)(" ".join(message.split()), time=exc.time, pose=exc.pose)


def position_margin(jt, limits) -> float:
    """The smallest distance of any joint (and coupled combination) from its position
    limits along the path, rad (negative: beyond)."""
    if limits.lower is None:
        return math.inf
    q = jt.q
    margin = float(np.min(np.minimum(q - limits.lower, limits.upper - q)))
    for c in limits.coupled:
        v = c.value(q)
        margin = min(margin, float(np.min(np.minimum(v - c.lower, c.upper - v))))
    return margin


def _refuse(ctx, jt, message: str) -> None:
    """Write the limit report (and the joint plot) of a refused build into
    ``<out>.refused/`` (replaced each time: a diagnostic, not an output)."""
    from planner.export import write_outputs

    text = jt.report.summary() + "\n" + (message + "\n" if message else "")
    files = {"limits.txt": text}
    if ctx.plots:
        files["joints.png"] = _plot_bytes(
            "joints.png", lambda path: _joints_plot(path, jt, ctx.limits))
    write_outputs(ctx.refused_folder, files, force=True, replace=True)


# ------------------------------------------------------------------------ collisions
def scene_parts(show, X_BW, *, collision: bool = False):
    """The cell in B for `planner.viz.scene.build_scene`: (pen or None, sheet or None,
    boxes), and the report entries ``tool``, ``sheet``, ``boxes`` `planner view` reads.
    The pen is a cylinder of the TCP's length when the TCP lies on the flange's z axis
    (none otherwise); with ``collision`` its collision geometry has a tip (`PEN_TIP`)."""
    from planner.show.schema import _pose
    from planner.viz.scene import CellBox, Pen, Sheet

    X_BW = np.asarray(X_BW)
    xyz = np.asarray(show.tool.xyz, dtype=float)
    pen = None
    if xyz[2] > 0 and np.allclose(xyz[:2], 0.0, atol=1e-12):
        length = float(xyz[2])
        tip = PEN_TIP if collision and length > 2 * PEN_TIP else 0.0
        pen = Pen(length=length, radius=PEN_RADIUS, tip_length=tip,
                  tip_radius=PEN_TIP_RADIUS)
    sheet = None
    if show.workspace.sheet is not None:
        s = show.workspace.sheet
        X_WS = np.eye(4)
        X_WS[:3, 3] = [s.width / 2, s.height / 2, 0.0]
        sheet = Sheet(X_WS=X_BW @ X_WS, size=(s.width, s.height), thickness=s.thickness)
    boxes = tuple(CellBox(name=b.name, size=b.size,
                          X_WC=X_BW @ _pose(b.translation, b.rotation))
                  for b in show.cell.boxes)
    entries = {
        "tool": None if pen is None else {"length": pen.length, "radius": pen.radius},
        "sheet": None if sheet is None else {"X_WS": sheet.X_WS.tolist(),
                                             "size": list(sheet.size),
                                             "thickness": sheet.thickness},
        "boxes": [{"name": b.name, "size": list(b.size), "X_WC": b.X_WC.tolist()}
                  for b in boxes],
    }
    return pen, sheet, boxes, entries


def allowed_pairs(show, scene) -> list[tuple[str, str]]:
    """The scene's body pairs of ``cell.contact_allowed``: ``tool`` is the pen, ``robot``
    every link, ``sheet`` the sheet, a box's name that box; pairs naming a body the scene
    lacks (no pen, no sheet) or two fixed bodies (never checked) are dropped."""
    from planner.viz.scene import SHEET_BODY

    def bodies(name):
        if name == "tool":
            return [scene.tool_body] if scene.tool_body else []
        if name == "robot":
            return list(scene.robot_bodies)
        if name == "sheet":
            return [SHEET_BODY] if SHEET_BODY in scene.cell_bodies else []
        return [name] if name in scene.cell_bodies else []

    fixed = set(scene.cell_bodies)
    out = []
    for a, b in show.cell.contact_allowed:
        for x in bodies(a):
            for y in bodies(b):
                if x != y and not (x in fixed and y in fixed):
                    out.append((x, y))
    return out


def collision_stage(ctx) -> None:
    """Check the joint path for collisions every `COLLISION_DT` s (see the module
    docstring); record the smallest clearance, its time and pair.

    Raises:
        CollisionError: the time and pair of the first collision.
    """
    from planner.robots.collision import check_collisions
    from planner.viz.scene import build_scene

    jt = ctx.joints
    pen, sheet, boxes, _ = scene_parts(ctx.show, ctx.X_BW, collision=True)
    ctx.report.update(scene_parts(ctx.show, ctx.X_BW)[3])
    scene = build_scene(ctx.show.robot, tool=pen, sheet=sheet, boxes=boxes)
    idx = subsample(jt.times, COLLISION_DT)
    _say(ctx, f"checking collisions ({idx.size} poses, every {COLLISION_DT * 1e3:g} ms)")
    allowed = allowed_pairs(ctx.show, scene)
    report = _check_in_parts(ctx, scene, jt.times[idx], jt.q[idx], allowed,
                             check_collisions)
    ctx.collisions = report
    near = report.nearest_approach()
    ctx.report["collisions"] = {
        "step": COLLISION_DT, "poses": int(idx.size), "pairs": len(report.pairs),
        "allowed": [list(p) for p in report.allowed],
        "min_clearance": near.distance if math.isfinite(near.distance) else None,
        "min_clearance_time": near.time,
        "min_clearance_pair": list(near.pair) if near.pair else None,
    }
    report.raise_if_colliding()
    ctx.stages.append("collisions")


#: Above this many poses the collision check runs in quarters, saying how far it got.
_COLLISION_PART = 2000


def _check_in_parts(ctx, scene, times, q, allowed, check):
    """`check_collisions` over the poses, in quarters (with a progress message after
    each) when there are many; the parts' reports joined (the same pairs in each)."""
    import dataclasses

    n = times.size
    if n <= _COLLISION_PART or ctx.progress is None:
        return check(scene, times, q, allowed=allowed)
    edges = np.linspace(0, n, 5).astype(int)
    parts = []
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        parts.append(check(scene, times[a:b], q[a:b], allowed=allowed))
        _say(ctx, f"  collisions: {25 * (k + 1)} % ({b} of {n} poses)")
    join = {name: np.concatenate([getattr(r, name) for r in parts])
            for name in ("times", "self_clearance", "self_nearest", "cell_clearance",
                         "cell_nearest")}
    return dataclasses.replace(parts[0], **join)


# ---------------------------------------------------------------------------- export
def export_stage(ctx) -> None:
    """The controller program, ``trajectory.xml``, ``joints.csv`` and ``limits.txt``
    (`planner.export.export_plan`, see the module docstring). Nothing past a limit."""
    from planner.export import default_formats, export_plan

    show, jt, out = ctx.show, ctx.joints, ctx.show.outputs
    formats = tuple(out.formats) if out.formats is not None else \
        default_formats(jt.robot_name)
    if ctx.preview and "joints" not in formats:
        formats += ("joints",)      # the preview reads joints.csv
    notes = [ctx.limit_text_extra] if getattr(ctx, "limit_text_extra", None) else []
    notes += [f"note: {note}" for note in ctx.report.get("notes", ())]
    _say(ctx, "exporting")
    export = export_plan(jt, name=show.program_name, timestamp=ctx.timestamp,
                         min_step=out.min_step, formats=formats, joints_step=out.step,
                         cnt=out.cnt, zone_radius=out.zone, limits_notes=notes,
                         keys={"formats": "outputs.formats", "name": "outputs.program"},
                         source=_at(show, "outputs.formats"))
    ctx.files.update(export.files)
    if export.program_files:
        ctx.report["program"] = {"name": show.program_name,
                                 "controller": export.controller.kind,
                                 "moves": len(export.instructions),
                                 "min_step": out.min_step, "zone": export.zone,
                                 "max_deviation_deg":
                                     float(export.instructions.max_deviation)}
    ctx.stages.append("export")


# ----------------------------------------------------------------- plots and preview
def _plot_bytes(name: str, draw) -> bytes:
    with tempfile.TemporaryDirectory(prefix="planner-plot-") as folder:
        path = Path(folder) / name
        draw(path)
        return path.read_bytes()


def _joints_plot(path, jt, limits, step: float = COLLISION_DT):
    """joints.png: the joint samples every ``step`` s (the violations' peaks are marked
    from the full-rate limit report)."""
    from planner.viz.plots import plot_joints

    i = subsample(jt.times, step)
    return plot_joints(path, jt.times[i], jt.q[i], jt.qd[i], jt.tau[i], limits,
                       violations=jt.report.violations)


def plots_stage(ctx) -> None:
    """``tcp.png`` (TCP position, speed, acceleration, jerk, via times), ``joints.png``
    (joints, speeds, torques against their limits), and with ``--compare``
    ``compare.png`` (every method's path and speed)."""
    from planner.viz.plots import plot_compare, plot_tcp

    _say(ctx, "plotting")
    comp = ctx.composition
    traj = ctx.transform(comp.trajectory)
    t, values = traj.sample(ctx.show.outputs.step, derivatives=3)
    ctx.files["tcp.png"] = _plot_bytes("tcp.png", lambda p: plot_tcp(
        p, t - t[0], values[0], values[1], values[2], values[3],
        via_times=comp.via_times))
    ctx.files["joints.png"] = _plot_bytes("joints.png", lambda p: _joints_plot(
        p, ctx.joints, ctx.limits))
    if ctx.compared:
        results = {}
        # The paths in the workspace frame W (a text reads left to right, as on the
        # sheet); speeds are the same in any frame.
        for method, other in ctx.compared.items():
            tm, vm = other.trajectory.sample(ctx.show.outputs.step, derivatives=1)
            results[method] = (tm - tm[0], vm[0], np.linalg.norm(vm[1], axis=1),
                               float(other.jerk_cost))
        ctx.files["compare.png"] = _plot_bytes(
            "compare.png", lambda p: plot_compare(p, results, frame="W"))
    ctx.stages.append("plots")


def preview_stage(ctx) -> None:
    """``preview.html``: the robot, pen, sheet and boxes, the TCP path and the via points
    (coloured by the kind of segment that starts there), animated."""
    from planner.viz.meshcat import preview_html

    _say(ctx, "writing the MeshCat preview")
    jt, comp = ctx.joints, ctx.composition
    pen, sheet, boxes, entries = scene_parts(ctx.show, ctx.X_BW)
    ctx.report.update(entries)
    idx = subsample(jt.times, ctx.show.outputs.step)
    R, p = ctx.X_BW[:3, :3], ctx.X_BW[:3, 3]
    path = ctx.transform(comp.trajectory).sample(ctx.show.outputs.step)[1][0]
    kinds = [*map(str, comp.segment_kind)]
    kinds.append(kinds[-1] if kinds else "primitive")   # the last closes its segment
    ctx.files["preview.html"] = preview_html(
        ctx.show.robot, jt.times[idx], jt.q[idx], path_points=path,
        via_points=comp.via_points @ R.T + p, via_labels=kinds, sheet=sheet, boxes=boxes,
        tool=pen)
    ctx.stages.append("preview")


def show_timestamp(show) -> float | None:
    """The date programs carry when ``SOURCE_DATE_EPOCH`` is not set: the show file's
    modification time (s since the epoch), or ``None``."""
    if show.file and os.path.isfile(show.file):
        return os.stat(show.file).st_mtime
    return None


for _stage, _name in ((joint_stage, "joints"), (collision_stage, "collisions"),
                      (export_stage, "export"), (plots_stage, "plots"),
                      (preview_stage, "preview")):
    _stage.stage_name = _name

__all__ = ["COLLISION_DT", "MAP_DT", "allowed_pairs", "collision_stage", "export_stage",
           "joint_stage", "limits_of", "load_robot", "map_step", "orientation_of",
           "plots_stage", "preview_stage", "scene_parts", "show_timestamp", "subsample"]
