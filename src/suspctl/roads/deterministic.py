"""Deterministic road events: flat, steps, bumps and a Gaussian pulse.

Each is a frozen dataclass validated from its field metadata (unit and rule, see
:func:`suspctl.params.param_field`): heights are finite and non-zero (negative for a
pothole or a step down), lengths and periods finite and > 0, starts finite.  ``at``,
``length``, ``period``, ``width``, ``rise`` and ``fall`` are in the unit of the
profile's coordinate s: m for ``domain="space"``, s for ``domain="time"``.

The periodic waves are :mod:`.periodic`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..params import param_field
from ._fields import _S, _coordinate, _height, _time_scale
from .profile import Profile
from .speed import positive

__all__ = [
    "Flat",
    "Step",
    "FiniteBump",
    "HalfSineBump",
    "CosineBump",
    "CubicStepBump",
    "GaussianPulse",
    "Exosystem",
    "adams_step",
]


@dataclass(frozen=True)
class Flat(Profile):
    """A flat road (height 0).

    Attributes
    ----------
    domain : {"space", "time"}
        Coordinate of the profile (distance [m] or time [s]).
    """

    domain: str = "space"

    def height(self, s):
        return np.zeros_like(np.asarray(s, dtype=float))

    def slope(self, s):
        return np.zeros_like(np.asarray(s, dtype=float))


@dataclass(frozen=True)
class Step(Profile):
    """Step up of ``height_m`` [m] at ``at``.

    Attributes
    ----------
    height_m : float
        Step height [m] (negative: a step down).
    at : float
        Where the step is [m or s].
    domain : {"space", "time"}
        Coordinate of the profile.
    """

    height_m: float = _height()
    at: float = _coordinate()
    domain: str = "space"
    smooth = False

    def height(self, s):
        return np.where(np.asarray(s, dtype=float) >= self.at, self.height_m, 0.0)

    def breaks(self, s0, s1):
        return self._pieces(s0, s1, [self.at])

    def slope(self, s):
        raise ValueError("a Step has no finite slope (its velocity is a Dirac impulse); "
                         "use a displacement-input plant, or CubicStepBump for a ramp")


@dataclass(frozen=True)
class FiniteBump(Profile):
    """A bump of ``height_m`` over ``at <= s <= at + length``, flat outside (the shape
    of :class:`HalfSineBump` and :class:`CosineBump`).

    Attributes
    ----------
    height_m : float
        Bump height h [m] (negative: a pothole).
    length : float
        Bump length [m or s].
    at : float
        Start of the bump [m or s].
    domain : {"space", "time"}
        Coordinate of the profile.
    """

    height_m: float = _height()
    length: float = param_field(_S, "positive")
    at: float = _coordinate()
    domain: str = "space"

    def breaks(self, s0, s1):
        return self._pieces(s0, s1, [self.at, self.at + self.length])

    def exosystem(self, speed: float | None = None) -> Exosystem:
        """The bump as the output of an autonomous linear system (for exact RMS),
        active from ``at`` for ``length``.

        Parameters
        ----------
        speed : float, optional
            Vehicle speed [m/s]; required for a space profile.
        """
        k = _time_scale(self, speed)
        S, xi0, height, velocity = self._generator(k)
        return Exosystem(S=S, xi0=xi0, height=height, velocity=velocity, start=self.at / k,
                         duration=self.length / k)

    def _generator(self, k: float):
        """``S``, ``xi0`` and the height and velocity rows of the bump's exosystem, with
        ``k`` units of the coordinate per second."""
        raise NotImplementedError(f"{type(self).__name__} has no exosystem; use "
                                  "HalfSineBump or CosineBump")


@dataclass(frozen=True)
class HalfSineBump(FiniteBump):
    """Half-sine bump ``h sin(π (s - at) / length)`` on ``at <= s <= at + length``.

    Attributes
    ----------
    height_m, length, at, domain
        As :class:`FiniteBump`: height h [m], length and start [m or s], coordinate.
    """

    def height(self, s):
        return self._on_support(s, self.at, self.length,
                                lambda u: self.height_m * np.sin(np.pi * u / self.length))

    def slope(self, s):
        w = np.pi / self.length
        return self._on_support(s, self.at, self.length,
                                lambda u: self.height_m * w * np.cos(w * u))

    def _generator(self, k: float):
        w = np.pi / self.length * k
        return (np.array([[0.0, w], [-w, 0.0]]), np.array([0.0, 1.0]),
                np.array([self.height_m, 0.0]), np.array([0.0, self.height_m * w]))


@dataclass(frozen=True)
class CosineBump(FiniteBump):
    """Raised-cosine bump ``h/2 (1 - cos(2π (s - at) / length))`` on
    ``at <= s <= at + length`` (smooth at both ends).

    Attributes
    ----------
    height_m, length, at, domain
        Height h [m], length and start [m or s] and coordinate of the bump, the
        fields of :class:`FiniteBump`.
    """

    def height(self, s):
        w = 2 * np.pi / self.length
        return self._on_support(s, self.at, self.length,
                                lambda u: 0.5 * self.height_m * (1 - np.cos(w * u)))

    def slope(self, s):
        w = 2 * np.pi / self.length
        return self._on_support(s, self.at, self.length,
                                lambda u: 0.5 * self.height_m * w * np.sin(w * u))

    def _generator(self, k: float):
        w = 2 * np.pi / self.length * k
        S = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, w], [0.0, -w, 0.0]])
        h = 0.5 * self.height_m
        return S, np.array([1.0, 0.0, 1.0]), np.array([h, 0.0, -h]), np.array([0.0, h * w, 0.0])

    def velocity_energy(self, speed: float) -> float:
        """``∫ (dz/dt)² dt`` of the road velocity at ``speed`` [m²/s] (the disturbance
        energy of a velocity-input plant): ``(π h)² v / (2 L)``.

        Parameters
        ----------
        speed : float
            Vehicle speed [m/s].
        """
        v = positive("speed [m/s]", speed)
        return (np.pi * self.height_m) ** 2 * v / (2 * self.length)


@dataclass(frozen=True)
class Exosystem:
    """A road event as the output of ``ξ' = S ξ`` started at ``ξ(start) = xi0``.

    Lets RMS values over a bump be computed exactly (matrix exponentials) instead of
    by time stepping.

    Attributes
    ----------
    S : ndarray, shape (q, q)
        Generator of the autonomous system [1/s].
    xi0 : ndarray, shape (q,)
        State at ``start``.
    height : ndarray, shape (q,)
        Road height ``height @ ξ`` [m] for ``start <= t <= start + duration``.
    velocity : ndarray, shape (q,)
        Road vertical velocity ``velocity @ ξ`` [m/s] over the same interval.
    start : float
        Start of the event [s].
    duration : float
        Length of the event [s]; the road is zero outside it.
    """

    S: np.ndarray
    xi0: np.ndarray
    height: np.ndarray
    velocity: np.ndarray
    start: float
    duration: float


def adams_step(s, s0: float, h0: float, s1: float, h1: float) -> np.ndarray:
    """ADAMS ``STEP(x, x0, h0, x1, h1)``: h0 before x0, h1 after x1 and the cubic
    ``h0 + (h1 - h0) Δ² (3 - 2Δ)``, ``Δ = (x - x0)/(x1 - x0)``, in between.

    Parameters
    ----------
    s : array_like
        Where to evaluate (any unit, the same as ``s0`` and ``s1``).
    s0, s1 : float
        Start and end of the transition (``s1 > s0``).
    h0, h1 : float
        Values before and after the transition.

    Returns
    -------
    ndarray
    """
    s = np.asarray(s, dtype=float)
    d = np.clip((s - s0) / (s1 - s0), 0.0, 1.0)
    return h0 + (h1 - h0) * d * d * (3.0 - 2.0 * d)


def _adams_step_slope(s, s0, h0, s1, h1):
    s = np.asarray(s, dtype=float)
    d = (s - s0) / (s1 - s0)
    inside = (d > 0) & (d < 1)
    return np.where(inside, (h1 - h0) * 6.0 * d * (1.0 - d) / (s1 - s0), 0.0)


@dataclass(frozen=True)
class CubicStepBump(Profile):
    """Smooth up-and-down bump from two ADAMS cubic STEPs (study 004):
    ``STEP(s, at, 0, at + rise, h) + STEP(s, at + rise, 0, at + rise + fall, -h)``.

    Attributes
    ----------
    height_m : float
        Bump height h [m].
    rise : float
        Length of the way up [m or s].
    fall : float, optional
        Length of the way down [m or s] (default: ``rise``).
    at : float
        Start of the bump [m or s].
    domain : {"space", "time"}
        Coordinate of the profile (default time).
    """

    height_m: float = _height()
    rise: float = param_field(_S, "positive")
    fall: float | None = param_field(_S, "positive", None)
    at: float = _coordinate()
    domain: str = "time"

    def __post_init__(self):
        if self.fall is None:
            object.__setattr__(self, "fall", self.rise)
        super().__post_init__()

    def breaks(self, s0, s1):
        a, r, f = self.at, self.rise, self.fall
        return self._pieces(s0, s1, [a, a + r, a + r + f])

    def height(self, s):
        a, r, f, h = self.at, self.rise, self.fall, self.height_m
        return adams_step(s, a, 0.0, a + r, h) + adams_step(s, a + r, 0.0, a + r + f, -h)

    def slope(self, s):
        a, r, f, h = self.at, self.rise, self.fall, self.height_m
        return _adams_step_slope(s, a, 0.0, a + r, h) + _adams_step_slope(s, a + r, 0.0, a + r + f, -h)


@dataclass(frozen=True)
class GaussianPulse(Profile):
    """``height_m * exp(-(s - at)² / (2 width²))``: a smooth bump of standard
    deviation ``width``.

    Attributes
    ----------
    height_m : float
        Peak height [m].
    width : float
        Standard deviation [m or s].
    at, domain
        Centre [m or s] and coordinate (``"space"`` or ``"time"``, as for
        :class:`Profile`).
    """

    height_m: float = _height()
    width: float = param_field(_S, "positive")
    at: float = _coordinate()
    domain: str = "space"

    def height(self, s):
        s = np.asarray(s, dtype=float)
        return self.height_m * np.exp(-0.5 * ((s - self.at) / self.width) ** 2)

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        return -self.height(s) * (s - self.at) / self.width**2
