"""Show files (``show.yaml``): the schema as typed dataclasses and a strict loader whose
errors name the key path, the line, the value and what is allowed.

    >>> from planner.show import load_show
    >>> show = load_show("examples/hey.yaml")     # a frozen `Show`, libraries loaded

Public API: `load_show`, `Show` and the section classes of `planner.show.schema`,
`ShowFileError`, `ShowFileErrors`; `planner.show.check.check_show` (what ``planner check``
runs), `planner.show.docs.render_reference` (the README's reference tables). Building a
show (what ``planner build`` runs) is `planner.build.build_show`, the layer above.
"""

from planner.show.loader import ShowFileError, ShowFileErrors, collect_errors, load_show
from planner.show.schema import Show

__all__ = ["Show", "ShowFileError", "ShowFileErrors", "collect_errors", "load_show"]
