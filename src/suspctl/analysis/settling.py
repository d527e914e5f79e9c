"""The settling time, by one definition for the whole library.

The settling time is the last entry into a band, and a response is settled only after a
stated tail inside it (see :mod:`suspctl.analysis.metrics`).

Moved verbatim from ``analysis/metrics.py`` (issue 25), which re-exports them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .statistics import _arrays

__all__ = ["DEFAULT_TAIL_FRACTION", "Settling", "settling", "settling_time"]


DEFAULT_TAIL_FRACTION = 0.1
"""Default tail: the fraction of the window after the step for which a response must
stay inside its band before the window ends to count as settled."""


@dataclass(frozen=True)
class Settling:
    """Outcome of :func:`settling`.

    Attributes
    ----------
    time : float
        Last entry into the band, from the start of ``t`` [s]; ``inf`` if not settled.
    settled : bool
        Inside the band for at least ``tail`` before the window ends.
    window_end : float
        Length of the judged window [s] (from the start of ``t``).
    tail : float
        Required time inside the band before the window ends [s].
    band : float
        Half-width of the band [signal unit].
    """

    time: float
    settled: bool
    window_end: float
    tail: float
    band: float

    def describe(self) -> str:
        """``"1.23 s"`` or ``"not settled within 3 s (inside the band for the last ...)"``."""
        if self.settled:
            return f"{self.time:.4g} s"
        return (f"not settled within {self.window_end:.4g} s (it must stay inside ±{self.band:.3g} "
                f"for the last {self.tail:.3g} s)")


def settling(t, y, band: float, final: float = 0.0, tail: float | None = None) -> Settling:
    """The library's one settling rule (see the module docstring).

    Parameters
    ----------
    t, y : array_like
        Times [s] (starting at the step) and the response.
    band : float
        Half-width of the band around ``final`` [signal unit], > 0.
    final : float
        The value the response settles to (from the model, not the last sample).
    tail : float, optional
        Time [s] the response must have stayed inside the band before ``t[-1]``
        (default ``DEFAULT_TAIL_FRACTION`` of the window).

    Returns
    -------
    Settling
    """
    t, y = _arrays(t, y)
    if not (np.isfinite(band) and band > 0):
        raise ValueError(f"band = {band!r}: must be finite and > 0 (same unit as y)")
    length = float(t[-1] - t[0])
    tail = DEFAULT_TAIL_FRACTION * length if tail is None else float(tail)
    if not (np.isfinite(tail) and tail >= 0):
        raise ValueError(f"tail = {tail!r}: must be finite and >= 0 [s]")
    err = np.abs(y - final)
    outside = np.flatnonzero(err > band)
    if outside.size == 0:
        ts = 0.0
    elif outside[-1] == t.size - 1:
        return Settling(math.inf, False, length, tail, float(band))
    else:
        k = int(outside[-1])  # err[k] > band >= err[k + 1]: interpolate the entry
        frac = (err[k] - band) / (err[k] - err[k + 1])
        ts = float(t[k] + frac * (t[k + 1] - t[k]) - t[0])
    if length - ts < tail - 1e-12:
        return Settling(math.inf, False, length, tail, float(band))
    return Settling(ts, True, length, tail, float(band))


def settling_time(t, y, band: float, final: float = 0.0, tail: float = 0.0) -> float:
    """Time after which ``|y - final| <= band`` for good [s] (absolute band; see
    :func:`settling`): ``t[0]`` if always inside, ``inf`` if it has not stayed inside
    for ``tail`` seconds (default 0: inside at the last sample) before the end.

    Parameters
    ----------
    t, y : array_like
        Times (T,) [s] and the response at them (any unit).
    band : float
        Half-width of the band around ``final``, in the unit of ``y``; > 0.
    final : float
        The value ``y`` settles to, in the unit of ``y``.
    tail : float
        How long ``y`` must have stayed inside before the end [s]; >= 0.
    """
    t, _ = _arrays(t, y)
    res = settling(t, y, band, final, tail)
    return float(t[0]) + res.time if res.settled else math.inf
