"""The road as the nonlinear integrator drives the car with it.

It gives the samples per step and the corners inside a step.

The road as it is: a road profile names its corners (:meth:`Profile.breaks
<suspctl.roads.Profile.breaks>`: the ends of a bump, a step's edge, a triangle's
crests), and a step with a corner inside is integrated exactly in segments between
them (the same discretisation at each segment's length), the road linear within each
segment; a corner on a sample keeps the road's two sides there, so a step is applied at
the step (not as a one-sample ramp ending at it).  A step's Dirac road velocity moves
the wheel through tyre damping; with lift-off a tyre cannot pull, so a step down's pull
is undone (the wheel leaves with its velocity).  Sampled roads (dict or array) are
linear between their samples.
"""

from __future__ import annotations

import numpy as np

from ..errors import unknown
from ..roads import Profile, road_inputs
from .system import NonlinearSystem

__all__ = ["road_samples", "road_breaks"]


def road_samples(sysm: NonlinearSystem, road, t, speed, wheelbase, right, delay=None) -> np.ndarray:
    """The road inputs of ``sysm`` sampled at ``t``: an array (n_road, T) in the unit of
    each road input (m or m/s), checked finite.

    Parameters
    ----------
    sysm : NonlinearSystem
        The assembled car; its ``road_inputs`` fix the rows.
    road : Profile, dict or array
        A road profile, ``{road_input: samples}`` (missing inputs are zero) or samples
        (n_road, T).
    t : numpy.ndarray
        Sample times [s].
    speed : float or None
        Forward speed [m/s] that maps a profile onto time.
    wheelbase : float or None
        Front-to-rear axle distance [m] (rear wheels see the road later).
    right : str or Profile
        The right track: ``"same"`` as the left or its own profile.
    delay : float, optional
        Front-to-rear delay [s], instead of ``wheelbase / speed``.
    """
    names = list(sysm.road_inputs)
    if isinstance(road, Profile):
        sig = road_inputs(names, t, road, speed=speed, wheelbase=wheelbase, right=right,
                          delay=delay)
        R = np.array([sig[n] for n in names], dtype=float)
    elif isinstance(road, dict):
        R = np.zeros((len(names), t.size))
        for k, v in road.items():
            if k not in names:
                raise unknown("road input", k, names)
            R[names.index(k)] = np.broadcast_to(np.asarray(v, dtype=float), t.shape)
    else:
        R = np.asarray(road, dtype=float)
        if R.ndim == 1 and len(names) == 1:
            R = R[None]
        if R.shape != (len(names), t.size):
            raise ValueError(f"road samples must have shape ({len(names)}, {t.size}) for "
                             f"inputs {names}, got {R.shape}")
    bad = ~np.isfinite(R)
    if bad.any():
        i, k = np.argwhere(bad)[0]
        raise ValueError(f"the road is not finite: {names[i]} = {R[i, k]} at t = {t[k]:.6g} s; "
                         "give finite road heights")
    return R


def road_breaks(sysm: NonlinearSystem, road, t, speed, wheelbase, right, delay=None) -> tuple:
    """Where a road profile is not smooth under some wheel, in time: ``(times,
    left, right)`` -- the sorted break times [s] in ``[t0, t_end]`` (the ends of a
    bump, the edges of a step, the corners of a triangle, each wheel at its own delay)
    and the road inputs just before and just after each, (n_road, n_breaks).  Empty for
    sampled roads (dict or array: their samples are all that is known).

    Parameters
    ----------
    sysm : NonlinearSystem
        The assembled car; its ``road_inputs`` fix the rows.
    road : Profile, dict or array
        The road, as for :func:`road_samples`.
    t : numpy.ndarray
        Sample times [s].
    speed, wheelbase, right, delay
        How the profile maps onto time, as in :func:`suspctl.roads.road_inputs`.
    """
    names = list(sysm.road_inputs)
    empty = (np.zeros(0), np.zeros((len(names), 0)), np.zeros((len(names), 0)))
    if not isinstance(road, Profile):
        return empty
    t0, t1 = float(t[0]), float(t[-1])
    # the times of every wheel's breaks: road_inputs maps one time grid for all wheels,
    # so the break times of each wheel are found from its own profile and delay
    probe = road_inputs(names, np.array([t0]), road, speed=speed, wheelbase=wheelbase,
                        right=right, delay=delay)
    del probe  # validates the mapping (speed, wheelbase) as road_samples does
    from ..roads import Flat, rear_delay
    from ..signals import REAR_CORNERS, RIGHT_CORNERS, corner_of

    if delay is None:
        rear = any(corner_of(n) in REAR_CORNERS for n in names)
        delay = rear_delay(wheelbase, speed) if rear else 0.0
    tracks = {"left": road, "right": road if right == "same" else
              (Flat(domain=road.domain) if right is None else right)}
    times = []
    for n in names:
        c = corner_of(n)
        prof = tracks["right" if c in RIGHT_CORNERS else "left"]
        d = delay if c in REAR_CORNERS else 0.0
        k = float(speed) if prof.domain == "space" else 1.0
        b = np.asarray(prof.breaks(k * (t0 - d), k * (t1 - d)), dtype=float)
        times.append(b / k + d)
    tb = np.unique(np.concatenate(times)) if times else np.zeros(0)
    tb = tb[(tb >= t0) & (tb <= t1)]
    if tb.size == 0:
        return empty
    eta = 1e-9 * max(1.0, t1 - t0) * np.ones_like(tb)

    def at(times):
        sig = road_inputs(names, times, road, speed=speed, wheelbase=wheelbase, right=right,
                          delay=delay)
        return np.array([sig[n] for n in names], dtype=float)

    left, right_v, value = at(tb - eta), at(tb + eta), at(tb)
    # a jump (a step's edge; a velocity road's corner) keeps its two sides: across it
    # the difference does not shrink with the distance; elsewhere the road is
    # continuous and both sides are its value there
    wide = at(tb + 2 * eta) - at(tb - 2 * eta)
    narrow = right_v - left
    jump = (narrow != 0) & (np.abs(wide - narrow) < 0.5 * np.abs(narrow))
    left = np.where(jump, left, value)
    right_v = np.where(jump, right_v, value)
    return tb, left, right_v
