"""Road profiles and their mapping onto a plant's road inputs.

A profile is a height [m] as a function of distance along the road [m]
(``domain="space"``, driven at a vehicle speed) or of time [s] (``domain="time"``,
e.g. a shaker-rig signal).  :func:`road_inputs` samples a profile at the times of a
simulation for every road input of a plant -- rear wheels see it ``wheelbase / speed``
later, the right track may be the same profile, an independent one, or flat -- and in
velocity form when the plant takes ``road_vel_<c>`` inputs.

Profiles: :class:`Step`, :class:`HalfSineBump`, :class:`CosineBump`, :class:`CubicStepBump`
(the ADAMS ``STEP`` bump of study 004), :class:`Sine`, :class:`PulseTrain`,
:class:`Square`, :class:`Triangle`, :class:`GaussianPulse` and :class:`ISO8608` random
roads (classes A-H).  Heights, lengths and speeds are validated from each field's
metadata (unit and rule, as :mod:`suspctl.params`): a bad value raises ``ValueError``
naming it.

Modules: :mod:`.profile` (the base class), :mod:`.deterministic` (steps, bumps,
pulses), :mod:`.periodic` (waves), :mod:`.iso8608` (random roads), :mod:`.inputs` (a
profile under every wheel, rear delay), :mod:`.speed` (km/h, validated speeds).
"""

from . import deterministic, inputs, iso8608, periodic, profile, speed
from .deterministic import *  # noqa: F403 -- each module lists its names once
from .inputs import *  # noqa: F403
from .iso8608 import *  # noqa: F403
from .periodic import *  # noqa: F403
from .profile import *  # noqa: F403
from .speed import *  # noqa: F403

__all__ = [
    *speed.__all__,
    *profile.__all__,
    *deterministic.__all__,
    *periodic.__all__,
    *iso8608.__all__,
    *inputs.__all__,
]
