"""A profile under every wheel: sampling a road for each road input of a plant.

Rear wheels see the front track ``wheelbase / speed`` later; the right track may be
the same profile, an independent one, or flat; velocity-input plants
(``road_vel_<c>``) get the road's vertical velocity.
"""

from __future__ import annotations

import math

import numpy as np

from ..signals import REAR_CORNERS, RIGHT_CORNERS, corner_of, is_velocity_road, road_inputs_of
from .deterministic import Flat
from .profile import Profile
from .speed import positive, vehicle_speed

__all__ = ["road_inputs", "rear_delay"]


def rear_delay(wheelbase: float, speed: float) -> float:
    """Time for the rear axle to reach where the front axle was [s].

    Parameters
    ----------
    wheelbase : float
        Front-to-rear axle distance [m].
    speed : float
        Vehicle speed [m/s].

    Returns
    -------
    float
        ``wheelbase / speed`` [s].
    """
    return positive("wheelbase [m]", wheelbase) / positive("speed [m/s]", speed)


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
    road_names = road_inputs_of(names)
    if not road_names:
        raise ValueError(f"the plant has no road inputs (inputs: {names})")
    if not isinstance(left, Profile):
        raise TypeError(f"left must be a suspctl.roads.Profile, got {type(left).__name__}")
    if speed is not None:
        speed = vehicle_speed(speed)
    has_rear = any(corner_of(n) in REAR_CORNERS for n in road_names)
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
        velocity = is_velocity_road(n)
        c = corner_of(n)
        profile = right_profile if c in RIGHT_CORNERS else left
        if velocity and not profile.smooth:
            raise ValueError(
                f"{type(profile).__name__} has no finite slope, so it cannot drive the "
                f"velocity input {n!r}; use a displacement-input plant or a smooth profile"
            )
        d = delay if c in REAR_CORNERS else 0.0
        out[n] = _sample(profile, t, speed, d, velocity)
    return out


def _input_names(inputs) -> list[str]:
    if hasattr(inputs, "input_labels"):
        return list(inputs.input_labels)
    if hasattr(inputs, "inputs") and not isinstance(inputs, (list, tuple)):
        return list(inputs.inputs)
    return list(inputs)
