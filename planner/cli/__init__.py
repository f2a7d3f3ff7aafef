"""The ``planner`` command line: `planner.cli.main.main` is the click group (the entry
point), one module per command, `planner.cli.options` the shared options and the error
handling (library errors become one-line messages and exit code 2 in one place)."""

from planner.cli.main import main

__all__ = ["main"]
