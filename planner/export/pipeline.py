"""The export pipeline: gate → instruction list → formatters → one writer."""

from __future__ import annotations

from dataclasses import dataclass

from planner.export.files import format_joints_csv, format_xml
from planner.export.gate import check_exportable
from planner.export.instructions import MIN_STEP, instructions
from planner.export.rapid import format_rapid
from planner.export.tp import format_tp, validate_name
from planner.export.writer import write_outputs


@dataclass(frozen=True, eq=False)
class Export:
    """What `export_plan` produced: the instruction list, {file name: str | bytes}, and
    the paths written (empty when no folder was given)."""

    instructions: object
    files: dict
    written: tuple

    def summary(self) -> str:
        return (f"{self.instructions.summary()}\n"
                f"files: {', '.join(sorted(self.files))}")


def export_plan(joint_trajectory, folder=None, *, name: str, force: bool = False,
                timestamp=None, min_step: float = MIN_STEP, zone: str | None = None,
                method: str = "uniform", tolerance: float | None = None,
                custom_zones=None, program_options=None) -> Export:
    """Export a mapped plan: refuse it past a limit or with a NaN, decimate it, format the
    controller program (FANUC: ``NAME.ls``; ABB: ``name.mod``, possibly split), the XML of
    Fig. 7.10 (``trajectory.xml``), ``joints.csv`` and ``limits.txt``, and write them all
    atomically into ``folder`` (if given; never over existing files without ``force``).

    Args:
        joint_trajectory: a `planner.robots.mapping.JointTrajectory`.
        folder: output folder, or None to only return the files.
        name: program (FANUC, ≤ 8 uppercase characters) or module (ABB) name.
        timestamp: date of the programs when ``SOURCE_DATE_EPOCH`` is not set (e.g. the
            show file's mtime).
        min_step, zone, method, tolerance, custom_zones: see `instructions`.
        program_options: extra keyword arguments of `format_tp` / `format_rapid`.

    Raises:
        LimitError: a checked limit is exceeded (one line per violation); nothing written.
        InputError: a NaN, bad options, or existing outputs without ``force``.
    """
    jt = joint_trajectory
    check_exportable(jt)
    instr = instructions(jt.times, jt.q, robot_name=jt.robot_name, min_step=min_step,
                         zone=zone, method=method, tolerance=tolerance,
                         custom_zones=custom_zones)
    options = dict(program_options or {})
    if instr.kind == "fanuc":
        validate_name(name)
        program = format_tp(instr, name, timestamp=timestamp, **options)
        suffix = ".ls"
    else:
        program = format_rapid(instr, name, timestamp=timestamp, **options)
        suffix = ".mod"
    files = dict(program) if isinstance(program, dict) else {f"{name}{suffix}": program}
    files["trajectory.xml"] = format_xml(jt.times, jt.q)
    files["joints.csv"] = format_joints_csv(jt.times, jt.q, robot_name=jt.robot_name)
    files["limits.txt"] = jt.report.summary() + "\n" + instr.summary() + "\n"
    written = () if folder is None else tuple(write_outputs(folder, files, force=force))
    return Export(instructions=instr, files=files, written=written)
