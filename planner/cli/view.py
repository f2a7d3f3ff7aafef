"""``planner view``: preview a finished build folder in MeshCat (live or as one HTML)."""

from __future__ import annotations

import sys
import time

import click

from planner.cli import handle_errors


@click.command("view")
@click.argument("build_dir", type=click.Path(exists=True, file_okay=False))
@click.option("--port", type=click.IntRange(1024, 65535), default=None,
              help="Serve on this localhost port (default: the first free one of "
                   "7000-7099).")
@click.option("--html", "html", type=click.Path(dir_okay=False), default=None,
              help="Write a self-contained HTML preview to this file instead of serving.")
@click.option("--force", is_flag=True, help="Replace an existing --html file.")
@handle_errors
def command(build_dir, port, html, force):
    """Animate the robot of BUILD_DIR (joints.csv, report.json; trajectory.csv and
    via_points.csv drawn when present) in MeshCat.

    Without --html, serves the scene on localhost only and prints the URL; open it in a
    browser, play the motion from "Open Controls" → Animations, stop with Ctrl-C. With
    --html FILE, writes one HTML file that opens offline (append ?t=SECONDS to its URL to
    pause the animation at that time).
    """
    from planner.viz.view import load_build, view_build

    if html is not None and port is not None:
        raise click.UsageError("--port serves live; it cannot be combined with --html")
    began = time.perf_counter()
    build = load_build(build_dir)
    click.echo(f"{build_dir}: {build.robot}, {build.times.size} joint samples over "
               f"{build.times[-1] - build.times[0]:.3f} s"
               + (f"; not found: {', '.join(build.missing)}" if build.missing else ""))
    if html is not None and sys.stderr.isatty():
        click.echo("writing the preview…", err=True)
    result = view_build(build_dir, html=html, port=port, force=force)
    if html is not None:
        size = result.stat().st_size
        click.echo(f"wrote {result} ({size / 1e6:.1f} MB) in "
                   f"{time.perf_counter() - began:.1f} s")
    else:
        click.echo("stopped")
