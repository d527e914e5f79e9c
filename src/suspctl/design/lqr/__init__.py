"""LQR with weights on physical outputs, by one Riccati design.

The package also exports the road-input helpers the preview, MPC and H-infinity designs
share.
"""
from .riccati import (
    lqr_design,
    lqr_weights,
    road_dc_gain,
    road_displacement_inputs,
    road_invariant_sensors,
    static_road_followers,
)

__all__ = [
    "lqr_weights",
    "lqr_design",
    "road_invariant_sensors",
    "road_displacement_inputs",
    "road_dc_gain",
    "static_road_followers",
]
