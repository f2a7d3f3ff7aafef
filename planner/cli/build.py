"""``planner build SHOW.yaml --out DIR``: compose and solve a show, write its outputs."""

from __future__ import annotations

import sys

import click

from planner.cli import handle_errors


@click.command("build")
@click.argument("show", type=click.Path(dir_okay=False))
@click.option("-o", "--out", required=True, type=click.Path(file_okay=False),
              help="The build folder (created; a non-empty one needs --force).")
@click.option("--compare", is_flag=True,
              help="Also compose with every method (assembly, approximated, optimized, "
                   "mjto) and record their jerk costs and durations in report.json.")
@click.option("--speed", type=float, default=1.0, show_default=True,
              help="Perform the show FACTOR times as fast (2: half the duration).")
@click.option("--force", is_flag=True, help="Replace a non-empty build folder.")
@handle_errors
def command(show, out, compare, speed, force):
    """Build SHOW: check it, compose its primitives into one minimum-jerk motion, and
    write trajectory.csv, via_points.csv and report.json into the folder OUT (the TCP in
    the robot's base frame). The folder is replaced all at once: a stopped build leaves
    the previous outputs or the complete new ones."""
    from planner.show import load_show
    from planner.show.build import build_show

    def progress(message):
        if sys.stderr.isatty():
            click.echo(f"planner build: {message}…", err=True)

    result = build_show(load_show(show), out, compare=compare, speed=speed, force=force,
                        progress=progress)
    click.echo(result.summary())
