"""The index page of a report folder: one row per study found.

Each row tells how many figures are close to the paper's and how many specs pass.

Moved verbatim from ``report/document.py`` (issue 25), which re-exports
the public names.
"""

from __future__ import annotations

import datetime
import shlex
import sys
from pathlib import Path
from urllib.parse import quote

from .atomic import atomic_write
from .numbers import REL_TOL_NOTE, relative_difference
from .rendering import _css, _environment
from .store import check_study_id, read_results_or_warn

__all__ = ["write_index"]


def write_index(out_dir: str | Path, command: str | None = None) -> Path:
    """``<out_dir>/index.html`` linking every ``<study>/results.json`` found.

    Only folders named as valid study ids and holding both files are listed; a
    corrupt ``results.json`` is skipped with a
    :class:`suspctl.errors.SkippedFileWarning` naming it.  Links are relative paths
    ``<id>/index.html``.

    Parameters
    ----------
    out_dir : str or Path
        The report folder.
    command : str, optional
        The command shown in the page (default: this process's ``sys.argv``).
    """
    out = Path(out_dir)
    studies = []
    for res in sorted(out.glob("*/results.json")):
        try:
            check_study_id(res.parent.name)
        except ValueError:
            continue  # not a study folder (hidden, or a name no report writes)
        if not (res.parent / "index.html").is_file():
            continue
        data = read_results_or_warn(res)
        if data is None:
            continue
        rels = [relative_difference(f.get("ours"), f.get("paper"))
                for f in data.get("figures", [])]
        rels = [r for r in rels if r is not None]
        close = sum(abs(r) <= REL_TOL_NOTE for r in rels)
        specs = data.get("specs", [])
        studies.append({"study": data.get("study", res.parent.name), "title": data.get("title", ""),
                        "source": data.get("source", ""), "href": f"{quote(res.parent.name)}/index.html",
                        "n_compared": len(rels), "n_close": close,
                        "n_passed": sum(bool(s.get("passed")) for s in specs),
                        "n_specs": len(specs)})
    html = _environment().get_template("index.html").render(
        studies=studies, date=datetime.date.today().isoformat(),
        command=command or " ".join(shlex.quote(a) for a in sys.argv), css=_css())
    path = out / "index.html"
    atomic_write(path, html)
    return path
