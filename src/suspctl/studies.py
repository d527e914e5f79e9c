"""Discovery of the design scripts in ``designs/`` (one per study).

A design script is a Python file with a module docstring (its first line is the
study title), a ``STUDY = "<id>"`` constant and a ``main(out_dir, fast=False)``
function that writes ``<out_dir>/<id>/index.html`` and ``results.json``; an optional
``RUN_SECONDS = <seconds>`` says about how long its full run takes (the order in which
parallel runs start them: longest first).

The id is a plain folder name (:data:`suspctl.report.store.STUDY_ID_PATTERN`: 1-64
ASCII letters, digits, ``_``, ``.``, ``-``, not starting with ``.`` or ``-``, no
``..``); a script with another id, a syntax error or text that is not UTF-8 is
skipped with a :class:`suspctl.errors.SkippedFileWarning` naming it.
"""

from __future__ import annotations

import ast
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

from .errors import SkippedFileWarning, unknown

#: Largest design script read at discovery [bytes].
MAX_SCRIPT_BYTES = 4 * 2 ** 20

__all__ = ["Study", "find_studies", "select_studies", "preset_report", "robust_entry",
           "ROBUST_HOOK"]

#: The function by which a design script hands its designs and scenarios to
#: ``suspctl robust`` and ``suspctl export`` (:mod:`suspctl.robustness.plan`).
ROBUST_HOOK = "export_designs"


@dataclass(frozen=True)
class Study:
    """A design script found on disk.

    Attributes
    ----------
    id : str
        The script's ``STUDY`` constant (its report folder and results.json ``study``).
    title : str
        First paragraph of the script's module docstring, on one line.
    path : pathlib.Path
        The script's file.
    run_seconds : float or None
        The script's optional ``RUN_SECONDS`` constant: about how long its full run
        takes on one core [s], a hint by which ``suspctl report --jobs N`` starts the
        longest studies first (None: not given, started after those that give one).
    """

    id: str
    title: str
    path: Path
    run_seconds: float | None = None


def _skip(path: Path, why: str) -> None:
    warnings.warn(f"design script {path}: {why}; skipped (the other studies go on)",
                  SkippedFileWarning, stacklevel=3)


def _skip_hint(path: Path, text: str) -> None:
    warnings.warn(f"design script {path}: RUN_SECONDS = {text} is not a number of seconds "
                  "above 0 (e.g. RUN_SECONDS = 120); the hint is ignored (the study runs)",
                  SkippedFileWarning, stacklevel=3)


def _read(path: Path) -> Study | None:
    from .report.store import check_study_id

    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_SCRIPT_BYTES + 1)
        if len(raw) > MAX_SCRIPT_BYTES:
            raise ValueError(f"larger than {MAX_SCRIPT_BYTES} bytes")
        source = raw.decode("utf-8")
        tree = ast.parse(source, filename=str(path))
    except UnicodeDecodeError as err:
        _skip(path, f"not UTF-8 ({err}); save it as UTF-8")
        return None
    except SyntaxError as err:
        _skip(path, f"syntax error at line {err.lineno}: {err.msg}")
        return None
    except (OSError, ValueError, RecursionError, MemoryError) as err:
        _skip(path, f"cannot be read ({type(err).__name__}: {err})")
        return None
    doc = ast.get_docstring(tree) or ""
    study_id = None
    run_seconds = None
    has_main = False
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "STUDY" for t in node.targets
        ):
            if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
                study_id = node.value.value
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "RUN_SECONDS" for t in node.targets
        ):
            value = node.value.value if isinstance(node.value, ast.Constant) else None
            if isinstance(value, (int, float)) and not isinstance(value, bool) \
                    and math.isfinite(value) and value > 0:
                run_seconds = float(value)
            else:
                _skip_hint(path, ast.unparse(node.value))
        if isinstance(node, ast.FunctionDef) and node.name == "main":
            has_main = True
    if study_id is None or not has_main:
        return None
    try:
        check_study_id(study_id)
    except ValueError as err:
        _skip(path, str(err))
        return None
    first = doc.strip().split("\n\n")[0] if doc.strip() else study_id
    title = " ".join(first.split()).rstrip(".")
    return Study(study_id, title, path, run_seconds)


def find_studies(designs_dir: str | Path = "designs", missing_ok: bool = False) -> list[Study]:
    """Every design script in ``designs_dir``, sorted by study id.

    Parameters
    ----------
    designs_dir : str or pathlib.Path
        Folder of the design scripts (every ``*.py`` with a ``STUDY`` and a ``main``).
    missing_ok : bool
        Return an empty list, rather than raise, when the folder does not exist.

    Returns
    -------
    list of Study

    Notes
    -----
    A script that cannot be parsed (a syntax error, not UTF-8) or whose ``STUDY`` is
    not a valid id (:func:`suspctl.report.store.check_study_id`) is skipped with a
    :class:`suspctl.errors.SkippedFileWarning` naming it; the others are returned.

    Raises
    ------
    FileNotFoundError
        If the folder does not exist (unless ``missing_ok``); the message says how to
        point at it (``--designs``).
    """
    folder = Path(designs_dir)
    if not folder.is_dir():
        if missing_ok:
            return []
        raise FileNotFoundError(
            f"no design scripts: folder {str(folder)!r} does not exist; run from the "
            "suspctl repository root or pass --designs PATH"
        )
    found = [s for s in (_read(p) for p in sorted(folder.glob("*.py"))) if s is not None]
    return sorted(found, key=lambda s: s.id)


def robust_entry(study: Study) -> str | None:
    """How ``suspctl robust`` runs a study, read from its source (nothing imported).

    Parameters
    ----------
    study : Study
        The design script.

    Returns
    -------
    str or None
        ``"main"`` when its ``main`` takes ``samples`` and ``executor`` (a hand-built
        robustness report, as ``designs/robustness.py``); else ``"export_designs"``
        when the script defines ``export_designs(fast=False)`` (the hook,
        :mod:`suspctl.robustness.plan`); None when it has neither.
    """
    tree = ast.parse(study.path.read_text(encoding="utf-8"), filename=str(study.path))
    entry = None
    for node in tree.body:
        if isinstance(node, ast.FunctionDef):
            args = {a.arg for a in node.args.args + node.args.kwonlyargs}
            if node.name == "main" and {"samples", "executor"} <= args:
                return "main"  # a hand-built robustness report wins
            if node.name == ROBUST_HOOK:
                entry = ROBUST_HOOK
    return entry


def select_studies(studies: list[Study], wanted: list[str] | None) -> list[Study]:
    """The studies named in ``wanted`` (all if empty), in the order given.

    Parameters
    ----------
    studies : list of Study
        The studies found (:func:`find_studies`).
    wanted : list of str or None
        Study ids to keep; None or empty keeps every study.

    Returns
    -------
    list of Study

    Raises
    ------
    suspctl.errors.UnknownNameError
        For a name that is not a study id; the message lists the valid ids.
    """
    if not wanted:
        return list(studies)
    by_id = {s.id: s for s in studies}
    out = []
    for w in wanted:
        if w not in by_id:
            raise unknown("study", w, by_id)
        out.append(by_id[w])
    return out


def preset_report(study: str, preset, title: str, summary: list[str], seed: int | None = None):
    """A study's report on one preset's car: its title block and the car's parameters.

    The opening of every seed design script: the :class:`suspctl.report.Report` with the
    preset's source, then :func:`suspctl.report.add_parameters` of the preset (its
    table, how the source was read, its assumptions).

    Parameters
    ----------
    study : str
        The study id (the script's ``STUDY``).
    preset : suspctl.presets.Preset or str
        The car, or a preset name or car-file path (:func:`suspctl.presets.load`).
    title : str
        The report's title.
    summary : list of str
        Paragraphs under the title.
    seed : int, optional
        The study's random seed, printed in the report.

    Returns
    -------
    tuple
        ``(preset, report)``: the :class:`suspctl.presets.Preset` and the
        :class:`suspctl.report.Report`.
    """
    from .presets import load
    from .report import Report, add_parameters

    if not hasattr(preset, "params"):
        preset = load(preset)
    report = Report(study, title, preset.source, seed=seed, summary=summary)
    add_parameters(report, preset)
    return preset, report
