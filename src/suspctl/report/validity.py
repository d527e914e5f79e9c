"""Where a linear figure stops meaning anything: the wheel lifting off.

The plants are linear: the tyre is a spring that pulls as well as pushes.  When the
dynamic tyre load exceeds the static load (tyre-load ratio > 1) the real wheel leaves
the road, the tyre force is zero instead of negative, and every linear figure of
that run -- accelerations, travel, forces -- is outside the model's validity.  Every
report that prints a tyre-load ratio goes through :func:`lift_off_note`, so a ratio
above 1 never appears without saying so.
"""

from __future__ import annotations

import math

__all__ = ["LIFT_OFF", "is_tyre_load_ratio", "lift_off_note", "lifts_off"]

#: The sentence every report adds next to a tyre-load ratio above 1.
LIFT_OFF = ("the wheel lifts off (dynamic tyre load above the static load), so the "
            "linear tyre model no longer holds and the linear figures beside it are "
            "outside the model's validity")


def is_tyre_load_ratio(figure_id: str) -> bool:
    """Whether a figure or spec id names a dynamic tyre-load ratio (peak or RMS).

    Parameters
    ----------
    figure_id : str
        A results.json figure or spec id (dotted; the last part is tested).
    """
    return "tyre_load_ratio" in str(figure_id).rsplit(".", 1)[-1]


def lifts_off(ratio) -> bool:
    """Tyre-load ratio above 1 (None and NaN: unknown, not lift-off).

    Parameters
    ----------
    ratio : float or None
        Dynamic tyre load / static load [-].
    """
    return ratio is not None and math.isfinite(float(ratio)) and float(ratio) > 1.0


def lift_off_note(ratio, what: str = "tyre-load ratio") -> str:
    """``""`` for a ratio <= 1, else the lift-off warning with the value.

    Parameters
    ----------
    ratio : float or None
        Dynamic tyre load / static load [-].
    what : str
        How the ratio is named in the sentence (e.g. "peak tyre-load ratio").
    """
    if not lifts_off(ratio):
        return ""
    return f"{what} {float(ratio):.3g} > 1: {LIFT_OFF}"
