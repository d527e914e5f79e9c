"""Groundhook damping: each actuator pushes against the absolute vertical velocity of
its wheel, ``F_wheel = -c_gnd v_wheel`` -- a damper from the wheel to the ground, for
road holding.  With ``force_<c>`` pushing the body up and the wheel down, the command
is ``force_<c> = +c_gnd wheel_vel_<c>``.  The clipped (semi-active) version is this
design on the nonlinear car with damper bounds (:mod:`suspctl.nonlinear`)."""

from __future__ import annotations

import time

import numpy as np

from ..model import as_plant
from .result import DesignResult, finish, static_controller

__all__ = ["groundhook_design", "wheel_velocity_sensor"]


def wheel_velocity_sensor(force: str) -> str:
    """Wheel velocity signal below an actuator (``wheel_vel`` for the quarter car).

    Parameters
    ----------
    force : str
        Actuator input name (``force`` or ``force_<c>``).

    Returns
    -------
    str
    """
    return "wheel_vel" if force == "force" else "wheel_vel_" + force[len("force_"):]


def groundhook_design(model, c_ground: float | dict,
                      name: str = "groundhook") -> DesignResult:
    """Ideal groundhook on every corner of a car with independent wheels.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, or a bare plant; needs ``wheel_vel`` / ``wheel_vel_<c>`` outputs (not
        a beam axle).
    c_ground : float or dict
        Groundhook coefficient [N·s/m], one for all corners or ``{force_name: c}``.
    name : str
        The design's name.

    Returns
    -------
    DesignResult
        ``gains = {"c_ground_<force>": c}`` [N·s/m]; ``info["law"]`` states the law.
    """
    start = time.perf_counter()
    plant = as_plant(model)
    actuators = [n for n in plant.input_labels if n.startswith("force")]
    coeff = {a: float(c_ground[a] if isinstance(c_ground, dict) else c_ground) for a in actuators}
    for a, c in coeff.items():
        if not (np.isfinite(c) and c >= 0):
            raise ValueError(f"c_ground[{a!r}] = {c!r}: must be finite and >= 0 [N·s/m]")
    sensors = [wheel_velocity_sensor(a) for a in actuators]
    missing = [s for s in sensors if s not in plant.output_labels]
    if missing:
        raise ValueError(f"groundhook needs the wheel velocities {missing}, which the plant "
                         "does not output (a beam axle has no independent wheels)")
    K = np.diag([coeff[a] for a in actuators])
    controller = static_controller(K, sensors, actuators, name=name)
    return finish(name, plant, controller, {f"c_ground_{a}": c for a, c in coeff.items()},
                  {"law": "F_c = +c_gnd * wheel velocity of corner c (ideal, active)"},
                  start=start)
