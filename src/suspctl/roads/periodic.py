"""Periodic road profiles: sine, pulse train, square and triangle waves.

Each is a frozen dataclass validated from its field metadata (unit and rule, see
:func:`suspctl.params.param_field`): heights are finite and non-zero (negative for a
pothole or a step down), lengths and periods finite and > 0, starts finite.  ``at``,
``length``, ``period``, ``width``, ``rise`` and ``fall`` are in the unit of the
profile's coordinate s: m for ``domain="space"``, s for ``domain="time"``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import param_field
from ._fields import _S, _coordinate, _height, _old_names
from .profile import Profile

__all__ = ["Sine", "PulseTrain", "Square", "Triangle"]


@_old_names({"amplitude": "amplitude_m", "start": "at"})
@dataclass(frozen=True)
class Sine(Profile):
    """``amplitude_m * sin(2π (s - at) / period)`` for s >= at (0 before), and for
    at most ``cycles`` periods when given.  ``period`` is a wavelength [m] in space or a
    period [s] in time (``frequency = 1 / period``).

    ``ramp_in`` (same unit as s, default 0) multiplies the sine by the raised-cosine
    window ``(1 - cos(π (s - at) / ramp_in)) / 2`` over its first ``ramp_in``: the
    height, its slope and the slope's derivative are then continuous at the start, so
    a simulation from rest sees no velocity jump (a plain sine starts with slope
    ``2π amplitude / period``, a velocity step through every damper and tyre).

    Attributes
    ----------
    amplitude_m : float
        Amplitude [m].
    period, at : float
        Wavelength [m] or period [s], and start [m or s].
    cycles : float, optional
        Number of periods (default: unlimited).
    domain : {"space", "time"}
        Coordinate of the profile.
    ramp_in : float
        Length of the raised-cosine ramp-in [m or s] (0: none).
    """

    amplitude_m: float = _height()
    period: float = param_field(_S, "positive")
    at: float = _coordinate()
    cycles: float | None = param_field("-", "positive", None)
    domain: str = "space"
    ramp_in: float = _coordinate("nonnegative")

    def _active(self, s):
        s = np.asarray(s, dtype=float)
        on = s >= self.at
        if self.cycles is not None:
            on &= s <= self.at + self.cycles * self.period
        return s, on

    def _window(self, s):
        """Ramp-in window and its derivative."""
        if self.ramp_in <= 0:
            return np.ones(s.shape), np.zeros(s.shape)
        u = np.clip((s - self.at) / self.ramp_in, 0.0, 1.0)
        inside = (u > 0) & (u < 1)
        return (0.5 * (1 - np.cos(np.pi * u)),
                np.where(inside, 0.5 * np.pi / self.ramp_in * np.sin(np.pi * u), 0.0))

    def breaks(self, s0, s1):
        pts = [self.at, self.at + self.ramp_in]
        if self.cycles is not None:
            pts.append(self.at + self.cycles * self.period)
        return self._pieces(s0, s1, pts)

    def height(self, s):
        s, on = self._active(s)
        win, _ = self._window(s)
        return np.where(on, win * self.amplitude_m * np.sin(2 * np.pi * (s - self.at) / self.period),
                        0.0)

    def slope(self, s):
        s, on = self._active(s)
        w = 2 * np.pi / self.period
        win, dwin = self._window(s)
        phase = w * (s - self.at)
        return np.where(on, self.amplitude_m * (win * w * np.cos(phase) + dwin * np.sin(phase)),
                        0.0)

    @property
    def steady_start(self) -> float:
        """Where the full-amplitude sine begins (``at + ramp_in``)."""
        return self.at + self.ramp_in


@_old_names({"start": "at"})
@dataclass(frozen=True)
class PulseTrain(Profile):
    """Rectangular pulses of ``height_m`` and ``width``, every ``period``, from
    ``at`` (``count`` pulses, or unlimited).

    Attributes
    ----------
    height_m : float
        Pulse height [m].
    width : float
        Pulse width [m or s], at most the period.
    period : float
        Pulse spacing [m or s].
    at : float
        Start of the first pulse [m or s].
    count : int, optional
        Number of pulses (default: unlimited).
    domain : {"space", "time"}
        Coordinate of the profile.
    """

    height_m: float = _height()
    width: float = param_field(_S, "positive")
    period: float = param_field(_S, "positive")
    at: float = _coordinate()
    count: int | None = None
    domain: str = "space"
    smooth = False

    def __post_init__(self):
        super().__post_init__()
        if self.width > self.period:
            raise ValueError(f"PulseTrain.width = {self.width}: must not exceed the period "
                             f"{self.period}")
        if self.count is not None and (not isinstance(self.count, int) or self.count < 1):
            raise ValueError(f"PulseTrain.count = {self.count!r}: must be an integer >= 1")

    def breaks(self, s0, s1):
        return self._periodic(s0, s1, self.at, self.period, [0.0, self.width])

    def height(self, s):
        s = np.asarray(s, dtype=float)
        rel = s - self.at
        k = np.floor(rel / self.period)
        on = (rel >= 0) & (rel - k * self.period < self.width)
        if self.count is not None:
            on &= k < self.count
        return np.where(on, self.height_m, 0.0)

    def slope(self, s):
        raise ValueError("a PulseTrain has no finite slope; use a displacement-input plant")


@dataclass(frozen=True)
class _Wave(Profile):
    """The fields of the periodic waves :class:`Square` and :class:`Triangle`
    (documented on :class:`Square`), zero before ``at``."""

    amplitude_m: float = _height()
    period: float = param_field(_S, "positive")
    at: float = _coordinate()
    domain: str = "space"


@_old_names({"amplitude": "amplitude_m", "start": "at"})
@dataclass(frozen=True)
class Square(_Wave):
    """Square wave between +amplitude_m and -amplitude_m of the given period (from
    ``at``).

    Attributes
    ----------
    amplitude_m : float
        Amplitude [m].
    period : float
        Wavelength [m] or period [s].
    at : float
        Start [m or s].
    domain : {"space", "time"}
        Coordinate of the profile.
    """

    smooth = False

    def breaks(self, s0, s1):
        return self._periodic(s0, s1, self.at, self.period, [0.0, 0.5 * self.period])

    def height(self, s):
        s = np.asarray(s, dtype=float)
        rel = s - self.at
        phase = np.mod(rel, self.period) / self.period
        return np.where(rel >= 0, np.where(phase < 0.5, self.amplitude_m, -self.amplitude_m), 0.0)

    def slope(self, s):
        raise ValueError("a Square wave has no finite slope; use a displacement-input plant")


@_old_names({"amplitude": "amplitude_m", "start": "at"})
@dataclass(frozen=True)
class Triangle(_Wave):
    """Triangle wave of amplitude ``amplitude_m`` and the given period, starting at 0
    and rising (from ``at``).

    Attributes
    ----------
    amplitude_m, period, at, domain
        As :class:`Square`: amplitude [m], wavelength [m] or period [s], start [m or s]
        and the profile's coordinate.
    """

    def breaks(self, s0, s1):
        # the start (rising from 0) and every crest and trough
        return self._periodic(s0, s1, self.at, self.period,
                              [0.0, 0.25 * self.period, 0.75 * self.period])

    def height(self, s):
        s = np.asarray(s, dtype=float)
        rel = s - self.at
        p = np.mod(rel / self.period + 0.25, 1.0)  # p = 0.25 at rel = 0 (zero, rising)
        tri = 4.0 * np.abs(p - 0.5) - 1.0  # +1 at p=0, -1 at p=0.5
        return np.where(rel >= 0, -self.amplitude_m * tri, 0.0)

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        rel = s - self.at
        p = np.mod(rel / self.period + 0.25, 1.0)
        return np.where(rel >= 0, -self.amplitude_m * 4.0 * np.sign(p - 0.5) / self.period, 0.0)
