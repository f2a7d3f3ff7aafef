"""The export stage: the controller program (FANUC TP ``.ls`` or ABB RAPID ``.mod``),
``trajectory.xml``, ``joints.csv`` and ``limits.txt``, per the show's ``outputs``, by
`planner.export.export_plan` (the API's export path); dates from ``SOURCE_DATE_EPOCH`` or
the show file's mtime."""

from __future__ import annotations

from planner.build.context import at, say
from planner.export import default_formats, export_plan


def export_stage(ctx) -> None:
    """The controller program, ``trajectory.xml``, ``joints.csv`` and ``limits.txt``
    (`planner.export.export_plan`, see the module docstring). Nothing past a limit."""
    show, jt, out = ctx.show, ctx.joints, ctx.show.outputs
    formats = tuple(out.formats) if out.formats is not None else \
        default_formats(jt.robot_name)
    if ctx.preview and "joints" not in formats:
        formats += ("joints",)      # the preview reads joints.csv
    notes = [ctx.limit_text_extra] if ctx.limit_text_extra else []
    notes += [f"note: {note}" for note in ctx.report.get("notes", ())]
    say(ctx, "exporting")
    export = export_plan(jt, name=show.program_name, timestamp=ctx.timestamp,
                         min_step=out.min_step, formats=formats, joints_step=out.step,
                         cnt=out.cnt, zone_radius=out.zone, limits_notes=notes,
                         keys={"formats": "outputs.formats", "name": "outputs.program"},
                         source=at(show, "outputs.formats"))
    ctx.files.update(export.files)
    if export.program_files:
        ctx.report["program"] = {"name": show.program_name,
                                 "controller": export.controller.kind,
                                 "moves": len(export.instructions),
                                 "min_step": out.min_step, "zone": export.zone,
                                 "max_deviation_deg":
                                     float(export.instructions.max_deviation)}
    ctx.stages.append("export")


export_stage.stage_name = "export"

__all__ = ["export_stage"]
