"""The ``planner`` command line: a click group with one module per command.

Heavy imports (numpy, scipy, pydrake) happen inside the commands, so ``planner --help``
and ``planner --version`` return at once. Library errors (`planner.errors.PlannerError`)
become one-line messages and exit code 2 here, in one place.
"""

from __future__ import annotations

import functools

import click

from planner import __version__


class CommandError(click.ClickException):
    """A planner error shown to the user: exit code 2 for bad input, 1 otherwise."""

    def __init__(self, message: str, exit_code: int):
        super().__init__(message)
        self.exit_code = exit_code


def handle_errors(func):
    """Turns `PlannerError` into a one-line message: exit 2 for `InputError`, else 1."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        from planner.errors import InputError, PlannerError

        try:
            return func(*args, **kwargs)
        except InputError as exc:
            raise CommandError(str(exc), 2) from exc
        except PlannerError as exc:
            raise CommandError(str(exc), 1) from exc

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="planner")
def main():
    """Plan natural (minimum-jerk) motion for industrial arms offline."""


def _register() -> None:
    from planner.cli import build, check, letters, mocap, trajectory, view

    main.add_command(trajectory.command)
    main.add_command(mocap.command)
    main.add_command(letters.group)
    main.add_command(check.command)
    main.add_command(build.command)
    main.add_command(view.command)


_register()
