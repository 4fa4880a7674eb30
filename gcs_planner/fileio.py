"""Writing output files atomically: a reader never sees a half-written file; modes follow the umask."""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = ["write_text_atomic", "atomic_path"]


def _mode_for(target: Path) -> int:
    """The mode a plain ``open(target, "w")`` would leave: the old file's, else 0666 less the umask."""
    try:
        return stat.S_IMODE(target.stat().st_mode)
    except FileNotFoundError:
        mask = os.umask(0)  # the only portable way to read the umask is to set it
        os.umask(mask)
        return 0o666 & ~mask


@contextmanager
def atomic_path(path: str | Path, suffix: str = ".tmp") -> Iterator[Path]:
    """A temporary file next to ``path`` to write; renamed onto ``path`` when the block succeeds.

    mkstemp creates the file 0600; it gets the mode ``path`` would get from a plain write
    (normally 0644) before the rename. On failure the temporary file is removed.
    """
    target = Path(path)
    if target.is_dir() or str(path).endswith(("/", os.sep)):  # a folder, not a file (Path drops the slash)
        raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), str(path))
    try:
        fd, name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix, dir=target.parent)
    except OSError as exc:  # no such folder, not a folder, not writable: about the target, not the temporary
        raise type(exc)(exc.errno, exc.strerror, str(target)) from None
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, _mode_for(target))
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` through a temporary file in the same folder, then rename."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
