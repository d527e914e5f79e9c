"""Groundhook damping: a damper from each wheel to the ground, for road holding.

Each actuator pushes against the absolute vertical velocity of its wheel,
``F_wheel = -c_gnd v_wheel``.  With ``force_<c>`` pushing the body up and the wheel down, the command is
``force_<c> = +c_gnd wheel_vel_<c>``.  The clipped (semi-active) version is this design
on the nonlinear car with damper bounds (:mod:`suspctl.nonlinear`)."""

from __future__ import annotations

from ..result import DesignResult
from .law import corner_velocity_feedback, wheel_velocity_sensor

__all__ = ["groundhook_design", "wheel_velocity_sensor"]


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
    return corner_velocity_feedback(
        model, c_ground, wheel_velocity_sensor, +1.0, "c_ground",
        "F_c = +c_gnd * wheel velocity of corner c (ideal, active)", name,
        missing_message="groundhook needs the wheel velocities {missing}, which the plant "
                        "does not output (a beam axle has no independent wheels)")
