"""The one writer of output folders (the export's and `planner build`'s): all files or
none, never an overwrite without ``force``.

`write_outputs` writes the new files into a temporary sibling of the output folder
(carrying over, by hard link, the folder's other files, e.g. the build's
``trajectory.csv``; or, with ``replace``, none of them: the folder becomes exactly the new
files), then swaps the two folders. On Linux the swap is one atomic
``renameat2(RENAME_EXCHANGE)``; elsewhere it is two renames and the window between them is
the only moment the folder is absent. A stop before the swap leaves the previous outputs
and at most a hidden ``.NAME.*.tmp`` folder beside them; after it, the complete new set.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import tempfile
from pathlib import Path

from planner.errors import InputError

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2


def write_outputs(folder, files: dict, *, force: bool = False,
                  replace: bool = False) -> list[Path]:
    """Write ``files`` ({file name: str | bytes}) into ``folder``, all or nothing.

    Text is written as UTF-8, exactly as given (no newline translation). The folder (and
    its parents) is created if absent. Returns the written paths, sorted.

    Args:
        folder: the output folder.
        files: file name → contents.
        force: allow overwriting existing files (with ``replace``: a non-empty folder).
        replace: the folder's other files are not kept: it becomes exactly ``files``
            (what `planner build` writes); a non-empty folder is replaced only with
            ``force``.

    Raises:
        InputError: a file name with a path separator, a value neither str nor bytes,
            ``folder`` not a directory, or a file that exists already (with ``replace``:
            any file) and ``force`` is False (nothing is written then).
    """
    folder = Path(folder)
    data = {}
    for name, value in files.items():
        if not isinstance(name, str) or not name or name in (".", "..") or "/" in name or \
                "\\" in name or name.startswith(".") or "\0" in name:
            raise InputError("must be a plain file name", name="files", value=name)
        if isinstance(value, str):
            value = value.encode("utf-8")
        if not isinstance(value, bytes | bytearray):
            raise InputError("must be str or bytes", name="files", index=name,
                             value=type(value).__name__)
        data[name] = bytes(value)
    if folder.exists() and not folder.is_dir():
        raise InputError("exists and is not a folder", name="folder", value=str(folder))
    here, target = Path.cwd().resolve(), folder.resolve()
    if target == here or target in here.parents:
        raise InputError("the output folder is swapped whole: it cannot be the current "
                         "folder or contain it", name="folder", value=str(folder),
                         valid="a folder apart from the current one, e.g. out/NAME")
    existing = folder.is_dir()
    if existing and replace and not force and any(folder.iterdir()):
        raise InputError("the build folder is not empty; pass --force to replace it",
                         name="--out", value=str(folder))
    if existing and not force:
        clash = sorted(n for n in data if (folder / n).exists())
        if clash:
            raise InputError("would overwrite existing outputs; pass force=True (--force)",
                             name="folder", value=str(folder), valid=f"absent: {clash}")
    folder.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}.", suffix=".tmp", dir=folder.parent))
    try:
        if existing:
            os.chmod(tmp, folder.stat().st_mode & 0o7777)
            for entry in sorted(folder.iterdir()):
                if entry.name not in data and not replace:
                    _carry(entry, tmp / entry.name)
        else:
            umask = os.umask(0)
            os.umask(umask)
            os.chmod(tmp, 0o777 & ~umask)
        for name in sorted(data):
            _write_file(tmp / name, data[name])
        _fsync_dir(tmp)
        if existing:
            _swap(tmp, folder)          # tmp now holds the previous outputs
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            os.rename(tmp, folder)
        _fsync_dir(folder.parent)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return sorted(folder / n for n in data)


def _write_file(path: Path, data: bytes) -> None:
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def _carry(src: Path, dst: Path) -> None:
    if src.is_dir() and not src.is_symlink():
        shutil.copytree(src, dst, symlinks=True, copy_function=_link_or_copy)
    else:
        _link_or_copy(src, dst)


def _link_or_copy(src, dst):
    try:
        if os.path.islink(src):
            os.symlink(os.readlink(src), dst)
        else:
            os.link(src, dst)
    except OSError:
        shutil.copy2(src, dst, follow_symlinks=False)
    return dst


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)


def _swap(a: Path, b: Path) -> None:
    """Exchange two folders: atomically where the OS can, else by two renames."""
    if _exchange(a, b):
        return
    backup = Path(tempfile.mkdtemp(prefix=f".{b.name}.", suffix=".old", dir=b.parent))
    os.rmdir(backup)
    os.rename(b, backup)
    os.rename(a, b)
    os.rename(backup, a)


def _exchange(a: Path, b: Path) -> bool:
    libc_name = ctypes.util.find_library("c")
    if not libc_name:
        return False
    try:
        libc = ctypes.CDLL(libc_name, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                          ctypes.c_uint]
    res = renameat2(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if res == 0:
        return True
    err = ctypes.get_errno()
    if err in (38, 22, 95):   # ENOSYS, EINVAL, EOPNOTSUPP: not supported here
        return False
    raise OSError(err, os.strerror(err), str(b))
