"""H∞ output feedback on the same measured sensors as :func:`estimated_design`.

The two ways to an implementable controller (an observer in front of a state feedback,
or a dynamic controller synthesised on the measurements) can then be compared.

:func:`hinf_on_sensors` adds the sensors' outputs to the plant
(:func:`~suspctl.implement.sensors.with_sensor_outputs`) and calls
:func:`suspctl.design.hinf_output_feedback` with every sensor measured through a noise
channel of its noise density (unit/√Hz, taken as the unit per unit noise of the
channel).
"""

from __future__ import annotations

from ..design.hinf.output_feedback import hinf_output_feedback
from ..model import as_plant
from .sensors import sensors_of, with_sensor_outputs

__all__ = ["hinf_on_sensors"]


def hinf_on_sensors(model, sensors, disturbances, performance: dict, noise=None,
                    name: str = "hinf_of_sensors", **options):
    """H∞ output feedback reading measured sensors.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car.
    sensors : iterable of str
        Sensor names (:mod:`~suspctl.implement.sensors`).
    disturbances : list of str
        Disturbance inputs (e.g. ``["road_vel"]``).
    performance : dict
        ``{signal: weight}`` as :func:`~suspctl.design.hinf_output_feedback` takes it.
    noise : float or dict, optional
        Noise densities (:func:`~suspctl.implement.sensors.noise_densities`).
    name : str
        The design's name.
    **options
        Further options of :func:`~suspctl.design.hinf_output_feedback`
        (``refine``, ``tol`` ...).

    Returns
    -------
    HinfDesign
        Its controller's inputs are the sensors; ``info["sensors"]`` lists them with
        their units and noise.
    """
    plant = as_plant(model)
    measured = sensors_of(plant, sensors, noise)
    p = with_sensor_outputs(plant, [s.name for s in measured])
    d = hinf_output_feedback(p, disturbances, performance,
                             measurements=[s.name for s in measured],
                             sensor_noise={s.name: s.noise_density for s in measured},
                             name=name, **options)
    d.info["sensors"] = [{"name": s.name, "unit": s.unit, "noise_density": s.noise_density}
                         for s in measured]
    return d
