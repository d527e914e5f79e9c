"""The specs of the loop broken at an actuator: gain margin and phase margin.

Gain margin [dB] and phase margin [deg] need the DesignResult, plant and controller, not
only the closed loop.

Moved verbatim from the former ``specs.py`` (issue 25); :mod:`suspctl.specs`
re-exports both specs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.frequency import loop_margins
from ..errors import unknown
from ..signals import base_of, check_signal
from .base import Spec, SpecRow

__all__ = ["GainMargin", "PhaseMargin"]


def _check_actuator(actuator, owner: str) -> None:
    """Refuse, when the spec is built, an actuator that is no ``force`` input."""
    check_signal(actuator, f"actuator of {owner}")
    if base_of(actuator) != "force":
        raise unknown(f"actuator of {owner} (an actuator input is force or force_<corner>)",
                      actuator, ["force", "force_front", "force_rear", "force_left",
                                 "force_right", "force_fl", "force_fr", "force_rl",
                                 "force_rr"])


def _margin(ctx, actuator: str, key: str) -> float:
    """Margin ``key`` of :func:`loop_margins` for the loop broken at ``actuator``."""
    if ctx.design is None:
        raise ValueError("margins need the DesignResult (plant and controller), not "
                         "just the closed loop")
    return loop_margins(ctx.design.loop(actuator))[key]


@dataclass(frozen=True)
class GainMargin(Spec):
    """Gain margin [dB] of the loop broken at ``actuator`` >= ``limit`` (needs a
    DesignResult).

    Attributes
    ----------
    actuator : str
        Actuator input where the loop is broken, e.g. ``"force_fl"``.
    limit : float
        Smallest allowed gain margin [dB].
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    actuator: str
    limit: float

    def __post_init__(self):
        _check_actuator(self.actuator, "GainMargin")

    def default_id(self):
        return f"gain_margin.{self.actuator}"

    def evaluate(self, ctx):
        value = _margin(ctx, self.actuator, "gain_margin_db")
        return SpecRow(f"gain_margin.{self.actuator}", f"gain margin at {self.actuator}",
                       value, self.limit, value >= self.limit, "dB", ">=")


@dataclass(frozen=True)
class PhaseMargin(Spec):
    """Phase margin [deg] of the loop broken at ``actuator`` >= ``limit``.

    Attributes
    ----------
    actuator, limit
        Actuator input where the loop is broken (as for :class:`GainMargin`) and the
        smallest allowed phase margin [deg].
    id : str, optional
        Row id, keyword only (default :meth:`Spec.default_id`; see :class:`Spec`).
    """

    actuator: str
    limit: float

    def __post_init__(self):
        _check_actuator(self.actuator, "PhaseMargin")

    def default_id(self):
        return f"phase_margin.{self.actuator}"

    def evaluate(self, ctx):
        value = _margin(ctx, self.actuator, "phase_margin_deg")
        if not np.isfinite(value):
            value = float("inf")  # the loop gain never crosses 1: no phase limit
        return SpecRow(f"phase_margin.{self.actuator}", f"phase margin at {self.actuator}",
                       value, self.limit, value >= self.limit, "deg", ">=")
