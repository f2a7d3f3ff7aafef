"""Writing output files safely: atomic replacement, no silent overwrite, never an input.

Every file the planner writes goes through `write_text` / `write_bytes`: the content is
written to a temporary file in the destination's folder, flushed to disk, then renamed
over the destination (``os.replace``), so a reader (or a stop midway) sees either the old
file or the complete new one. `check_output` is called *before* any long computation, so
a bad output path fails at once instead of after the solve.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from planner.errors import InputError


def check_output(path, *, force: bool = False, inputs=(), name: str = "output") -> Path:
    """Checks that ``path`` may be written; returns it as a `Path`. ``name`` is what
    messages call it (a command passes its option, e.g. ``"--output"``).

    Raises:
        InputError: its folder does not exist, it is a folder, it is one of ``inputs``
            (never overwritten, even with ``force``), or it exists and ``force`` is off.
    """
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError("the output folder does not exist", name=name,
                         value=str(parent), valid="an existing folder")
    if path.is_dir():
        raise InputError("is a folder, not a file", name=name, value=str(path))
    for item in inputs:
        item = Path(item)
        if path.exists() and item.exists() and os.path.samefile(path, item):
            raise InputError("would overwrite an input file", name=name,
                             value=str(path), valid="a path other than the inputs")
    if path.exists() and not force:
        raise InputError("exists; pass --force to overwrite it", name=name,
                         value=str(path))
    return path


def stage_bytes(folder, name: str, data: bytes) -> Path:
    """Writes ``data`` to a new temporary file in ``folder`` (flushed to disk) and returns
    its path; the caller renames it into place (``os.replace``) or removes it."""
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
    try:
        # mkstemp makes the file private (0600); an output gets the mode a plain open()
        # would give it (0666 less the umask), like every other file the user writes.
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes(path, data: bytes) -> None:
    """Writes ``data`` to ``path`` atomically (temporary file, fsync, rename)."""
    path = Path(path)
    tmp = stage_bytes(path.parent, path.name, data)
    try:
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path, text: str) -> None:
    """Writes ``text`` (UTF-8, newlines as given) to ``path`` atomically."""
    write_bytes(path, text.encode("utf-8"))
