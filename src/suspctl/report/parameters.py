"""The (field, value, unit) rows of a car's parameter table, nested parts flattened.

Moved verbatim from ``report/document.py`` (issue 25), which re-exports
the public names.
"""

from __future__ import annotations

import dataclasses

__all__ = ["parameters_rows"]


def parameters_rows(params, prefix: str = "") -> list[tuple]:
    """(field, value, unit) rows of a parameter set, nested parts flattened.

    Parameters
    ----------
    params : dataclass
        A parameter set (:mod:`suspctl.params`; values in SI units, each field's unit in
        its ``metadata["unit"]``); fields that are None are left out.
    prefix : str
        Prepended to every field name (``"fl."`` for a nested corner).
    """
    rows = []
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(value):
            rows += parameters_rows(value, prefix=f"{name}.")
        elif value is None:
            continue
        else:
            rows.append((name, value, f.metadata.get("unit", "")))
    return rows
