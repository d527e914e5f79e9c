"""Road profiles and their mapping onto a plant's road inputs.

A profile is a height [m] as a function of distance along the road [m]
(``domain="space"``, driven at a vehicle speed) or of time [s] (``domain="time"``,
e.g. a shaker-rig signal).  :func:`road_inputs` samples a profile at the times of a
simulation for every road input of a plant -- rear wheels see it ``wheelbase / speed``
later, the right track may be the same profile, an independent one, or flat -- and in
velocity form when the plant takes ``road_vel_<c>`` inputs.

Profiles: :class:`Step`, :class:`HalfSineBump`, :class:`CosineBump`, :class:`CubicStepBump` (the ADAMS
``STEP`` bump of study 004), :class:`Sine`, :class:`PulseTrain`, :class:`Square`,
:class:`Triangle`, :class:`GaussianPulse` and :class:`ISO8608` random roads (classes
A-H).  Heights, lengths and speeds are validated: a bad value raises ``ValueError``
naming it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import unknown

__all__ = [
    "kmh",
    "to_kmh",
    "vehicle_speed",
    "PLAUSIBLE_SPEED",
    "Profile",
    "Flat",
    "Step",
    "HalfSineBump",
    "CosineBump",
    "CubicStepBump",
    "Sine",
    "PulseTrain",
    "Square",
    "Triangle",
    "GaussianPulse",
    "ISO8608",
    "ISO8608_CLASSES",
    "Exosystem",
    "adams_step",
    "road_inputs",
    "rear_delay",
]


def kmh(speed_kmh: float) -> float:
    """Speed in m/s from km/h."""
    return _positive("speed [km/h]", speed_kmh) / 3.6


#: Speeds above this [m/s] (252 km/h) are taken for a km/h slip and warned about.
PLAUSIBLE_SPEED = 70.0


def vehicle_speed(speed) -> float:
    """A vehicle speed [m/s], validated (finite, > 0); above :data:`PLAUSIBLE_SPEED`
    (70 m/s = 252 km/h) a ``UserWarning`` says speeds are in m/s and names
    :func:`kmh` -- ``speed=80`` meant as 80 km/h is 288 km/h."""
    import warnings

    v = _positive("speed [m/s]", speed)
    if v > PLAUSIBLE_SPEED:
        warnings.warn(f"speed = {v:g} m/s ({v * 3.6:g} km/h) is implausible for a road "
                      f"vehicle: speeds are in m/s; for {v:g} km/h pass "
                      f"speed=suspctl.roads.kmh({v:g})", UserWarning, stacklevel=3)
    return v


def to_kmh(speed_ms: float) -> float:
    """Speed in km/h from m/s."""
    return float(speed_ms) * 3.6


def _positive(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} = {value!r}: must be a real number > 0")
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {value!r}: must be finite and > 0")
    return v


def _finite(name: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.floating, np.integer)):
        raise ValueError(f"{name} = {value!r}: must be a real number")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} = {value!r}: must be finite")
    return v


def _height(name: str, value) -> float:
    """A road height [m]: finite and non-zero; negative is a pothole or a step down."""
    v = _finite(name, value)
    if v == 0:
        raise ValueError(f"{name} = {value!r}: must be non-zero (negative for a pothole or a "
                         "step down)")
    return v


def _check_domain(owner: str, domain: str) -> None:
    if domain not in ("space", "time"):
        raise ValueError(f"{owner}.domain = {domain!r}: must be 'space' or 'time'")


def _old_names(renamed: dict):
    """Accept a profile's former keyword names (``start=``, ``amplitude=``) with a
    DeprecationWarning, and keep them readable as properties: every profile now
    names its size ``height_m`` / ``amplitude_m`` [m] and its start ``at``."""
    import functools
    import warnings

    def decorate(cls):
        init = cls.__init__

        @functools.wraps(init)
        def __init__(self, *args, **kwargs):
            for old, new in renamed.items():
                if old in kwargs:
                    if new in kwargs:
                        raise TypeError(f"{cls.__name__}: give {new}= only ({old}= is its "
                                        "former name)")
                    warnings.warn(f"{cls.__name__}({old}=...) is now {cls.__name__}({new}=...)",
                                  DeprecationWarning, stacklevel=2)
                    kwargs[new] = kwargs.pop(old)
            init(self, *args, **kwargs)

        cls.__init__ = __init__
        for old, new in renamed.items():
            setattr(cls, old, property(lambda self, _n=new: getattr(self, _n),
                                       doc=f"Former name of ``{new}``."))
        return cls

    return decorate


class Profile:
    """Base class: ``height(s)`` [m] and ``slope(s)`` [m per unit of s] at positions
    (``domain="space"``, s in m) or times (``domain="time"``, s in s)."""

    domain: str = "space"
    smooth: bool = True  # False: the slope has Dirac jumps (no velocity form)

    def height(self, s) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def slope(self, s) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    @property
    def unit_of_s(self) -> str:
        return "m" if self.domain == "space" else "s"


@dataclass(frozen=True)
class Flat(Profile):
    """A flat road (height 0)."""

    domain: str = "space"

    def height(self, s):
        return np.zeros_like(np.asarray(s, dtype=float))

    def slope(self, s):
        return np.zeros_like(np.asarray(s, dtype=float))


@dataclass(frozen=True)
class Step(Profile):
    """Step up of ``height`` [m] at ``at`` (m or s)."""

    height_m: float
    at: float = 0.0
    domain: str = "space"
    smooth = False

    def __post_init__(self):
        object.__setattr__(self, "height_m", _height("Step.height_m [m]", self.height_m))
        object.__setattr__(self, "at", _finite("Step.at", self.at))
        _check_domain("Step", self.domain)

    def height(self, s):
        return np.where(np.asarray(s, dtype=float) >= self.at, self.height_m, 0.0)

    def slope(self, s):
        raise ValueError("a Step has no finite slope (its velocity is a Dirac impulse); "
                         "use a displacement-input plant, or CubicStepBump for a ramp")


@dataclass(frozen=True)
class HalfSineBump(Profile):
    """Half-sine bump ``h sin(π (s - at) / length)`` on ``at <= s <= at + length``."""

    height_m: float
    length: float
    at: float = 0.0
    domain: str = "space"

    def __post_init__(self):
        object.__setattr__(self, "height_m", _height("HalfSineBump.height_m [m]", self.height_m))
        object.__setattr__(self, "length", _positive("HalfSineBump.length", self.length))
        object.__setattr__(self, "at", _finite("HalfSineBump.at", self.at))
        _check_domain("HalfSineBump", self.domain)

    def _inside(self, s):
        s = np.asarray(s, dtype=float)
        return s, (s >= self.at) & (s <= self.at + self.length)

    def height(self, s):
        s, inside = self._inside(s)
        return np.where(inside, self.height_m * np.sin(np.pi * (s - self.at) / self.length), 0.0)

    def slope(self, s):
        s, inside = self._inside(s)
        w = np.pi / self.length
        return np.where(inside, self.height_m * w * np.cos(w * (s - self.at)), 0.0)

    def exosystem(self, speed: float | None = None) -> Exosystem:
        """The bump as the output of an autonomous linear system (for exact RMS)."""
        k = _time_scale(self, speed)
        w = np.pi / self.length * k
        return Exosystem(S=np.array([[0.0, w], [-w, 0.0]]), xi0=np.array([0.0, 1.0]),
                         height=np.array([self.height_m, 0.0]),
                         velocity=np.array([0.0, self.height_m * w]),
                         start=self.at / k, duration=self.length / k)


@dataclass(frozen=True)
class CosineBump(Profile):
    """Raised-cosine bump ``h/2 (1 - cos(2π (s - at) / length))`` on
    ``at <= s <= at + length`` (smooth at both ends)."""

    height_m: float
    length: float
    at: float = 0.0
    domain: str = "space"

    def __post_init__(self):
        object.__setattr__(self, "height_m", _height("CosineBump.height_m [m]", self.height_m))
        object.__setattr__(self, "length", _positive("CosineBump.length", self.length))
        object.__setattr__(self, "at", _finite("CosineBump.at", self.at))
        _check_domain("CosineBump", self.domain)

    def _inside(self, s):
        s = np.asarray(s, dtype=float)
        return s, (s >= self.at) & (s <= self.at + self.length)

    def height(self, s):
        s, inside = self._inside(s)
        w = 2 * np.pi / self.length
        return np.where(inside, 0.5 * self.height_m * (1 - np.cos(w * (s - self.at))), 0.0)

    def slope(self, s):
        s, inside = self._inside(s)
        w = 2 * np.pi / self.length
        return np.where(inside, 0.5 * self.height_m * w * np.sin(w * (s - self.at)), 0.0)

    def exosystem(self, speed: float | None = None) -> Exosystem:
        """The bump as the output of an autonomous linear system (for exact RMS)."""
        k = _time_scale(self, speed)
        w = 2 * np.pi / self.length * k
        S = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, w], [0.0, -w, 0.0]])
        h = 0.5 * self.height_m
        return Exosystem(S=S, xi0=np.array([1.0, 0.0, 1.0]), height=np.array([h, 0.0, -h]),
                         velocity=np.array([0.0, h * w, 0.0]), start=self.at / k,
                         duration=self.length / k)

    def velocity_energy(self, speed: float) -> float:
        """``∫ (dz/dt)² dt`` of the road velocity at ``speed`` [m²/s] (the disturbance
        energy of a velocity-input plant): ``(π h)² v / (2 L)``."""
        v = _positive("speed [m/s]", speed)
        return (np.pi * self.height_m) ** 2 * v / (2 * self.length)


@dataclass(frozen=True)
class Exosystem:
    """A road event as the output of ``ξ' = S ξ`` started at ``ξ(start) = xi0``:
    height ``height @ ξ`` [m] and vertical velocity ``velocity @ ξ`` [m/s] for
    ``start <= t <= start + duration`` [s], zero outside.  Lets RMS values over a
    bump be computed exactly (matrix exponentials) instead of by time stepping."""

    S: np.ndarray
    xi0: np.ndarray
    height: np.ndarray
    velocity: np.ndarray
    start: float
    duration: float


def _time_scale(profile, speed) -> float:
    """Units of the profile's coordinate per second: the speed for space profiles."""
    if profile.domain == "time":
        return 1.0
    if speed is None:
        raise ValueError(f"{type(profile).__name__} is defined in space: give the speed [m/s]")
    return vehicle_speed(speed)


def adams_step(s, s0: float, h0: float, s1: float, h1: float) -> np.ndarray:
    """ADAMS ``STEP(x, x0, h0, x1, h1)``: h0 before x0, h1 after x1 and the cubic
    ``h0 + (h1 - h0) Δ² (3 - 2Δ)``, ``Δ = (x - x0)/(x1 - x0)``, in between."""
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
    ``STEP(s, at, 0, at + rise, h) + STEP(s, at + rise, 0, at + rise + fall, -h)``."""

    height_m: float
    rise: float
    fall: float | None = None
    at: float = 0.0
    domain: str = "time"

    def __post_init__(self):
        object.__setattr__(self, "height_m", _height("CubicStepBump.height_m [m]", self.height_m))
        object.__setattr__(self, "rise", _positive("CubicStepBump.rise", self.rise))
        fall = self.rise if self.fall is None else self.fall
        object.__setattr__(self, "fall", _positive("CubicStepBump.fall", fall))
        object.__setattr__(self, "at", _finite("CubicStepBump.at", self.at))
        _check_domain("CubicStepBump", self.domain)

    def height(self, s):
        a, r, f, h = self.at, self.rise, self.fall, self.height_m
        return adams_step(s, a, 0.0, a + r, h) + adams_step(s, a + r, 0.0, a + r + f, -h)

    def slope(self, s):
        a, r, f, h = self.at, self.rise, self.fall, self.height_m
        return _adams_step_slope(s, a, 0.0, a + r, h) + _adams_step_slope(s, a + r, 0.0, a + r + f, -h)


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
    """

    amplitude_m: float
    period: float
    at: float = 0.0
    cycles: float | None = None
    domain: str = "space"
    ramp_in: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "amplitude_m", _height("Sine.amplitude_m [m]", self.amplitude_m))
        object.__setattr__(self, "period", _positive("Sine.period", self.period))
        object.__setattr__(self, "at", _finite("Sine.at", self.at))
        if self.cycles is not None:
            object.__setattr__(self, "cycles", _positive("Sine.cycles", self.cycles))
        ramp = _finite("Sine.ramp_in", self.ramp_in)
        if ramp < 0:
            raise ValueError(f"Sine.ramp_in = {self.ramp_in!r}: must be >= 0 (0: no ramp)")
        object.__setattr__(self, "ramp_in", ramp)
        _check_domain("Sine", self.domain)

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
    ``at`` (``count`` pulses, or unlimited)."""

    height_m: float
    width: float
    period: float
    at: float = 0.0
    count: int | None = None
    domain: str = "space"
    smooth = False

    def __post_init__(self):
        object.__setattr__(self, "height_m", _height("PulseTrain.height_m [m]", self.height_m))
        object.__setattr__(self, "width", _positive("PulseTrain.width", self.width))
        object.__setattr__(self, "period", _positive("PulseTrain.period", self.period))
        if self.width > self.period:
            raise ValueError(f"PulseTrain.width = {self.width}: must not exceed the period "
                             f"{self.period}")
        object.__setattr__(self, "at", _finite("PulseTrain.at", self.at))
        if self.count is not None and (not isinstance(self.count, int) or self.count < 1):
            raise ValueError(f"PulseTrain.count = {self.count!r}: must be an integer >= 1")
        _check_domain("PulseTrain", self.domain)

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


@_old_names({"amplitude": "amplitude_m", "start": "at"})
@dataclass(frozen=True)
class Square(Profile):
    """Square wave between +amplitude_m and -amplitude_m of the given period (from
    ``at``)."""

    amplitude_m: float
    period: float
    at: float = 0.0
    domain: str = "space"
    smooth = False

    def __post_init__(self):
        object.__setattr__(self, "amplitude_m", _height("Square.amplitude_m [m]", self.amplitude_m))
        object.__setattr__(self, "period", _positive("Square.period", self.period))
        object.__setattr__(self, "at", _finite("Square.at", self.at))
        _check_domain("Square", self.domain)

    def height(self, s):
        s = np.asarray(s, dtype=float)
        rel = s - self.at
        phase = np.mod(rel, self.period) / self.period
        return np.where(rel >= 0, np.where(phase < 0.5, self.amplitude_m, -self.amplitude_m), 0.0)

    def slope(self, s):
        raise ValueError("a Square wave has no finite slope; use a displacement-input plant")


@_old_names({"amplitude": "amplitude_m", "start": "at"})
@dataclass(frozen=True)
class Triangle(Profile):
    """Triangle wave of amplitude ``amplitude_m`` and the given period, starting at 0
    and rising (from ``at``)."""

    amplitude_m: float
    period: float
    at: float = 0.0
    domain: str = "space"

    def __post_init__(self):
        object.__setattr__(self, "amplitude_m", _height("Triangle.amplitude_m [m]", self.amplitude_m))
        object.__setattr__(self, "period", _positive("Triangle.period", self.period))
        object.__setattr__(self, "at", _finite("Triangle.at", self.at))
        _check_domain("Triangle", self.domain)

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


@dataclass(frozen=True)
class GaussianPulse(Profile):
    """``height_m * exp(-(s - at)² / (2 width²))``: a smooth bump of standard
    deviation ``width``."""

    height_m: float
    width: float
    at: float = 0.0
    domain: str = "space"

    def __post_init__(self):
        object.__setattr__(self, "height_m", _height("GaussianPulse.height_m [m]", self.height_m))
        object.__setattr__(self, "width", _positive("GaussianPulse.width", self.width))
        object.__setattr__(self, "at", _finite("GaussianPulse.at", self.at))
        _check_domain("GaussianPulse", self.domain)

    def height(self, s):
        s = np.asarray(s, dtype=float)
        return self.height_m * np.exp(-0.5 * ((s - self.at) / self.width) ** 2)

    def slope(self, s):
        s = np.asarray(s, dtype=float)
        return -self.height(s) * (s - self.at) / self.width**2


#: ISO 8608 geometric-mean displacement PSD Gd(n0) at n0 = 0.1 cycles/m [m³].
ISO8608_CLASSES = {
    "A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6,
    "E": 4096e-6, "F": 16384e-6, "G": 65536e-6, "H": 262144e-6,
}


@dataclass(frozen=True)
class ISO8608(Profile):
    """ISO 8608 random road of class A-H, by harmonic superposition.

    ``h(x) = Σ_i sqrt(2 Gd(n_i) Δn) cos(2π n_i x + φ_i)`` with
    ``Gd(n) = Gd(n0) (n / n0)^-w``, n0 = 0.1 cycles/m, waviness ``w`` = 2, the class's
    geometric-mean Gd(n0) (:data:`ISO8608_CLASSES`), spatial frequencies n_i evenly
    spaced by Δn over [n_min, n_max] and phases φ_i uniform in [0, 2π) drawn from
    ``numpy.random.default_rng(seed)`` -- the same seed gives the same road.  The
    one-sided PSD of the profile is Gd(n) over the band; the profile repeats every
    1/Δn metres.

    Attributes
    ----------
    road_class : str
        "A" ... "H".
    seed : int
    n_min, n_max : float
        Spatial frequency band [cycles/m] (default 0.011 - 2.83, the standard's band).
    dn : float
        Spacing of the harmonics [cycles/m] (default 0.002: repeats after 500 m).
    waviness : float
        Exponent w (2 in the standard).
    fade_in : float
        Length [m] over which the profile rises from 0 with a raised-cosine window
        (0: none).  The road is 0 before x = 0 when ``fade_in > 0``, so a simulation
        starting at rest sees no initial step.
    """

    road_class: str
    seed: int = 0
    n_min: float = 0.011
    n_max: float = 2.83
    dn: float = 0.002
    waviness: float = 2.0
    fade_in: float = 0.0
    _n: np.ndarray = field(init=False, repr=False, compare=False)
    _amp: np.ndarray = field(init=False, repr=False, compare=False)
    _phase: np.ndarray = field(init=False, repr=False, compare=False)
    domain = "space"

    def __post_init__(self):
        if self.road_class not in ISO8608_CLASSES:
            raise unknown("ISO 8608 road class", self.road_class, ISO8608_CLASSES)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)):
            raise ValueError(f"ISO8608.seed = {self.seed!r}: must be an integer")
        n_min = _positive("ISO8608.n_min [cycles/m]", self.n_min)
        n_max = _positive("ISO8608.n_max [cycles/m]", self.n_max)
        dn = _positive("ISO8608.dn [cycles/m]", self.dn)
        if n_max <= n_min:
            raise ValueError(f"ISO8608.n_max = {n_max}: must exceed n_min = {n_min}")
        _positive("ISO8608.waviness", self.waviness)
        fade = _finite("ISO8608.fade_in [m]", self.fade_in)
        if fade < 0:
            raise ValueError(f"ISO8608.fade_in = {self.fade_in!r}: must be >= 0 [m]")
        n = np.arange(n_min + 0.5 * dn, n_max, dn)
        amp = np.sqrt(2.0 * self.psd(n) * dn)
        phase = np.random.default_rng(int(self.seed)).uniform(0.0, 2 * np.pi, n.size)
        object.__setattr__(self, "_n", n)
        object.__setattr__(self, "_amp", amp)
        object.__setattr__(self, "_phase", phase)

    @property
    def gd_n0(self) -> float:
        """Gd(n0) of the class [m³]."""
        return ISO8608_CLASSES[self.road_class]

    def psd(self, n) -> np.ndarray:
        """One-sided displacement PSD Gd(n) [m³] at spatial frequencies n [cycles/m]."""
        return self.gd_n0 * (np.asarray(n, dtype=float) / 0.1) ** (-self.waviness)

    def _sum(self, s, derivative: bool):
        """Σ a_i cos(w_i s + φ_i) (or its derivative) at positions s [m].

        Evenly spaced positions (every simulation) use exact phasor blocks: the
        phasor of harmonic i at sample k0 + j is that at k0 times exp(j w_i j Δs), so a
        block of samples is one complex matrix-vector product instead of one cosine
        per sample and harmonic."""
        s = np.asarray(s, dtype=float)
        flat = s.reshape(-1)
        w = 2 * np.pi * self._n
        amp = self._amp * (w if derivative else 1.0)
        phase = self._phase + (np.pi / 2 if derivative else 0.0)  # -sin = cos(. + π/2)
        out = np.zeros(flat.size)
        if flat.size > 256:
            d = (flat[-1] - flat[0]) / (flat.size - 1)
            uniform = d != 0 and np.allclose(np.diff(flat), d, rtol=1e-9,
                                             atol=1e-12 * max(1.0, np.abs(flat).max()))
        else:
            uniform = False
        if uniform:
            B = 512
            steps = np.exp(1j * np.outer(np.arange(B) * d, w))  # (B, n_harmonics)
            for start in range(0, flat.size, B):
                n = min(B, flat.size - start)
                base = amp * np.exp(1j * (w * flat[start] + phase))
                out[start:start + n] = (steps[:n] @ base).real
        else:
            for start in range(0, flat.size, 2048):  # bounded memory: 2048 x harmonics
                chunk = flat[start:start + 2048, None]
                out[start:start + 2048] = (amp * np.cos(w * chunk + phase)).sum(axis=1)
        return out.reshape(s.shape)

    def _window(self, s):
        """Fade-in window w(x) and its derivative."""
        s = np.asarray(s, dtype=float)
        if self.fade_in <= 0:
            return np.ones(s.shape), np.zeros(s.shape)
        u = np.clip(s / self.fade_in, 0.0, 1.0)
        w = 0.5 - 0.5 * np.cos(np.pi * u)
        dw = np.where((s > 0) & (s < self.fade_in),
                      0.5 * np.pi / self.fade_in * np.sin(np.pi * u), 0.0)
        return w, dw

    def height(self, s):
        w, _ = self._window(s)
        return w * self._sum(s, derivative=False)

    def slope(self, s):
        w, dw = self._window(s)
        if self.fade_in <= 0:
            return self._sum(s, derivative=True)
        return w * self._sum(s, derivative=True) + dw * self._sum(s, derivative=False)


# ---------------------------------------------------------------- road inputs
def rear_delay(wheelbase: float, speed: float) -> float:
    """Time for the rear axle to reach where the front axle was [s]."""
    return _positive("wheelbase [m]", wheelbase) / _positive("speed [m/s]", speed)


def _sample(profile: Profile, t: np.ndarray, speed: float | None, delay: float,
            velocity: bool) -> np.ndarray:
    """Profile under a wheel that reaches each point ``delay`` seconds after the front
    axle (the road behind the start is the profile at negative positions/times)."""
    if profile.domain == "space":
        if speed is None:
            raise ValueError(
                f"{type(profile).__name__} is defined along the road (domain='space'): "
                "give the vehicle speed [m/s] (e.g. speed=suspctl.roads.kmh(40))"
            )
        x = speed * (t - delay)
        return profile.slope(x) * speed if velocity else profile.height(x)
    s = t - delay
    return profile.slope(s) if velocity else profile.height(s)


def road_inputs(inputs, t, left: Profile, *, speed: float | None = None,
                wheelbase: float | None = None, right: Profile | str | None = "same",
                delay: float | None = None) -> dict[str, np.ndarray]:
    """Road signals for every road input of a plant.

    Parameters
    ----------
    inputs : control.StateSpace, PlantBatch or list of str
        The plant (or its input names).  Road inputs are ``road_<c>`` (displacement
        [m]) or ``road_vel_<c>`` (velocity [m/s]); other inputs are ignored.
    t : array_like
        Sample times [s].
    left : Profile
        The profile under the left wheels -- or under all wheels of a single-track
        model (quarter car, pitch-plane half car).
    speed : float, optional
        Vehicle speed [m/s] (:func:`kmh` converts).  Needed for space profiles and for
        the rear delay.
    wheelbase : float, optional
        Front-to-rear distance [m]; with ``speed`` it sets the rear delay.  Required
        when the plant has rear corners (unless ``delay`` is given).
    right : Profile, "same" or None
        Right-track profile: ``"same"`` (identical tracks), another profile
        (e.g. an independent :class:`ISO8608` with another seed), or ``None`` for a
        flat right track (one-sided excitation, as study 004's left-wheel bump).
    delay : float, optional
        Rear delay [s], overriding ``wheelbase / speed`` (0 drives all axles at once).

    Returns
    -------
    dict
        ``{input_name: samples}`` for every road input.
    """
    names = _input_names(inputs)
    t = np.asarray(t, dtype=float)
    road_names = [n for n in names if n == "road" or n == "road_vel" or n.startswith("road_")]
    if not road_names:
        raise ValueError(f"the plant has no road inputs (inputs: {names})")
    if not isinstance(left, Profile):
        raise TypeError(f"left must be a suspctl.roads.Profile, got {type(left).__name__}")
    if speed is not None:
        speed = vehicle_speed(speed)
    has_rear = any(_corner(n) in ("rear", "rl", "rr") for n in road_names)
    if delay is None:
        if has_rear:
            if wheelbase is None or speed is None:
                raise ValueError(
                    "the plant has rear wheels: give wheelbase [m] and speed [m/s] for the "
                    "rear delay, or delay=0.0 to drive all axles at once"
                )
            delay = rear_delay(wheelbase, speed)
        else:
            delay = 0.0
    else:
        delay = float(delay)
        if not math.isfinite(delay) or delay < 0:
            raise ValueError(f"delay = {delay!r}: must be finite and >= 0 [s]")
    if right == "same":
        right_profile = left
    elif right is None:
        right_profile = Flat(domain=left.domain)
    elif isinstance(right, Profile):
        right_profile = right
    else:
        raise ValueError(f"right = {right!r}: must be 'same', None or a Profile")
    out = {}
    for n in road_names:
        velocity = n.startswith("road_vel")
        c = _corner(n)
        profile = right_profile if c in ("right", "fr", "rr") else left
        if velocity and not profile.smooth:
            raise ValueError(
                f"{type(profile).__name__} has no finite slope, so it cannot drive the "
                f"velocity input {n!r}; use a displacement-input plant or a smooth profile"
            )
        d = delay if c in ("rear", "rl", "rr") else 0.0
        out[n] = _sample(profile, t, speed, d, velocity)
    return out


def _corner(name: str) -> str:
    for prefix in ("road_vel_", "road_"):
        if name.startswith(prefix):
            return name[len(prefix):]
    return ""


def _input_names(inputs) -> list[str]:
    if hasattr(inputs, "input_labels"):
        return list(inputs.input_labels)
    if hasattr(inputs, "inputs") and not isinstance(inputs, (list, tuple)):
        return list(inputs.inputs)
    return list(inputs)
