"""Rewrite one generated block of README.md, or check it (``--check``): shared by the
tools that generate parts of the README from the code (gen_show_docs, gen_tolerance_docs)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def update(replace_in: Callable[[str], str], what: str, script: str, argv: list[str]) -> int:
    """Applies ``replace_in`` to README.md (atomically), or with ``--check`` in ``argv``
    exits 1 when that would change it. ``what`` names the block in the messages."""
    text = README.read_text(encoding="utf-8")
    new = replace_in(text)
    if "--check" in argv:
        if new != text:
            print(f"README.md's {what} is out of date: run python tools/{script}")
            return 1
        print(f"README.md's {what} is up to date")
        return 0
    if new != text:
        tmp = README.with_suffix(".md.tmp")
        tmp.write_text(new, encoding="utf-8")
        tmp.replace(README)
        print(f"updated README.md's {what}")
    else:
        print(f"README.md's {what} was up to date")
    return 0
