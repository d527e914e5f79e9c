"""Atomic file writes, so an interrupted run leaves the previous file intact.

A temporary file is written in the same folder and renamed into place.

Moved verbatim from ``report/document.py`` (issue 25), which re-exports
the public names.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from ..errors import ReportWriteError

__all__ = ["FILE_MODE", "atomic_write"]


#: Permission bits of every written report file: readable by everyone, like a file
#: written with ``open()`` under the usual umask (``mkstemp`` alone gives 0600).
FILE_MODE = 0o644


def atomic_write(path: Path, text: str, mode: int = FILE_MODE) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder + rename.

    Parameters
    ----------
    path : path-like
        Destination; its folder is created if needed.
    text : str
        UTF-8 content.
    mode : int
        Permission bits of the written file (default ``0o644``: the temporary file
        that ``tempfile.mkstemp`` creates is private to its owner, and a rename keeps
        that, so the bits are set explicitly before the rename).
    """
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as err:
        raise ReportWriteError(err.errno, f"cannot write {path}: {err}") from None
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fchmod(fh.fileno(), mode)
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException as err:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(err, OSError) and not isinstance(err, ReportWriteError):
            raise ReportWriteError(err.errno, f"cannot write {path}: {err}; the previous "
                                   "file, if any, is left as it was") from None
        raise
