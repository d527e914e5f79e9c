"""Stationary RMS of linear systems on random roads, and exact RMS over a bump.

The stationary covariance and RMS come from the Lyapunov equation, the exact RMS over a
bump from Van Loan's method.

For white-noise inputs ``w`` with two-sided intensity ``W`` (``E[w(t) w(s)^T] = W δ(t-s)``)
the stationary state covariance of ``x' = A x + B w`` solves

    A P + P A^T + B W B^T = 0,

and the output covariance is ``C P C^T`` (outputs with direct feedthrough of white
noise have infinite variance and are rejected).  This is the H2 route: exact, and for a
population of designs one batched linear solve instead of a long simulation each.

An ISO 8608 road of waviness 2 has a road *velocity* that is white: its one-sided PSD
at vehicle speed v is ``G_v = 4π² Gd(n0) n0² v`` [(m/s)²/Hz] for all frequencies, so
velocity-input plants (``road_vel_<c>``) take it directly
(:func:`iso8608_velocity_intensity`).  Front/rear wheels see the same road delayed by
wheelbase / speed; :func:`iso8608_rms` models that delay with a Padé approximant.
"""

from .bump import bump_energy
from .iso8608 import (
    ISO8608_CUT_ON,
    delay_rear_inputs,
    iso8608_rms,
    iso8608_sources,
    iso8608_velocity_intensity,
    road_height_filter,
)
from .lyapunov import lyapunov_covariance, white_noise_rms

__all__ = [
    "bump_energy",
    "delay_rear_inputs",
    "iso8608_rms",
    "iso8608_sources",
    "road_height_filter",
    "ISO8608_CUT_ON",
    "iso8608_velocity_intensity",
    "lyapunov_covariance",
    "white_noise_rms",
]
