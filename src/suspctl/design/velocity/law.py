"""Per-corner velocity feedback, the one law behind the ideal skyhook and groundhook.

The law is ``force_<c> = gain_c * v_<c>``, with the body velocity above each corner
(skyhook) or each wheel's velocity (groundhook).
"""

from __future__ import annotations

import time

import numpy as np

from ...docstrings import fill_doc
from ...errors import unknown
from ...model import as_plant
from ...signals import corner_of, signal_name
from ..result import DesignResult, finish, static_controller

__all__ = ["actuator_inputs", "body_velocity_sensor", "corner_sensor",
           "corner_velocity_feedback", "wheel_velocity_sensor"]


def actuator_inputs(plant) -> list[str]:
    """The plant's actuator force inputs (``force`` / ``force_<c>``), in input order.

    Parameters
    ----------
    plant : control.StateSpace
        Plant with named inputs.

    Returns
    -------
    list of str
    """
    return [n for n in plant.input_labels if n.startswith("force")]


def corner_sensor(force: str, base: str, quarter: str | None = None) -> str:
    """The signal ``base`` of an actuator's corner: ``<base>_<c>`` for ``force_<c>``.

    Parameters
    ----------
    force : str
        Actuator input name (``force`` or ``force_<c>``).
    base : str
        Signal kind at a corner, e.g. ``"wheel_vel"``, ``"body_vel"``.
    quarter : str, optional
        The signal's name on the quarter car (corner ``""``) if not ``base`` itself,
        e.g. ``"heave_vel"`` for the body velocity.

    Returns
    -------
    str
    """
    corner = corner_of(force)
    return signal_name(base, corner) if corner or quarter is None else quarter


_of_actuator = fill_doc(force="""
    Parameters
    ----------
    force : str
        Actuator input name (``force`` or ``force_<c>``).

    Returns
    -------
    str
    """)


@_of_actuator
def body_velocity_sensor(force: str) -> str:
    """Body velocity signal [m/s] above an actuator (``heave_vel`` for the quarter car).

    {force}
    """
    return corner_sensor(force, "body_vel", quarter="heave_vel")


@_of_actuator
def wheel_velocity_sensor(force: str) -> str:
    """Wheel velocity signal [m/s] below an actuator (``wheel_vel`` for the quarter car).

    {force}
    """
    return corner_sensor(force, "wheel_vel")


def corner_velocity_feedback(model, coefficient, sensor_of, sign: float, key: str,
                             law: str, name: str, missing_message: str | None = None
                             ) -> DesignResult:
    """``force_<c> = sign * coefficient_c * sensor_of(force_<c>)`` on every actuator.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, or a bare plant with the sensors' outputs.
    coefficient : float or dict
        Damping coefficient [N·s/m], one for all corners or ``{force_name: c}``; each
        finite and >= 0.
    sensor_of : callable
        ``force name -> velocity output name`` (m/s) fed back to that actuator.
    sign : float
        ``+1`` or ``-1``: the direction of the force per unit velocity.
    key : str
        Name of the coefficient in messages and gains (``gains[f"{key}_<force>"]``).
    law : str
        The law in words (``info["law"]``).
    name : str
        The design's name.
    missing_message : str, optional
        If given, sensors the plant does not output raise a ``ValueError`` with this
        message (``{missing}`` in it becomes the list of them).

    Returns
    -------
    DesignResult
        ``gains = {f"{key}_<force>": c}`` [N·s/m]; ``info["law"] = law``.

    Raises
    ------
    ValueError
        A coefficient is negative or not finite, or (with ``missing_message``) a sensor
        is not a plant output.
    UnknownNameError
        ``coefficient`` is a dict whose keys are not exactly the plant's actuators.
    """
    start = time.perf_counter()
    plant = as_plant(model)
    actuators = actuator_inputs(plant)
    if isinstance(coefficient, dict):
        for a in sorted(set(coefficient) ^ set(actuators)):
            kind = ("actuator of the plant" if a in coefficient
                    else "actuator (a coefficient for it is missing; the dict needs every one)")
            raise unknown(f"{kind} in {key}", a, actuators)
    coeff = {a: float(coefficient[a] if isinstance(coefficient, dict) else coefficient)
             for a in actuators}
    for a, c in coeff.items():
        if not (np.isfinite(c) and c >= 0):
            raise ValueError(f"{key}[{a!r}] = {c!r}: must be finite and >= 0 [N·s/m]")
    sensors = [sensor_of(a) for a in actuators]
    missing = [s for s in sensors if s not in plant.output_labels]
    if missing and missing_message is not None:
        raise ValueError(missing_message.format(missing=missing))
    K = sign * np.diag([coeff[a] for a in actuators])
    controller = static_controller(K, sensors, actuators, name=name)
    return finish(name, plant, controller, {f"{key}_{a}": c for a, c in coeff.items()},
                  {"law": law}, start=start)
