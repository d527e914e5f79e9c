"""Transient metrics of a response that returns to zero.

:func:`transient_metrics` gives the peak, the first peak, the RMS over a window and the
settling into an absolute band.

Moved verbatim from ``analysis/metrics.py`` (issue 25), which re-exports them.
"""

from __future__ import annotations

from dataclasses import dataclass

from .settling import settling_time
from .statistics import _arrays, first_peak, peak, rms

__all__ = ["TransientMetrics", "transient_metrics"]


@dataclass(frozen=True)
class TransientMetrics:
    """Metrics of a response that returns to zero.

    Attributes
    ----------
    peak : float
        ``max |y|`` [signal unit].
    peak_time : float
    first_peak : float
        Signed value of the first local extremum of ``|y|`` [signal unit].
    first_peak_time : float
    rms : float
        RMS over ``window`` [signal unit].
    window : tuple
        (t0, t1) of the RMS [s].
    settling_time : float
        Time after which ``|y| <= band`` for good [s].
    band : float
    """

    peak: float
    peak_time: float
    first_peak: float
    first_peak_time: float
    rms: float
    window: tuple
    settling_time: float
    band: float


def transient_metrics(t, y, band: float, window=None) -> TransientMetrics:
    """Peak, first peak, RMS over ``window`` and settling into ``|y| <= band``
    (:func:`settling_time`: ``inf`` if still outside at the last sample).

    Parameters
    ----------
    t : array_like
        Times (T,) [s].
    y : array_like
        Samples (T,), any unit; settles to 0.
    band : float
        Half-width of the settling band around 0, in the unit of ``y``.
    window : (float, float), optional
        RMS window [s] (default: all of ``t``); the peaks are over all of ``t``.
    """
    t, y = _arrays(t, y)
    if window is None:
        window = (float(t[0]), float(t[-1]))
    pk, tp = peak(t, y)
    fp, tf = first_peak(t, y)
    return TransientMetrics(pk, tp, fp, tf, rms(t, y, window), tuple(window),
                            settling_time(t, y, band), float(band))
