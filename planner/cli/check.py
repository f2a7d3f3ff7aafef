"""``planner check SHOW.yaml``: validate a show without solving."""

from __future__ import annotations

import click

from planner.cli.options import handle_errors


@click.command("check")
@click.argument("show", type=click.Path(dir_okay=False))
@handle_errors
def command(show):
    """Check SHOW (a show file) without solving: every key, type and range, the robot,
    the libraries, primitives and letters, transitions, and that every placed via point
    is within the robot's reach. Prints one line when all is well; otherwise every
    problem, one per line (file:line: key: message), and exits with code 2."""
    from planner.show.check import check_show

    click.echo(check_show(show).summary())
