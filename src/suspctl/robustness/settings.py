"""What a robustness analysis computes and on which roads: :class:`Analysis`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidRangeError, unknown
from ..roads import HalfSineBump, Profile
from ..uncertain import (
    UncertainCar,
)
from .batch import (
    COHERENCE_MODELS,
    Coherence,
    RoadFilter,
)

__all__ = ["Analysis", "BUMP_SIDES"]


from .requirements import GROUPS

#: Sides a bump can be under (:attr:`Analysis.bump_side`).
BUMP_SIDES = ("both", "left", "right")


@dataclass(frozen=True)
class Analysis:
    """What :func:`analyse` computes, and on which roads.

    Attributes
    ----------
    groups : tuple of str
        Metric groups (:data:`GROUPS`); ``"stability"`` is always computed.
    road_filter : RoadFilter
        The random road of the RMS metrics.
    bump : Profile
        The stated road of the peak metrics (default: half-sine bump 0.05 m high and
        2 m long starting 1 m ahead), at each sample's speed.
    duration, dt : float
        Simulation window and step of the peak metrics [s].
    performance : dict or None
        Weighted performance outputs of ``gamma`` (``{"heave_acc": 1.0, "force": 1e-4}``);
        default: the design's own H-infinity weights, or ``{"heave_acc": 1.0}``.
    bump_side : {"both", "left", "right"}
        Wheels the bump is under: every wheel, or one side only (left: the corners
        that are not right ones, ``fl``, ``rl``, ``left``; right: ``fr``, ``rr``,
        ``right``).
    speed : float or None
        Speed of this analysis' roads [m/s] (a scenario's own speed); None: each
        sample's speed (the car's ``"speed"`` range or nominal speed).
    coherence : Coherence
        How the random roads of the left and right tracks are related
        (:class:`~suspctl.robustness.batch.Coherence`; default one identical track).
    name : str
        The scenario's name in reports (default ``""``).
    """

    groups: tuple = ("stability", "rms", "peak", "hinf")
    road_filter: RoadFilter = field(default_factory=RoadFilter)
    bump: Profile = field(default_factory=lambda: HalfSineBump(0.05, 2.0, at=1.0))
    duration: float = 3.0
    dt: float = 0.002
    performance: dict | None = None
    bump_side: str = "both"
    speed: float | None = None
    coherence: Coherence = field(default_factory=Coherence)
    name: str = ""

    def __post_init__(self):
        groups = tuple(self.groups)
        for g in groups:
            if g not in GROUPS:
                raise unknown("metric group", g, GROUPS)
        if "stability" not in groups:
            groups = ("stability",) + groups
        object.__setattr__(self, "groups", groups)
        for label in ("duration", "dt"):
            v = getattr(self, label)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"Analysis.{label} = {v!r}: must be > 0 [s]")
        if self.bump_side not in BUMP_SIDES:
            raise unknown("bump side", self.bump_side, BUMP_SIDES)
        if self.speed is not None and not (math.isfinite(self.speed) and self.speed > 0):
            raise InvalidRangeError(f"Analysis.speed = {self.speed!r}: must be > 0 [m/s]")
        if isinstance(self.coherence, str):
            object.__setattr__(self, "coherence", Coherence(self.coherence))
        if not isinstance(self.coherence, Coherence):
            raise TypeError("Analysis.coherence must be a suspctl.robustness.Coherence or "
                            f"one of {list(COHERENCE_MODELS)}, got {self.coherence!r}")

    def speeds(self, car: UncertainCar, values) -> np.ndarray:
        """Speed of each sample row on this analysis' roads [m/s].

        Parameters
        ----------
        car : UncertainCar
            The uncertain car the rows sample.
        values : numpy.ndarray
            Sample rows (N, d).
        """
        v = car.speeds(values)
        return v if self.speed is None else np.full(v.shape, float(self.speed))
