"""The metrics of a robustness analysis (names, units, groups) and specs on them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import unknown

__all__ = ["GROUPS", "METRICS", "Requirement"]


#: Metric groups and the metrics each computes.
GROUPS = {
    "stability": ("stable", "worst_damping", "spectral_abscissa"),
    "rms": ("rms_heave_acc", "rms_heave_acc_wk", "rms_pitch_acc", "rms_roll_acc",
            "rms_travel", "rms_tyre_load_ratio", "rms_force"),
    "peak": ("peak_tyre_load_ratio", "peak_tyre_force", "peak_travel", "peak_force",
             "peak_heave_acc", "peak_pitch", "peak_roll"),
    "hinf": ("gamma", "static_gain"),
}
#: Units of every metric.
METRICS = {
    "stable": "-", "worst_damping": "-", "spectral_abscissa": "1/s",
    "rms_heave_acc": "m/s²", "rms_heave_acc_wk": "m/s²", "rms_pitch_acc": "rad/s²",
    "rms_roll_acc": "rad/s²",
    "rms_travel": "m", "rms_tyre_load_ratio": "-", "rms_force": "N",
    "peak_tyre_load_ratio": "-", "peak_tyre_force": "N", "peak_travel": "m", "peak_force": "N",
    "peak_heave_acc": "m/s²", "peak_pitch": "rad", "peak_roll": "rad",
    "gamma": "-", "static_gain": "1/m",
}
#: Metrics of a motion the car may not have (NaN on a car without it).
_OPTIONAL = {"rms_pitch_acc": "pitch_acc", "rms_roll_acc": "roll_acc",
             "peak_pitch": "pitch", "peak_roll": "roll"}

@dataclass(frozen=True)
class Requirement:
    """A spec on one metric: ``metric <= limit`` (``sense="<="``) or ``>=``.

    Attributes
    ----------
    metric : str
        A metric of :data:`METRICS`.
    limit : float
        The bound, in the metric's unit (:data:`METRICS`).
    sense : {"<=", ">="}
        How the metric must compare with ``limit``.
    label : str
        Text naming the requirement (default: ``"metric sense limit unit"``).
    """

    metric: str
    limit: float
    sense: str = "<="
    label: str = ""

    def __post_init__(self):
        if self.metric not in METRICS:
            raise unknown("metric", self.metric, METRICS)
        if self.sense not in ("<=", ">="):
            raise ValueError(f"Requirement.sense = {self.sense!r}: must be '<=' or '>='")

    def passes(self, values: np.ndarray) -> np.ndarray:
        """Boolean array: which ``values`` meet the requirement (NaN and inf fail).

        Parameters
        ----------
        values : array_like
            Values of the metric, in its unit.
        """
        v = np.asarray(values, float)
        ok = v <= self.limit if self.sense == "<=" else v >= self.limit
        return ok & np.isfinite(v)

    @property
    def text(self) -> str:
        return self.label or f"{self.metric} {self.sense} {self.limit:g} {METRICS[self.metric]}"
