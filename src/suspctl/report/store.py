"""The report folder on disk: how studies are named, written whole and read back.

It validates study ids, writes a study's files whole, removes leftovers of killed runs,
and reads ``results.json`` back without trusting it.

A study id is a plain folder name matching :data:`STUDY_ID_PATTERN`: ASCII letters,
digits, ``_``, ``.`` and ``-``, not starting with ``.`` or ``-``, at most 64
characters, and never containing ``..``.  No ``/``, no ``:``, no absolute path, no
empty id -- so ``<out>/<id>`` is always a folder directly inside ``<out>`` and a
link ``<id>/index.html`` is always a relative path.

A study's files (``index.html`` and ``results.json``) are written into a fresh hidden
folder inside ``<out>`` (``.<id>.<pid>.<random>.tmp``) and swapped in for
``<out>/<id>`` by one ``renameat2(RENAME_EXCHANGE)`` (two renames where the system has
none), so a reader sees the old folder or the new one, never one new file beside an
old one.  Hidden folders left by a killed run (their process gone) are removed by the
next write.
"""

from __future__ import annotations

import ctypes
import errno
import json
import os
import re
import shutil
import tempfile
import warnings
from pathlib import Path

from ..errors import InvalidStudyIdError, ReportWriteError, ResultsFileError, SkippedFileWarning

__all__ = ["STUDY_ID_PATTERN", "check_study_id", "study_folder", "write_study",
           "clean_leftovers", "read_results", "check_out_dir", "RESULTS_KEYS",
           "MAX_RESULTS_BYTES", "read_results_or_warn"]

#: The characters of a study id (a full match, and no ``..`` anywhere).
STUDY_ID_PATTERN = r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,63}"

#: Keys every ``results.json`` has (``suspctl show`` and the index read them).
RESULTS_KEYS = ("study", "title", "figures", "specs")

#: Largest ``results.json`` read back [bytes] (a real one is tens of kB).
MAX_RESULTS_BYTES = 64 * 2 ** 20

_LEFTOVER = re.compile(r"^\.(?P<id>.+)\.(?P<pid>\d+)\.[^.]+\.(?:tmp|old)$")
_DIR_MODE = 0o755


def check_study_id(study) -> str:
    """``study`` if it is a valid study id, else :class:`InvalidStudyIdError`.

    Parameters
    ----------
    study : str
        The id (a design script's ``STUDY``).

    Returns
    -------
    str
        The id, unchanged.

    Raises
    ------
    suspctl.errors.InvalidStudyIdError
        For anything but a plain folder name (see :data:`STUDY_ID_PATTERN`).

    Examples
    --------
    >>> check_study_id("002")
    '002'
    >>> check_study_id("../up")
    Traceback (most recent call last):
    ...
    suspctl.errors.InvalidStudyIdError: study id '../up' is not a plain folder name: ...
    """
    if not isinstance(study, str) or not re.fullmatch(STUDY_ID_PATTERN, study) \
            or ".." in study:
        raise InvalidStudyIdError(
            f"study id {study!r} is not a plain folder name: use 1-64 ASCII letters, digits, "
            "'_', '.' or '-', starting with a letter, digit or '_', without '..' "
            "(e.g. STUDY = \"my_study\")")
    return study


def study_folder(out_dir, study: str) -> Path:
    """``<out_dir>/<study>``, checked to lie directly inside ``out_dir``.

    Parameters
    ----------
    out_dir : str or Path
        The report folder.
    study : str
        The study id (checked with :func:`check_study_id`).
    """
    out = Path(out_dir).resolve()
    folder = (out / check_study_id(study)).resolve()
    if folder.parent != out:  # a symlink named like a study pointing elsewhere
        raise InvalidStudyIdError(f"{out / study} resolves to {folder}, outside {out}: "
                                  "remove that link")
    return folder


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_leftovers(out_dir) -> list[Path]:
    """Remove the hidden temporary folders and files of killed runs in ``out_dir``.

    Only names this module makes (``.<id>.<pid>.<x>.tmp``/``.old`` whose process is
    gone) and the ``.<name>.<x>.tmp`` files of :func:`suspctl.report.atomic_write`
    older than an hour are removed.

    Parameters
    ----------
    out_dir : str or Path
        The report folder.

    Returns
    -------
    list of Path
        What was removed.
    """
    import time

    out = Path(out_dir)
    removed = []
    if not out.is_dir():
        return removed
    for entry in out.iterdir():
        match = _LEFTOVER.match(entry.name)
        if match and entry.is_dir() and not entry.is_symlink():
            if not _alive(int(match["pid"])):
                shutil.rmtree(entry, ignore_errors=True)
                removed.append(entry)
        elif entry.name.startswith(".") and entry.name.endswith(".tmp") and entry.is_file():
            try:
                if time.time() - entry.stat().st_mtime > 3600:
                    entry.unlink()
                    removed.append(entry)
            except OSError:
                pass
    return removed


def _exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (Linux ``renameat2``); False where unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    res = renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange)
    if res == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP):
        return False
    raise OSError(err, os.strerror(err), str(b))


def _io_error(target: Path, err: OSError) -> ReportWriteError:
    why = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is exceeded",
           errno.EACCES: "no permission", errno.EROFS: "the file system is read-only",
           errno.EPERM: "no permission"}.get(err.errno, err.strerror or str(err))
    return ReportWriteError(
        err.errno, f"cannot write {target}: {why} ({type(err).__name__}: {err}); the previous "
        "report there, if any, is left as it was -- free space or choose another --out")


def write_study(out_dir, study: str, files: dict) -> Path:
    """Write ``files`` (``{name: text}``) as the folder ``<out_dir>/<study>``, whole.

    Parameters
    ----------
    out_dir : str or Path
        The report folder (created if needed).
    study : str
        The study id (:func:`check_study_id`).
    files : dict of str to str
        File name -> UTF-8 text (plain names, no folders).

    Returns
    -------
    Path
        The study's folder.

    Raises
    ------
    suspctl.errors.ReportWriteError
        When anything cannot be written (full disk, permissions); the previous folder
        is left as it was and the temporary one removed.
    """
    out = Path(out_dir)
    folder = study_folder(out, study)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise _io_error(out, err) from None
    clean_leftovers(out)
    tmp = Path(tempfile.mkdtemp(prefix=f".{study}.{os.getpid()}.", suffix=".tmp", dir=out))
    try:
        os.chmod(tmp, _DIR_MODE)
        for name, text in files.items():
            if "/" in name or name.startswith("."):
                raise ValueError(f"file name {name!r}: give a plain name")
            with open(tmp / name, "w", encoding="utf-8") as fh:
                fh.write(text)
                fh.flush()
                os.fchmod(fh.fileno(), 0o644)
                os.fsync(fh.fileno())
        if folder.is_dir() and not folder.is_symlink():
            if not _exchange(tmp, folder):
                old = tmp.with_name(tmp.name[:-4] + ".old")
                os.rename(folder, old)
                os.rename(tmp, folder)
                tmp = old
        else:
            if folder.exists() or folder.is_symlink():
                folder.unlink()
            os.rename(tmp, folder)
            tmp = None
    except OSError as err:
        raise _io_error(folder, err) from None
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return out / study  # as the caller named it (the checks used the resolved path)


def read_results(path) -> dict:
    """A ``results.json`` read back and checked (a dict with :data:`RESULTS_KEYS`).

    Parameters
    ----------
    path : str or Path
        The file.

    Raises
    ------
    suspctl.errors.ResultsFileError
        Naming the file: unreadable, larger than :data:`MAX_RESULTS_BYTES`, not UTF-8
        JSON, or missing a key / of the wrong shape.
    """
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_RESULTS_BYTES + 1)
    except OSError as err:
        raise ResultsFileError(f"{path}: cannot be read ({err})") from None
    if len(raw) > MAX_RESULTS_BYTES:
        raise ResultsFileError(f"{path}: larger than {MAX_RESULTS_BYTES} bytes; not a "
                               "results.json -- run suspctl report again")
    try:
        data = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, ValueError, RecursionError) as err:
        raise ResultsFileError(f"{path}: not valid JSON ({err}); the file is truncated or "
                               "corrupt -- run suspctl report again") from None
    if not isinstance(data, dict):
        raise ResultsFileError(f"{path}: not a results.json (a JSON object expected)")
    missing = [k for k in RESULTS_KEYS if k not in data]
    if missing:
        raise ResultsFileError(f"{path}: not a results.json: missing "
                               f"{', '.join(map(repr, missing))} -- run suspctl report again")
    if not isinstance(data["figures"], list) or not isinstance(data["specs"], list) or not all(
            isinstance(x, dict) for x in data["figures"] + data["specs"]):
        raise ResultsFileError(f"{path}: 'figures' and 'specs' must be lists of objects")
    return data


def read_results_or_warn(path) -> dict | None:
    """:func:`read_results`, or None after a :class:`SkippedFileWarning` naming the file.

    Parameters
    ----------
    path : str or Path
        The file.
    """
    try:
        return read_results(path)
    except ResultsFileError as err:
        warnings.warn(f"{err}; skipped", SkippedFileWarning, stacklevel=2)
        return None


def check_out_dir(out_dir) -> Path:
    """Make sure ``out_dir`` is (or can be made) a writable folder, before any work.

    Parameters
    ----------
    out_dir : str or Path
        The report folder; created (with its parents) if missing.

    Raises
    ------
    suspctl.errors.ReportWriteError
        If it is a file, lies below a file, or cannot be written; the message names it.
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise ReportWriteError(errno.EEXIST, f"--out {str(out)!r} is a file, not a folder: "
                               "give a folder (it is created if missing)") from None
    except NotADirectoryError:
        raise ReportWriteError(errno.ENOTDIR, f"--out {str(out)!r} lies below a file: give a "
                               "folder path (it is created if missing)") from None
    except OSError as err:
        raise _io_error(out, err) from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".write-check.", suffix=".tmp", dir=out)
        os.close(fd)
        os.unlink(probe)
    except OSError as err:
        raise _io_error(out, err) from None
    return out
