"""Velocity-feedback laws: the ideal and clipped skyhook and the groundhook.

Both are ``force_<c> = gain_c * v_<c>`` by one shared law (:mod:`.law`).
"""
from .groundhook import (
    groundhook_design,
    wheel_velocity_sensor,
)
from .law import (
    actuator_inputs,
    corner_sensor,
    corner_velocity_feedback,
)
from .skyhook import (
    SemiActiveSkyhook,
    body_velocity_sensor,
    clipped_skyhook,
    skyhook_design,
)

__all__ = [
    "skyhook_design",
    "SemiActiveSkyhook",
    "clipped_skyhook",
    "body_velocity_sensor",
    "groundhook_design",
    "wheel_velocity_sensor",
    "actuator_inputs",
    "corner_sensor",
    "corner_velocity_feedback",
]
