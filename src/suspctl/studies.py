"""Discovery of the design scripts in ``designs/`` (one per study).

A design script is a Python file with a module docstring (its first line is the
study title), a ``STUDY = "<id>"`` constant and a ``main(out_dir, fast=False)``
function that writes ``<out_dir>/<id>/index.html`` and ``results.json``.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

from .errors import unknown

__all__ = ["Study", "find_studies", "select_studies"]


@dataclass(frozen=True)
class Study:
    """A design script found on disk."""

    id: str
    title: str
    path: Path


def _read(path: Path) -> Study | None:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    doc = ast.get_docstring(tree) or ""
    study_id = None
    has_main = False
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "STUDY" for t in node.targets
        ):
            if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
                study_id = node.value.value
        if isinstance(node, ast.FunctionDef) and node.name == "main":
            has_main = True
    if study_id is None or not has_main:
        return None
    first = doc.strip().split("\n\n")[0] if doc.strip() else study_id
    title = " ".join(first.split()).rstrip(".")
    return Study(study_id, title, path)


def find_studies(designs_dir: str | Path = "designs", missing_ok: bool = False) -> list[Study]:
    """Every design script in ``designs_dir``, sorted by study id.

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


def select_studies(studies: list[Study], wanted: list[str] | None) -> list[Study]:
    """The studies named in ``wanted`` (all if empty), in the order given.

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
