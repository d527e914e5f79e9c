"""How a report writes and judges its numbers.

It covers significant figures, JSON values, the relative difference to the paper and the
tolerance past which it needs a note, and the flags of a figure found on a search bound
or a grid edge.

Moved verbatim from ``report/document.py`` (issue 25), which re-exports
the public names.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BOUND_RTOL", "REL_TOL_NOTE", "edge_flags", "fmt", "relative_difference"]


#: Relative difference above which a comparison needs an explanatory note.
REL_TOL_NOTE = 0.05
DB_TOL_NOTE = 1.0  # dB: a level further than this from the paper's needs a note


def relative_difference(ours, paper) -> float | None:
    """Relative difference of our figure from the published one, ``(ours - paper) / |paper|``.

    The one definition used by the report, its index page and ``suspctl show``.

    Parameters
    ----------
    ours : float or None
        Our value (in the figure's unit).
    paper : float or None
        The source's value, same unit (None where it printed nothing).

    Returns
    -------
    float or None
        The signed relative difference [-] (0.05 is 5 %), or None when either value is
        missing or the paper's is 0.

    Examples
    --------
    >>> round(relative_difference(1.05, 1.0), 12)
    0.05
    >>> round(relative_difference(-0.9, -1.0), 12)  # ours is larger: positive
    0.1
    >>> relative_difference(1.0, None) is None
    True
    """
    if ours is None or paper is None or paper == 0:
        return None
    return (float(ours) - float(paper)) / abs(float(paper))


def fmt(value, digits: int = 4) -> str:
    """A number with ``digits`` significant figures ("—" for None/NaN).

    Parameters
    ----------
    value : float, int, bool or None
        The number (bools print "yes"/"no", infinities "∞"; anything else as ``str``).
    digits : int
        Significant figures of a non-integer float.
    """
    if value is None:
        return "—"
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    try:
        v = float(value)
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(v):
        return "∞" if v > 0 else ("-∞" if v < 0 else "—")
    if v == 0:
        return "0"
    if v.is_integer() and abs(v) < 1e9:
        return str(int(v))
    return f"{v:.{digits}g}"


def _jsonable(value):
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if math.isfinite(v) else None
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_jsonable(v) for v in value]
    return value


#: How close (relative) to a search bound a value counts as "on the bound".
BOUND_RTOL = 0.01


def edge_flags(value, bounds=None, at=None, over=None) -> list[str]:
    """Sentences flagging a figure found on a search bound or at a grid/window edge.

    Parameters
    ----------
    value : float or None
        The figure.
    bounds : (float, float), optional
        The search range of ``value``; within :data:`BOUND_RTOL` (1 %) of an end --
        relative to that end, or to the range's width where the end is 0 -- is "on
        the bound".
    at : float, optional
        Where the value was found (a time [s], a frequency [Hz]).
    over : array_like or (float, float), optional
        The grid (or the ``(start, end)`` window) searched; ``at`` within half a grid
        step (or 1e-9 of the window) of its first or last sample is "at the edge".

    Returns
    -------
    list of str
        One sentence per symptom found (empty: none).

    Examples
    --------
    >>> edge_flags(1.0e6, bounds=(1.0, 1.0e6))
    ['On the upper search bound (1e+06): a limit of the search, not an interior optimum.']
    >>> edge_flags(3.0, at=0.0, over=[0.0, 0.5, 1.0])
    ['Found at the first sample of its grid/window (0): possibly an artefact of the range, not a peak.']
    >>> edge_flags(3.0, at=0.5, over=[0.0, 0.5, 1.0])
    []
    """
    flags: list[str] = []
    if bounds is not None and value is not None and math.isfinite(value):
        lo, hi = (float(b) for b in bounds)
        if not lo <= hi:
            raise ValueError(f"bounds = {bounds!r}: lower above upper")
        width = hi - lo
        for side, b in (("lower", lo), ("upper", hi)):
            scale = abs(b) if b != 0 else width
            if abs(value - b) <= BOUND_RTOL * scale:
                flags.append(f"On the {side} search bound ({b:g}): a limit of the search, "
                             "not an interior optimum.")
                break
    if at is not None and over is not None:
        grid = np.asarray(over, dtype=float).ravel()
        if grid.size < 2:
            raise ValueError(f"over = {over!r}: give the grid or a (start, end) window")
        first, last = float(grid[0]), float(grid[-1])
        step = np.diff(grid)
        tol = (0.5 * float(np.min(np.abs(step))) if grid.size > 2
               else 1e-9 * abs(last - first))
        for side, edge in (("first", first), ("last", last)):
            if abs(float(at) - edge) <= tol:
                flags.append(f"Found at the {side} sample of its grid/window ({edge:g}): "
                             "possibly an artefact of the range, not a peak.")
                break
    return flags
