"""The suspension's own measures of a response: tyre-load ratio and working space.

They are the dynamic tyre-load ratio and the working space a travel history uses.

Moved verbatim from ``analysis/metrics.py`` (issue 25), which re-exports them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["tyre_load_ratio", "working_space"]


def tyre_load_ratio(tyre_force, static_load) -> np.ndarray:
    """Dynamic tyre-load ratio ``F_dyn / F_static`` [-]; |ratio| >= 1 in compression-
    relief means the wheel leaves the road (the linear model no longer holds).

    Parameters
    ----------
    tyre_force : array_like
        Dynamic tyre force [N].
    static_load : float or array_like
        Static wheel load [N], > 0 (broadcast against ``tyre_force``).
    """
    static_load = np.asarray(static_load, dtype=float)
    if np.any(~np.isfinite(static_load)) or np.any(static_load <= 0):
        raise ValueError(f"static_load = {static_load!r}: must be finite and > 0 [N]")
    return np.asarray(tyre_force, dtype=float) / static_load


def working_space(travel) -> dict:
    """Suspension working space of a travel history [m]: ``max`` extension, ``min``
    (compression, negative), ``range`` = max - min and ``peak`` = max |travel|.

    Parameters
    ----------
    travel : array_like
        Suspension travel (..., T) [m], extension positive.
    """
    travel = np.asarray(travel, dtype=float)
    hi, lo = travel.max(axis=-1), travel.min(axis=-1)
    return {"max": hi, "min": lo, "range": hi - lo, "peak": np.maximum(hi, -lo)}
