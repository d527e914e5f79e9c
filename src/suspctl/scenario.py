"""A test drive: a road profile driven for a while at a speed (one definition).

A :class:`Scenario` is what specs (:mod:`suspctl.specs`) simulate a closed loop on and
what :func:`suspctl.design.optimise_passive` evaluates a population of cars on.  With
``limits`` it runs on the nonlinear car (tyre lift-off, travel stops).
:func:`TimeRoad` and :func:`NonlinearRoad` build the same class with the profile first
(the argument order of the passive-design objectives).
"""

from __future__ import annotations

from dataclasses import dataclass

import control

from .roads import Profile

__all__ = ["Scenario", "TimeRoad", "NonlinearRoad", "FORMS"]

#: Plant road-input forms: displacement ``road_<c>`` [m] or velocity ``road_vel_<c>`` [m/s].
FORMS = ("displacement", "velocity")


@dataclass(frozen=True)
class Scenario:
    """A road profile driven for ``duration`` seconds.

    Attributes
    ----------
    name : str
        Shown in spec rows and reports.
    road : Profile
        The road profile (under the left wheels, or every wheel of a single track).
    duration : float
        Simulated time [s].
    dt : float
        Sample time [s].
    speed : float, optional
        Vehicle speed [m/s], for space profiles and the rear delay.
    wheelbase : float, optional
        Front-to-rear axle distance [m], for plants with rear wheels.
    right : Profile, "same" or None
        Right track (see :func:`suspctl.roads.road_inputs`).
    delay : float, optional
        Rear delay override [s] (0: every axle at once).
    window : tuple of float, optional
        ``(t_start, t_end)`` [s] over which :func:`suspctl.design.optimise_passive`
        takes RMS and peak values (default: the whole run).
    form : {"displacement", "velocity"}
        Road-input form of the plants :func:`suspctl.design.optimise_passive` builds
        for this scenario.
    limits : suspctl.nonlinear.Limits, optional
        Travel stops and tyre lift-off: the scenario runs on the nonlinear car
        (:func:`suspctl.nonlinear.simulate_batch`); None for the linear plant.
    """

    name: str
    road: Profile
    duration: float = 5.0
    dt: float = 1e-3
    speed: float | None = None
    wheelbase: float | None = None
    right: object = "same"
    delay: float | None = None
    window: tuple | None = None
    form: str = "displacement"
    limits: object = None

    def __post_init__(self):
        if not isinstance(self.road, Profile):
            raise TypeError(f"Scenario.road must be a suspctl.roads.Profile, got "
                            f"{type(self.road).__name__}")
        if self.form not in FORMS:
            raise ValueError(f"Scenario.form = {self.form!r}: must be 'displacement' or "
                             "'velocity'")

    @property
    def nonlinear(self) -> bool:
        """True when the scenario runs on the nonlinear car (``limits`` given)."""
        return self.limits is not None

    def road_kwargs(self) -> dict:
        """The keyword arguments of :func:`suspctl.roads.road_inputs` (and
        :func:`suspctl.simulate`) that place the profile under the wheels."""
        return {"speed": self.speed, "wheelbase": self.wheelbase, "right": self.right,
                "delay": self.delay}

    def run(self, system: control.StateSpace):
        """Simulate a linear system (a closed loop) on this scenario.

        Parameters
        ----------
        system : control.StateSpace
            With road inputs ``road_<c>`` or ``road_vel_<c>``.

        Returns
        -------
        suspctl.sim.Response
        """
        from .sim import simulate, time_vector

        if self.nonlinear:
            raise ValueError(f"scenario {self.name!r} has travel limits (the nonlinear car); "
                             "run it with suspctl.nonlinear, not on a linear system")
        return simulate(system, self.road, time_vector(self.duration, self.dt),
                        **self.road_kwargs())


def TimeRoad(profile: Profile, duration: float, dt: float = 1e-3, speed: float | None = None,
             wheelbase: float | None = None, right: object = "same",
             window: tuple | None = None, road: str = "displacement") -> Scenario:
    """A linear-plant :class:`Scenario` with the profile first (passive-design
    objectives: RMS or peak over a simulated road).

    Parameters
    ----------
    profile : Profile
        The road profile.
    duration : float
        Simulated time [s].
    dt : float
        Sample time [s].
    speed : float, optional
        Vehicle speed [m/s].
    wheelbase : float, optional
        Front-to-rear axle distance [m].
    right : Profile, "same" or None
        Right track.
    window : tuple of float, optional
        ``(t_start, t_end)`` [s] of the metrics.
    road : {"displacement", "velocity"}
        Road-input form of the plants (``Scenario.form``).

    Returns
    -------
    Scenario
    """
    return Scenario(type(profile).__name__, profile, duration=duration, dt=dt, speed=speed,
                    wheelbase=wheelbase, right=right, window=window, form=road)


def NonlinearRoad(profile: Profile, duration: float, limits, dt: float = 1e-3,
                  speed: float | None = None, wheelbase: float | None = None,
                  right: object = "same", window: tuple | None = None) -> Scenario:
    """A :class:`Scenario` on the nonlinear car (:func:`suspctl.nonlinear.simulate_batch`):
    tyre lift-off, travel stops (``limits``), the whole population in one batch.
    Objectives on it may be plant outputs or ``tyre_force_total``, ``stop_force`` ...

    Parameters
    ----------
    limits : suspctl.nonlinear.Limits
        Travel stops and tyre contact model.
    profile, duration, dt, speed, wheelbase, right, window
        As :func:`TimeRoad`.

    Returns
    -------
    Scenario
    """
    if limits is None:
        raise ValueError("NonlinearRoad needs limits (suspctl.nonlinear.Limits); without "
                         "them use TimeRoad")
    return Scenario(type(profile).__name__, profile, duration=duration, dt=dt, speed=speed,
                    wheelbase=wheelbase, right=right, window=window, limits=limits)
