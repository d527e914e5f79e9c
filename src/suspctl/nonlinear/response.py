"""Responses of the nonlinear car, with the switching times of its limits.

They hold the outputs, the limit-force switching functions and the times they locate (a
wheel airborne, a stop in contact).

Switching times (a wheel leaving the road, a stop closing) are located between
samples by linear interpolation of the switching functions (one in an interval that
ends at a road jump: at the jump).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import unknown
from ..signals import signal_name
from ..sim import BatchResponse, Response

__all__ = ["NonlinearBatchResponse", "NonlinearResponse", "crossing_times", "negative_time"]


@dataclass(frozen=True)
class NonlinearBatchResponse(BatchResponse):
    """Responses of N nonlinear cars: ``outputs`` (N, p, T) by name, plus the
    switching functions ``margins[name]`` (N, T) -- ``lift_off_<c>`` (static load minus
    tyre element force [N], < 0 airborne), ``compression_stop_<c>`` and
    ``rebound_stop_<c>`` (penetration [m], > 0 in contact) -- and ``saturated``
    (N, n_actuators, T), 1 where an actuator limit is active.

    Attributes
    ----------
    t : numpy.ndarray
        Times (T,) [s].
    outputs : numpy.ndarray
        Outputs (N, p, T), each in its signal's unit.
    output_names : tuple of str
        Names of the p outputs.
    final_state : numpy.ndarray or None
        States at the last time (N, n).
    margins : dict
        ``{switching function: (N, T)}`` as above.
    saturated : numpy.ndarray or None
        Actuator-limit flags (N, n_actuators, T).
    corners : tuple of str
        Corner suffixes of the car.
    actuators : tuple of str
        Actuator force inputs, in the order of ``saturated``.
    jumps : tuple of float
        Sample times [s] at which the road jumps (a step's edge on a sample).
    """

    margins: dict = field(default_factory=dict)
    saturated: np.ndarray | None = None
    corners: tuple = ()
    actuators: tuple = ()
    jumps: tuple = ()

    def member(self, i: int) -> NonlinearResponse:
        """The response of car ``i`` alone (no inputs recorded).

        Parameters
        ----------
        i : int
            Index of the car in the batch.
        """
        return NonlinearResponse(self.t, self.outputs[i], self.output_names,
                                 np.zeros((0, self.t.size)), (), f"member {i}",
                                 None if self.final_state is None else self.final_state[i],
                                 margins={k: v[i] for k, v in self.margins.items()},
                                 saturated=None if self.saturated is None else self.saturated[i],
                                 corners=self.corners, actuators=self.actuators,
                                 jumps=self.jumps)


@dataclass(frozen=True)
class NonlinearResponse(Response):
    """Response of one nonlinear car (a :class:`suspctl.sim.Response` with every
    linear output by name, ``contact_<c>``, ``tyre_force_total_<c>``, ``stop_force_<c>``),
    the switching functions ``margins`` and the actuator ``saturated`` flags.

    Attributes
    ----------
    t : numpy.ndarray
        Times (T,) [s].
    outputs : numpy.ndarray
        Outputs (p, T), each in its signal's unit.
    output_names : tuple of str
        Names of the p outputs.
    inputs : numpy.ndarray
        Inputs (m, T) (the road samples).
    input_names : tuple of str
        Names of the m inputs.
    name : str
        Name of the response.
    final_state : numpy.ndarray or None
        State at the last time (n,).
    margins : dict
        ``{switching function: (T,)}``: ``lift_off_<c>`` [N, < 0 airborne],
        ``compression_stop_<c>`` and ``rebound_stop_<c>`` [m, > 0 in contact].
    saturated : numpy.ndarray or None
        Actuator-limit flags (n_actuators, T), 1 where a limit is active.
    corners : tuple of str
        Corner suffixes of the car.
    actuators : tuple of str
        Actuator force inputs, in the order of ``saturated``.
    events : dict
        ``{switching function: times [s]}`` located by
        :func:`~suspctl.nonlinear.reference_simulate` (empty otherwise).
    jumps : tuple of float
        Sample times [s] at which the road jumps (a step's edge on a sample): a switch
        in the interval that ends at one is the jump's, at its time.

    """

    margins: dict = field(default_factory=dict)
    saturated: np.ndarray | None = None
    corners: tuple = ()
    actuators: tuple = ()
    events: dict = field(default_factory=dict)
    jumps: tuple = ()

    def switching_times(self, name: str) -> np.ndarray:
        """Times [s] at which switching function ``name`` (a key of ``margins``, e.g.
        ``"lift_off"`` or ``"compression_stop_fl"``) changes sign, located by linear
        interpolation between samples.

        Parameters
        ----------
        name : str
            A key of ``margins``.
        """
        if name not in self.margins:
            raise unknown("switching function", name, self.margins)
        return crossing_times(self.t, self.margins[name], self.jumps)

    def airborne_s(self, corner: str = "") -> float:
        """Time the wheel of ``corner`` spends off the road [s].

        Parameters
        ----------
        corner : str
            Corner suffix (``""`` for the quarter car).
        """
        return negative_time(self.t, self.margins[signal_name("lift_off", corner)], self.jumps)

    def stop_contacts(self, corner: str = "") -> int:
        """Number of times a stop of ``corner`` closes (compression + rebound).

        Parameters
        ----------
        corner : str
            Corner suffix (``""`` for the quarter car).
        """
        n = 0
        for kind in ("compression_stop", "rebound_stop"):
            m = self.margins[signal_name(kind, corner)]
            n += int(np.count_nonzero((m[1:] > 0) & (m[:-1] <= 0)) + (m[0] > 0))
        return n

    def saturated_fraction(self) -> float:
        """Fraction of the time in which any actuator limit is active [-]."""
        if self.saturated is None or self.saturated.size == 0:
            return 0.0
        return float(np.mean(np.any(self.saturated > 0, axis=0)))


def _ends_at_jump(t: np.ndarray, jumps) -> np.ndarray:
    """Mask (T-1,) of the sample intervals that end at a road jump."""
    m = np.zeros(max(t.size - 1, 0), dtype=bool)
    if len(jumps) and t.size > 1:
        k = np.searchsorted(t, np.asarray(jumps, float) - 1e-9 * (t[1] - t[0]))
        k = k[(k >= 1) & (k < t.size)]
        m[k - 1] = True
    return m


def crossing_times(t: np.ndarray, g: np.ndarray, jumps=()) -> np.ndarray:
    """Zero crossings of samples ``g`` at times ``t``, linearly interpolated [s]; a
    crossing in an interval that ends at a road jump (``jumps``, times [s]) is the
    jump's, at its time.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (T,) [s].
    g : numpy.ndarray
        Samples of a switching function (T,).
    jumps : sequence of float
        Sample times of road jumps [s].
    """
    g = np.asarray(g, float)
    s = g > 0
    k = np.flatnonzero(s[1:] != s[:-1])
    g0, g1 = g[k], g[k + 1]
    frac = np.where(g1 != g0, g0 / (g0 - g1), 0.0)
    frac = np.where(_ends_at_jump(t, jumps)[k], 1.0, frac)
    return t[k] + frac * (t[k + 1] - t[k])


def negative_time(t: np.ndarray, g: np.ndarray, jumps=()) -> float:
    """Total time with ``g < 0`` [s], crossings interpolated linearly (a crossing in
    an interval that ends at a road jump at the jump).

    Parameters
    ----------
    t : numpy.ndarray
        Sample times (T,) [s].
    g : numpy.ndarray
        Samples (T,).
    jumps : sequence of float
        Sample times of road jumps [s].
    """
    g = np.asarray(g, float)
    g0, g1 = g[:-1], g[1:]
    h = np.diff(t)
    both = (g0 < 0) & (g1 < 0)
    mixed = (g0 < 0) != (g1 < 0)
    neg = np.where(g0 < 0, -g0, -g1)
    span = np.abs(g0) + np.abs(g1)
    frac = np.where(mixed & (span > 0), neg / np.where(span > 0, span, 1.0), 0.0)
    at_jump = mixed & _ends_at_jump(t, jumps)
    frac = np.where(at_jump, (g0 < 0).astype(float), frac)
    return float(np.sum(h * (both + frac)))
