"""Evaluating a list of specs on a design or a closed loop.

The row ids are planned before anything is simulated, duplicates are refused, the rows
come as :class:`SpecResults`, and :func:`assert_specs` serves tests.

Moved verbatim from the former ``specs.py`` (issue 25); :mod:`suspctl.specs`
re-exports the public names.
"""

from __future__ import annotations

import dataclasses
from collections import Counter

from ..display import format_rows
from .base import Spec, SpecRow, _Context

__all__ = ["SpecResults", "assert_specs", "evaluate_specs", "planned_ids"]


class SpecResults(list):
    """The :class:`SpecRow` list :func:`evaluate_specs` returns, shown as a table
    (pass/fail, value, requirement with its unit) in the console and in Jupyter.

    Parameters
    ----------
    iterable : iterable of SpecRow
        The rows.
    """

    def __repr__(self) -> str:
        from ..display import spec_rows_repr

        return spec_rows_repr(self)

    def _repr_html_(self) -> str:
        from ..display import spec_rows_html

        return spec_rows_html(self)

    @property
    def passed(self) -> bool:
        """True if every spec passed."""
        return all(r.passed for r in self)

    def to_dataframe(self):
        """The rows as a pandas DataFrame (one column per :class:`SpecRow` field)."""
        from ..display import require_pandas

        return require_pandas().DataFrame([r.as_dict() for r in self])


def evaluate_specs(target, specs, prefix: str | None = None) -> list[SpecRow]:
    """Evaluate specs on a DesignResult or a closed-loop StateSpace.

    ``prefix`` (e.g. ``"lqr.full"``) is prepended to every row's id and description,
    so one report can hold the same specs for several designs.

    Parameters
    ----------
    target : DesignResult or control.StateSpace
        The design (margins need it) or a closed loop.
    specs : list of Spec
        What to measure.
    prefix : str, optional
        Prepended to every row's id and description.

    Returns
    -------
    SpecResults
    """
    specs = list(specs)
    ids = planned_ids(specs)
    ctx = _Context(target)
    rows = []
    for spec, planned in zip(specs, ids):
        row = spec.evaluate(ctx)
        rows.append(row if planned is None else dataclasses.replace(row, id=planned))
    _refuse_duplicates([r.id for r in rows], specs)
    if prefix:
        rows = [dataclasses.replace(r, id=f"{prefix}.{r.id}",
                                    description=f"{prefix}: {r.description}", design=prefix)
                for r in rows]
    return SpecResults(rows)


def planned_ids(specs) -> list[str | None]:
    """The row id each spec will get (see :class:`Spec`), checked before anything is
    simulated: an explicit ``id``, else the default id, with ``.<scenario name>``
    appended where the list holds that default more than once.

    Parameters
    ----------
    specs : list of Spec
        The specs of one :func:`evaluate_specs` call.

    Returns
    -------
    list of str or None
        None for a spec whose id only its :meth:`Spec.evaluate` knows.

    Raises
    ------
    ValueError
        Two specs that would give the same id, naming them and the fix (``id=``).
    """
    specs = list(specs)
    for s in specs:
        if not isinstance(s, Spec):
            raise TypeError(f"specs must be suspctl.specs.Spec instances, got "
                            f"{type(s).__name__} {s!r}")
    defaults = [s.default_id() for s in specs]
    repeated = Counter(d for s, d in zip(specs, defaults) if s.id is None and d is not None)
    ids = []
    for s, d in zip(specs, defaults):
        if s.id is not None:
            ids.append(str(s.id))
        elif d is not None and repeated[d] > 1 and getattr(s, "scenario", None) is not None:
            ids.append(f"{d}.{'_'.join(str(s.scenario.name).split())}")
        else:
            ids.append(d)
    _refuse_duplicates(ids, specs)
    return ids


def _refuse_duplicates(ids, specs) -> None:
    seen: dict = {}
    for i, (row_id, spec) in enumerate(zip(ids, specs)):
        if row_id is None:
            continue
        if row_id in seen:
            first = specs[seen[row_id]]
            raise ValueError(
                f"two specs give the row id {row_id!r} ({type(first).__name__} and "
                f"{type(spec).__name__}, items {seen[row_id]} and {i} of the list): give "
                f"one its own id, e.g. {type(spec).__name__}(..., id={row_id + '.2'!r})")
        seen[row_id] = i


def assert_specs(target, specs) -> list[SpecRow]:
    """Evaluate specs and raise ``AssertionError`` listing every failing row.

    Parameters
    ----------
    target : DesignResult or control.StateSpace
        The design or a closed loop.
    specs : list of Spec
        What to measure.

    Returns
    -------
    SpecResults
        Every row, when all passed.
    """
    rows = evaluate_specs(target, specs)
    failing = [r for r in rows if not r.passed]
    if failing:
        raise AssertionError(f"{len(failing)} of {len(rows)} specs failed:\n"
                             + format_rows(failing))
    return rows
