"""Files that survive a crash: a write leaves the old content or the new one, never a part.

The well-known pattern (a temporary file in the same folder, fsync, rename over the target,
fsync of the folder), in one place for every part that writes files the user keeps.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path


def write_file_atomically(path: Path, data: bytes) -> None:
    """Writes `path` so that a crash leaves the old file or the new one, never a part: a temporary
    file in the same folder, fsync, rename over `path`, fsync of the folder. Folders it creates
    are made durable too. A crash may leave the temporary file (`.<name>.<random>.tmp`)."""
    path = Path(path)
    make_folder(path.parent)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as out:
            out.write(data)
            out.flush()
            os.fsync(out.fileno())
        os.replace(tmp, path)   # a link at `path` is replaced itself, never written through
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)


def is_temporary(path: Path) -> bool:
    """A temporary file `write_file_atomically` left behind (its writer crashed)."""
    return path.name.startswith(".") and path.name.endswith(".tmp")


def make_folder(folder: Path) -> None:
    """Makes `folder` and its missing parents, each made durable (its parent fsynced)."""
    missing = []
    while not folder.is_dir():
        missing.append(folder)
        folder = folder.parent
    for new in reversed(missing):
        try:
            new.mkdir()
        except FileExistsError:
            pass
        _fsync_folder(new.parent)


def _fsync_folder(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)
