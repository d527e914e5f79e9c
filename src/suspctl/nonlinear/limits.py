"""What the linear model leaves out: tyre lift-off, travel stops and real actuators.

:class:`Limits` collects every nonlinearity :func:`suspctl.nonlinear.simulate` can add
to a linear car; each is optional (``None`` / ``False`` is "off") and validated on
construction like the parameter sets: a bad value raises ``ValueError`` naming the
field, the value and the rule.

Per-corner values: ``compression_stop``, ``rebound_stop``, ``force_limit``,
``force_rate_limit`` and ``damper_bounds`` take one value for every corner or a dict
``{corner: value}`` keyed by the car's corner suffixes (``"fl"``, ``"front"`` ...; the
quarter car's corner is ``""``).  A dict that does not name exactly the car's corners
is refused when the limits meet the car (:meth:`Limits.per_corner`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

__all__ = ["Limits", "Stop"]


def _number(owner: str, name: str, value, rule: str) -> float:
    if isinstance(value, bool) or (not isinstance(value, (int, float)) and not hasattr(value, "__float__")):
        raise ValueError(f"{owner}.{name} = {value!r}: must be a real number")
    v = float(value)
    ok = {"positive": math.isfinite(v) and v > 0,
          "nonnegative": math.isfinite(v) and v >= 0}[rule]
    if not ok:
        text = {"positive": "must be finite and > 0", "nonnegative": "must be finite and >= 0"}
        raise ValueError(f"{owner}.{name} = {value!r}: {text[rule]}")
    return v


@dataclass(frozen=True)
class Stop:
    """A bump (compression) or rebound stop: a spring-damper that only pushes.

    Attributes
    ----------
    clearance : float
        Free travel from static equilibrium before the stop touches [m], > 0.
    stiffness : float
        Stop stiffness [N/m], > 0 (typically 5-20 times the suspension spring).
    damping : float
        Stop damping [N·s/m], >= 0.  The stop force ``k p + c p'`` (p the penetration)
        is clipped at zero: a stop pushes, it never pulls.
    """

    clearance: float
    stiffness: float
    damping: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "clearance", _number("Stop", "clearance", self.clearance, "positive"))
        object.__setattr__(self, "stiffness", _number("Stop", "stiffness", self.stiffness, "positive"))
        object.__setattr__(self, "damping", _number("Stop", "damping", self.damping, "nonnegative"))


def _check_bounds(owner: str, value) -> tuple:
    try:
        lo, hi = value
    except (TypeError, ValueError):
        raise ValueError(f"{owner}.damper_bounds = {value!r}: must be a pair (c_min, c_max) "
                         "in N·s/m") from None
    lo = _number(owner, "damper_bounds c_min", lo, "nonnegative")
    hi = _number(owner, "damper_bounds c_max", hi, "nonnegative")
    if lo > hi:
        raise ValueError(f"{owner}.damper_bounds: c_min = {lo:g} > c_max = {hi:g} N·s/m; "
                         "give (c_min, c_max) with c_min <= c_max")
    return (lo, hi)


_PER_CORNER = ("compression_stop", "rebound_stop", "force_limit", "force_rate_limit",
               "damper_bounds")


@dataclass(frozen=True)
class Limits:
    """Nonlinearities of the car and its actuators; everything off by default.

    Attributes
    ----------
    lift_off : bool
        The tyre pushes and never pulls: total tyre force = static load + dynamic force,
        clipped at 0 (the wheel is airborne while the clip is active).
    compression_stop, rebound_stop : Stop, dict or None
        Bump stop (acts when ``travel < -clearance``) and rebound stop (``travel >
        clearance``), travel from static equilibrium, extension positive.
    force_limit : float, dict or None
        Actuator saturation |F| <= force_limit [N], > 0.
    force_rate_limit : float, dict or None
        |dF/dt| <= force_rate_limit [N/s], > 0.  Needs ``bandwidth_hz``: the actuator
        is then ``F' = clip(2π f_b (F_cmd - F), ±rate)``.
    bandwidth_hz : float or None
        First-order actuator lag ``F' = 2π f_b (F_cmd - F)`` [Hz], > 0.
    damper_bounds : (c_min, c_max), dict or None
        Semi-active actuator: the force of each actuator is what a controllable damper
        with coefficient in [c_min, c_max] N·s/m can give across its strut,
        ``F = -c travel_vel``: the command is clipped to that interval (so the force
        always dissipates).  The car's passive spring and damper stay in parallel.
    anti_windup : float or None
        Back-calculation rate [1/s] for controllers with states: the controller state
        is driven by ``L (F_applied - F_cmd)`` with ``L = rate · pinv(C_c)``, pulling
        the command back to what the actuator delivers (a saturation-aware command).
    """

    lift_off: bool = False
    compression_stop: object = None
    rebound_stop: object = None
    force_limit: object = None
    force_rate_limit: object = None
    bandwidth_hz: float | None = None
    damper_bounds: object = None
    anti_windup: float | None = None

    def __post_init__(self):
        if not isinstance(self.lift_off, bool):
            raise ValueError(f"Limits.lift_off = {self.lift_off!r}: must be True or False")
        for name in _PER_CORNER:
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, dict):
                object.__setattr__(self, name, {str(k): self._one(name, v, k) for k, v in value.items()})
            else:
                object.__setattr__(self, name, self._one(name, value, None))
        for name in ("bandwidth_hz", "anti_windup"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, _number("Limits", name, getattr(self, name), "positive"))
        if self.force_rate_limit is not None and self.bandwidth_hz is None:
            raise ValueError("Limits.force_rate_limit needs an actuator model: give bandwidth_hz "
                             "(the actuator is F' = clip(2π f_b (F_cmd - F), ±rate))")

    @staticmethod
    def _one(name: str, value, corner):
        where = name if corner is None else f"{name}[{corner!r}]"
        if value is None:
            return None
        if name in ("compression_stop", "rebound_stop"):
            if not isinstance(value, Stop):
                raise ValueError(f"Limits.{where} = {value!r}: must be None or a "
                                 "suspctl.nonlinear.Stop(clearance, stiffness, damping)")
            return value
        if name == "damper_bounds":
            return _check_bounds("Limits", value)
        return _number("Limits", where, value, "positive")

    # ------------------------------------------------------------------ use
    @classmethod
    def off(cls) -> Limits:
        """No limit at all: the nonlinear car is the linear car."""
        return cls()

    @property
    def any(self) -> bool:
        """True if any limit is on."""
        return any(getattr(self, f.name) not in (None, False) for f in fields(self)
                   if f.name != "anti_windup")

    def per_corner(self, name: str, corners) -> dict:
        """``{corner: value}`` of a per-corner field for a car with ``corners``.

        Parameters
        ----------
        name : str
            A per-corner field (``"force_limit"``, ``"compression_stop"`` ...).
        corners : iterable of str
            The car's corner suffixes; a dict value must name exactly these.
        """
        value = getattr(self, name)
        corners = tuple(corners)
        if not isinstance(value, dict):
            return {c: value for c in corners}
        if set(value) != set(corners):
            raise ValueError(
                f"Limits.{name} names corners {sorted(value)} but the car has corners "
                f"{list(corners)}; give one value for all corners or a dict with exactly "
                "the car's corners")
        return dict(value)

    def semi_active(self, c_min, c_max=None) -> Limits:
        """These limits with the actuators made controllable dampers: ``(c_min, c_max)``
        [N·s/m] for every corner (or a per-corner dict as ``c_min``).  The clipped
        (semi-active) version of any design is that design under these limits.

        Parameters
        ----------
        c_min : float, (float, float) or dict
            Smallest damping coefficient [N·s/m]; or a ``(c_min, c_max)`` pair or a
            per-corner dict of pairs when ``c_max`` is None.
        c_max : float, optional
            Largest damping coefficient [N·s/m].
        """
        import dataclasses

        bounds = c_min if c_max is None else (c_min, c_max)
        return dataclasses.replace(self, damper_bounds=bounds)

    def saturation_aware(self, rate: float = 50.0) -> Limits:
        """These limits with anti-windup back-calculation at ``rate`` [1/s] (see
        ``anti_windup``): the command of a dynamic controller follows what the
        saturated actuator delivers instead of winding up.

        Parameters
        ----------
        rate : float
            Back-calculation rate [1/s].
        """
        import dataclasses

        return dataclasses.replace(self, anti_windup=rate)

    def describe(self) -> list[str]:
        """The limits as sentences (for a report's assumptions)."""
        out = [("Tyre lift-off: the total tyre force (static + dynamic) is clipped at 0."
                if self.lift_off else "No tyre lift-off (linear tyre, may pull).")]
        for name, label in (("compression_stop", "Compression (bump) stop"),
                            ("rebound_stop", "Rebound stop")):
            v = getattr(self, name)
            if v is None:
                continue
            items = v.items() if isinstance(v, dict) else [("all corners", v)]
            for c, s in items:
                if s is not None:
                    out.append(f"{label} ({c}): {1000 * s.clearance:g} mm clearance from static, "
                               f"{s.stiffness:g} N/m, {s.damping:g} N·s/m.")
        if self.force_limit is not None:
            out.append(f"Actuator force limit: {self.force_limit} N.")
        if self.bandwidth_hz is not None:
            out.append(f"Actuator bandwidth (first-order lag): {self.bandwidth_hz:g} Hz.")
        if self.force_rate_limit is not None:
            out.append(f"Actuator force-rate limit: {self.force_rate_limit} N/s.")
        if self.damper_bounds is not None:
            out.append(f"Semi-active damper bounds (c_min, c_max): {self.damper_bounds} N·s/m.")
        if self.anti_windup is not None:
            out.append(f"Anti-windup back-calculation rate: {self.anti_windup:g} 1/s.")
        return out
