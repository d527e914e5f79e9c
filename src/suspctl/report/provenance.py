"""What a report records about how it was made.

It records the Python and package versions, and the script that built it.

Moved verbatim from ``report/document.py`` (issue 25), which re-exports
the public names.
"""

from __future__ import annotations

import platform
from importlib import metadata
from pathlib import Path

__all__ = ["versions"]


_PACKAGES = ("suspctl", "numpy", "scipy", "control", "cvxpy", "clarabel", "pymoo",
             "matplotlib", "jinja2", "slycot")


def versions() -> dict:
    """Python and package versions (``"not installed"`` where absent)."""
    out = {"python": platform.python_version()}
    for pkg in _PACKAGES:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def _calling_script() -> str | None:
    """The file of the first stack frame outside suspctl: the script or design file
    that builds the report (None when run interactively)."""
    import inspect

    package = Path(__file__).resolve().parents[1]
    for frame in inspect.stack()[2:]:
        name = frame.filename
        if name.startswith("<"):
            continue
        path = Path(name).resolve()
        if package in path.parents:
            continue
        return str(path) if path.is_file() else None
    return None
