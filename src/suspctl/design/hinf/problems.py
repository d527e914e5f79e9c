"""Standard weighted H-infinity problems on the library's plants (composition only).

:func:`weighted_quarter_car` is the textbook active-suspension benchmark (as in
MATLAB's "Robust control of an active suspension" example): a quarter car driven
by a shaped road, a first-order actuator lag, a weighted actuator command, comfort
and handling (travel) weights blended by ``beta``, and two noisy measurements
(suspension travel and body acceleration).  With the quarter car's 4 states the
generalised plant has 9 (lag 1, road 1, comfort 1, travel 1, command 1).  It is of
the example's kind but does not follow it: its road enters as a velocity through a
10 Hz low-pass (the example: road height times 0.07), its comfort and travel weights
are low-pass filters blended as ``beta`` / ``20 (1 - beta)`` (the example: the
inverses of its comfort and handling targets, blended the other way round, ``beta ->
1`` favouring travel), and its command weight differs.

:func:`active_suspension_benchmark` is the example itself, built from this library's
quarter car (:data:`BENCHMARK_CAR`): road height ``0.07 d1``, actuator
``1/(s/60 + 1)``, command weight ``0.8 (s + 50)/(s + 500)`` per kN, handling target
``0.04 (s/8 + 1)/(s/80 + 1)`` on travel, comfort target ``0.4 (s/0.45 + 1)/(s/150 + 1)``
on body acceleration, weights ``beta / handling`` and ``(1 - beta) / comfort``, sensor
noise 0.01 m on travel and 0.5 m/s² on body acceleration.  Its optimal γ (LMI and the
two-Riccati bisection agree to 1e-6) is 0.9396, 0.6722 and 0.8851 at ``beta`` = 0.01,
0.5 and 0.99 (the example's ``hinfsyn`` prints 0.9410, 0.6724 and 0.8877, its
suboptimal controllers).
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from ...params import QuarterCar
from ...plants import plant as build_plant
from .generalised import GeneralisedPlant, generalised_plant

__all__ = ["WeightedProblem", "weighted_quarter_car", "active_suspension_benchmark",
           "BENCHMARK_CAR"]


@dataclass(frozen=True)
class WeightedProblem:
    """Arguments of :func:`~suspctl.design.hinf_output_feedback` for one problem.

    Call ``hinf_output_feedback(**problem.kwargs())``.

    Attributes
    ----------
    plant : control.StateSpace
        The plant with the shaping filters' states (road and actuator weights).
    disturbances : tuple of str
        Disturbance inputs of ``plant``.
    performance : dict
        ``{signal: weight}``, weights floats or SISO ``control`` systems.
    measurements : tuple of str
        Outputs the controller reads.
    sensor_noise : dict
        ``{measurement: level}`` in the measurement's unit per unit noise.
    controls : tuple of str
        Actuator inputs.
    """

    plant: control.StateSpace
    disturbances: tuple
    performance: dict
    measurements: tuple
    sensor_noise: dict
    controls: tuple

    def kwargs(self) -> dict:
        """Keyword arguments of :func:`~suspctl.design.hinf_output_feedback`."""
        return {"model": self.plant, "disturbances": list(self.disturbances),
                "performance": dict(self.performance), "measurements": list(self.measurements),
                "sensor_noise": dict(self.sensor_noise), "controls": list(self.controls)}

    def generalised(self) -> GeneralisedPlant:
        """The problem's generalised plant (:func:`~suspctl.design.generalised_plant`)."""
        return generalised_plant(self.plant, list(self.disturbances), dict(self.performance),
                                 list(self.controls), measurements=list(self.measurements),
                                 sensor_noise=dict(self.sensor_noise))


def weighted_quarter_car(params, beta: float = 0.5, actuator_bandwidth_hz: float = 60 / (2 * np.pi),
                         road_level: float = 0.05, road_corner_hz: float = 10.0,
                         travel_noise: float = 0.01, acc_noise: float = 0.5) -> WeightedProblem:
    """The weighted quarter-car benchmark.

    Parameters
    ----------
    params : QuarterCar
        The quarter car (SI units).
    beta : float
        Comfort (``beta -> 1``) versus handling/travel (``beta -> 0``) blend, in (0, 1).
    actuator_bandwidth_hz : float
        Corner of the actuator lag ``force = force_cmd / (s/ω_a + 1)`` [Hz] (60 rad/s).
    road_level : float
        Road-velocity weight [m/s per unit disturbance]: ``road_vel = road_level /
        (s/ω_r + 1) · road_w``.
    road_corner_hz : float
        Corner of the road shaping filter [Hz].
    travel_noise, acc_noise : float
        Sensor noise levels [m and m/s² per unit noise] of the two measurements.

    Returns
    -------
    WeightedProblem
        Disturbance ``road_w``, control ``force_cmd`` [N], performance
        ``heave_acc`` (comfort, low-pass 8 Hz), ``travel`` (handling, low-pass 2 Hz) and
        ``force_cmd`` (high-pass command weight, ``1e-3 → 1e-1`` above ~10 Hz),
        measurements ``travel`` and ``heave_acc``.
    """
    if not 0.0 < beta < 1.0:
        raise ValueError(f"beta = {beta!r}: the comfort/handling blend must be in (0, 1)")
    s = control.tf("s")
    car = build_plant(params, road="velocity")
    wa = 2 * np.pi * actuator_bandwidth_hz
    wr = 2 * np.pi * road_corner_hz
    actuator = control.ss(1 / (s / wa + 1))
    actuator = control.ss(actuator.A, actuator.B, actuator.C, actuator.D,
                          inputs=["force_cmd"], outputs=["force"], name="actuator")
    road = control.ss(road_level / (s / wr + 1))
    road = control.ss(road.A, road.B, road.C, road.D, inputs=["road_w"],
                      outputs=["road_vel"], name="road_weight")
    car = control.ss(car.A, car.B, car.C, car.D, inputs=car.input_labels,
                     outputs=car.output_labels, states=car.state_labels, name="car")
    outputs = list(car.output_labels) + ["force"]
    sys = control.interconnect([car, actuator, road], inputs=["road_w", "force_cmd"],
                               outputs=outputs, name="weighted_quarter_car")
    comfort = beta * 1.0 / (s / (2 * np.pi * 8.0) + 1)
    handling = (1 - beta) * 20.0 / (s / (2 * np.pi * 2.0) + 1)
    command = 1e-3 * (s / (2 * np.pi * 1.0) + 1) / (s / (2 * np.pi * 100.0) + 1)
    return WeightedProblem(plant=sys, disturbances=("road_w",),
                           performance={"heave_acc": comfort, "travel": handling,
                                        "force_cmd": command},
                           measurements=("travel", "heave_acc"),
                           sensor_noise={"travel": travel_noise, "heave_acc": acc_noise},
                           controls=("force_cmd",))


BENCHMARK_CAR = QuarterCar(sprung_mass=300.0, unsprung_mass=60.0, spring_stiffness=16_000.0,
                           damping=1_000.0, tyre_stiffness=190_000.0)
"""The quarter car of MATLAB's "Robust Control of an Active Suspension" example
(body 300 kg, wheel 60 kg, 16 kN/m, 1000 N·s/m, tyre 190 kN/m)."""


def active_suspension_benchmark(beta: float, params: QuarterCar = BENCHMARK_CAR
                                ) -> WeightedProblem:
    """MATLAB's "Robust Control of an Active Suspension" problem (nominal actuator),
    built from this library's quarter car (see the module docstring).

    Parameters
    ----------
    beta : float
        Handling (``beta -> 1``, travel) versus comfort (``beta -> 0``, body
        acceleration) blend, in (0, 1), as in the example.
    params : QuarterCar
        The quarter car (default :data:`BENCHMARK_CAR`, the example's).

    Returns
    -------
    WeightedProblem
        Disturbance ``d1`` (road height ``0.07 d1`` [m]), control ``force_cmd`` [N]
        (the actuator lag's input), performance ``force_cmd``, ``heave_acc`` and
        ``travel`` with the example's weights (the command weight per N, the example's
        per kN divided by 1000, so γ is the example's), measurements ``travel`` and
        ``heave_acc``.
    """
    if not 0.0 < beta < 1.0:
        raise ValueError(f"beta = {beta!r}: the handling/comfort blend must be in (0, 1)")
    s = control.tf("s")
    car = build_plant(params, road="displacement")
    car = control.ss(car.A, car.B, car.C, car.D, inputs=car.input_labels,
                     outputs=car.output_labels, states=car.state_labels, name="car")
    lag = control.ss(1 / (s / 60.0 + 1))
    actuator = control.ss(lag.A, lag.B, lag.C, lag.D, inputs=["force_cmd"],
                          outputs=["force"], name="actuator")
    road = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[0.07]],
                      inputs=["d1"], outputs=["road"], name="road_weight")
    sys = control.interconnect([car, actuator, road], inputs=["d1", "force_cmd"],
                               outputs=list(car.output_labels), name="active_suspension")
    handling = 0.04 * (s / 8 + 1) / (s / 80 + 1)
    comfort = 0.4 * (s / 0.45 + 1) / (s / 150 + 1)
    return WeightedProblem(plant=sys, disturbances=("d1",),
                           performance={"force_cmd": 0.8e-3 * (s + 50) / (s + 500),
                                        "heave_acc": (1 - beta) / comfort,
                                        "travel": beta / handling},
                           measurements=("travel", "heave_acc"),
                           sensor_noise={"travel": 0.01, "heave_acc": 0.5},
                           controls=("force_cmd",))
