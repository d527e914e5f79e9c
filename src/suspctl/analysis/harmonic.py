"""Steady-state response to a sine road, from the model (no simulation window).

A car driven over a sine road of frequency f sees, at every road input i, the same
sine delayed by ``d_i`` (the rear axle a wheelbase later).  Once every start-up
transient has died out, output ``y`` is a sine of amplitude

    |Σ_i G_yi(jω) e^{-jω d_i}| · a,   ω = 2π f,

with ``G`` the system's frequency response (a road-velocity input sees the height's
derivative, an extra ``jω``).  This is the figure a sine test can publish without
depending on how the sine was started; a long simulation's last cycles are its
second route.
"""

from __future__ import annotations

import control
import numpy as np

from ..closedloop import require_stable
from ..errors import unknown

__all__ = ["steady_sine_amplitude"]


def steady_sine_amplitude(system: control.StateSpace, output: str, frequency_hz: float,
                          amplitude: float = 1.0, delays: dict | None = None) -> float:
    """Steady-state amplitude of ``output`` under a sine on every road input.

    Parameters
    ----------
    system : control.StateSpace
        A stable plant or closed loop with road inputs ``road_<c>`` [m] or
        ``road_vel_<c>`` [m/s].
    output : str
        Output name.
    frequency_hz : float
        Sine frequency [Hz] (> 0).
    amplitude : float
        Road height amplitude [m].
    delays : dict, optional
        ``{road input: delay [s]}``; inputs not named have no delay.

    Returns
    -------
    float
        Amplitude of the output [its unit].
    """
    if not (np.isfinite(frequency_hz) and frequency_hz > 0):
        raise ValueError(f"frequency_hz = {frequency_hz!r}: must be finite and > 0 [Hz]")
    if output not in system.output_labels:
        raise unknown("output", output, system.output_labels)
    require_stable(system, "system driven by the sine")
    roads = [n for n in system.input_labels if n.startswith("road")]
    delays = dict(delays or {})
    for name in delays:
        if name not in roads:
            raise unknown("road input (delay)", name, roads)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (system.A, system.B, system.C, system.D))
    k = system.output_labels.index(output)
    s = 2j * np.pi * frequency_hz
    X = np.linalg.solve(s * np.eye(A.shape[0]) - A, B) if A.size else np.zeros((0, B.shape[1]))
    G = C[k] @ X + D[k]
    total = 0j
    for name in roads:
        i = system.input_labels.index(name)
        g = G[i] * (s if name.startswith("road_vel") else 1.0)
        total += g * np.exp(-s * delays.get(name, 0.0))
    return float(abs(total) * amplitude)
