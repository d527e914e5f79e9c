"""The Jinja2 environment and the stylesheet every report page renders with.

The environment is autoescaped and strict.

Moved verbatim from ``report/document.py`` (issue 25), which re-exports
the public names.
"""

from __future__ import annotations

from importlib.resources import files

import jinja2

__all__ = []


def _environment() -> jinja2.Environment:
    loader = jinja2.FunctionLoader(
        lambda name: (files("suspctl.report") / "templates" / name).read_text(encoding="utf-8"))
    return jinja2.Environment(loader=loader, autoescape=True, undefined=jinja2.StrictUndefined,
                              keep_trailing_newline=True)


def _css() -> str:
    return (files("suspctl.report") / "templates" / "style.css").read_text(encoding="utf-8")
