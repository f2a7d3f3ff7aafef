"""What the ``planner`` commands share: the options declared once (``--out``, ``--force``,
``-q``/``--quiet``, ``-v``/``--verbose``), progress messages, and the one place where
library errors (`planner.errors.PlannerError`) become one-line messages and exit codes
(`handle_errors`: 2 for bad input, 1 otherwise)."""

from __future__ import annotations

import functools

import click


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


def out_option(help: str, *, required: bool = False, short: bool = False):
    """``--out DIR`` (and ``-o`` with ``short``): a folder the command writes."""
    decls = ("-o", "--out") if short else ("--out", "out")
    return click.option(*decls, required=required, default=None,
                        type=click.Path(file_okay=False), help=help)


def force_option(help: str):
    """``--force``: replace what the command would otherwise refuse to overwrite."""
    return click.option("--force", is_flag=True, help=help)


def quiet_option(help: str = "Print nothing but errors."):
    """``-q``/``--quiet``."""
    return click.option("-q", "--quiet", is_flag=True, help=help)


def verbose_option(help: str):
    """``-v``/``--verbose``."""
    return click.option("-v", "--verbose", is_flag=True, help=help)


def progress_printer(command: str, *, quiet: bool, verbose: bool):
    """``progress(message)`` printing ``planner COMMAND: message…`` on stderr when stderr
    is a terminal (always with ``verbose``, never with ``quiet``), with the seconds since
    the previous message; or ``None``."""
    import sys
    import time

    if quiet or not (verbose or sys.stderr.isatty()):
        return None
    began = [time.perf_counter()]

    def progress(message):
        now = time.perf_counter()
        click.echo(f"planner {command}: [{now - began[0]:6.2f} s] {message}…", err=True)

    return progress


__all__ = ["CommandError", "force_option", "handle_errors", "out_option", "progress_printer",
           "quiet_option", "verbose_option"]
