"""Files written whole or not at all: written beside the target, then renamed over it.

A crash, a full disk or Ctrl-C in the middle leaves the old file (or none) and no stray
temporary. The new file gets the permissions a plain ``open(path, "w")`` would give (or keeps
those of the file it replaces), and is on disk, its folder entry too, when the call returns.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from rigbridge.errors import FileFormatError


@contextmanager
def replacing(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) to write; renamed over ``path`` on success."""
    path = check_writable(path)
    try:
        mode = path.stat().st_mode & 0o7777
    except FileNotFoundError:
        mode = 0o666 & ~_umask()
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix or ".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        with tmp.open("rb+") as f:
            os.fchmod(f.fileno(), mode)
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    _fsync_folder(path.parent)  # the rename survives a power cut only once the folder is synced


def check_writable(path: str | Path) -> Path:
    """``path`` as a Path, if a file can be written there: its folder exists and it is not a
    folder itself; else FileFormatError. Cheap: a command checks its outputs before it starts."""
    path = Path(path)
    if not path.parent.is_dir():
        raise FileFormatError(path, None, None, f"cannot write the file: no folder {str(path.parent)!r}")
    if path.is_dir():
        raise FileFormatError(path, None, None, "cannot write the file: that is a folder")
    return path


def write_atomic(path: str | Path, data: bytes) -> None:
    with replacing(path) as tmp:
        tmp.write_bytes(data)


def _umask() -> int:
    """The process's umask, read without changing it (os.umask would, for every thread)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except OSError:
        pass
    return 0o022


def _fsync_folder(folder: Path) -> None:
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # some systems cannot open a folder: nothing more to do there
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
