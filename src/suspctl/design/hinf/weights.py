"""Frequency weights for H-infinity performance channels.

A comfort channel weighted by a constant is dominated, on a quarter car, by the
wheel-hop invariant point (at ``ω_t = sqrt(kt/mu)`` no force between body and wheel
changes the body acceleration, :func:`~suspctl.design.invariant_point_bound`): the
optimal γ then sits on that floor and says nothing about the design.  Human comfort
is weighted to the body band (ISO 2631-1's Wk rises from 0.5 Hz and is flat to 8 Hz),
so the comfort weight here is a Butterworth band-pass with unit gain in the band and
steep skirts, small at the wheel-hop frequency (~10-15 Hz on road cars): the floor
through it is a fraction of the γ the design reaches, and γ measures what the design
trades in the band (comfort against travel, tyre load and force).
"""

from __future__ import annotations

import control
import numpy as np
import scipy.signal

__all__ = ["comfort_band", "weight_gain"]


def comfort_band(low_hz: float = 0.5, high_hz: float = 8.0, low_order: int = 2,
                 high_order: int = 4) -> control.StateSpace:
    """The body-band comfort weight: a Butterworth high-pass of order ``low_order`` at
    ``low_hz`` times a Butterworth low-pass of order ``high_order`` at ``high_hz``.

    Its gain is 1 in the band (to 1e-3 between 1 and 4 Hz with the defaults) and
    ``(f/high_hz)^-high_order`` above it (0.107 at 13.4 Hz with the defaults), so an
    acceleration weighted by it counts where the body moves, not at wheel hop.

    Parameters
    ----------
    low_hz, high_hz : float
        Corner frequencies [Hz], ``0 < low_hz < high_hz``.
    low_order, high_order : int
        Orders (>= 1) of the high-pass and the low-pass.

    Returns
    -------
    control.StateSpace
        SISO, stable, strictly proper, ``low_order + high_order`` states; input and
        output in the weighted signal's unit (dimensionless gain).

    Raises
    ------
    ValueError
        Corner frequencies not ordered and positive, or an order below 1.
    """
    if not (np.isfinite(low_hz) and np.isfinite(high_hz) and 0 < low_hz < high_hz):
        raise ValueError(f"comfort_band: need 0 < low_hz < high_hz, got {low_hz!r}, "
                         f"{high_hz!r} [Hz] (e.g. 0.5 and 8)")
    for name, n in (("low_order", low_order), ("high_order", high_order)):
        if int(n) != n or n < 1:
            raise ValueError(f"comfort_band: {name} = {n!r}, must be an integer >= 1")
    bh, ah = scipy.signal.butter(int(low_order), 2 * np.pi * low_hz, btype="high",
                                 analog=True)
    bl, al = scipy.signal.butter(int(high_order), 2 * np.pi * high_hz, btype="low",
                                 analog=True)
    return control.ss(control.tf(np.polymul(bh, bl), np.polymul(ah, al)))


def weight_gain(weight, frequency_hz: float) -> float:
    """``|W(j 2π f)|`` of a weight given as a number or a SISO ``control`` system.

    Parameters
    ----------
    weight : float or control.StateSpace or control.TransferFunction
        The weight.
    frequency_hz : float
        Frequency [Hz].

    Returns
    -------
    float
        The gain (dimensionless).
    """
    if isinstance(weight, (int, float, np.floating)):
        return abs(float(weight))
    return float(abs(complex(np.squeeze(weight(2j * np.pi * frequency_hz)))))
