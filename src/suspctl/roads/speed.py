"""Vehicle speeds: km/h conversion and a validated speed [m/s]."""

from __future__ import annotations

import math
import warnings

import numpy as np

__all__ = ["kmh", "to_kmh", "vehicle_speed", "PLAUSIBLE_SPEED"]

#: Speeds above this [m/s] (252 km/h) are taken for a km/h slip and warned about.
PLAUSIBLE_SPEED = 70.0


def positive(name: str, value) -> float:
    """``value`` as a float if it is a finite real number > 0, else a ``ValueError``
    naming it.

    Parameters
    ----------
    name : str
        What the value is, with its unit, e.g. ``"speed [m/s]"``.
    value : object
        The value to check.

    Returns
    -------
    float
    """
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} = {value!r}: must be a real number > 0")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {value!r}: must be finite and > 0")
    return v


def kmh(speed_kmh: float) -> float:
    """Speed in m/s from km/h.

    Parameters
    ----------
    speed_kmh : float
        Speed [km/h], finite and > 0.

    Returns
    -------
    float
        Speed [m/s].
    """
    return positive("speed [km/h]", speed_kmh) / 3.6


def vehicle_speed(speed) -> float:
    """A vehicle speed [m/s], validated (finite, > 0).

    Above :data:`PLAUSIBLE_SPEED` (70 m/s = 252 km/h) a ``UserWarning`` says speeds
    are in m/s and names :func:`kmh` -- ``speed=80`` meant as 80 km/h is 288 km/h.

    Parameters
    ----------
    speed : float
        Speed [m/s].

    Returns
    -------
    float
    """
    v = positive("speed [m/s]", speed)
    if v > PLAUSIBLE_SPEED:
        warnings.warn(f"speed = {v:g} m/s ({v * 3.6:g} km/h) is implausible for a road "
                      f"vehicle: speeds are in m/s; for {v:g} km/h pass "
                      f"speed=suspctl.roads.kmh({v:g})", UserWarning, stacklevel=3)
    return v


def to_kmh(speed_ms: float) -> float:
    """Speed in km/h from m/s.

    Parameters
    ----------
    speed_ms : float
        Speed [m/s].

    Returns
    -------
    float
        Speed [km/h].
    """
    return float(speed_ms) * 3.6
