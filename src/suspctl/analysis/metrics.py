"""Time-domain metrics of responses: step metrics, peaks, RMS, settling, tyre load.

Which metric applies where
--------------------------
* Channels that settle to a *non-zero* value after a step (body ``heave`` after a road
  step, a tracked attitude) get classical step metrics -- overshoot, rise, settling and
  peak time -- from :func:`control.step_info` (:func:`step_metrics`).
* Channels whose final value is *zero* (``heave_acc``, ``travel``, ``tyre_force``,
  rates after a road step; every output after a bump) make ``step_info``'s
  percentages meaningless (they divide by the final value).  For those,
  :func:`transient_metrics` gives the peak ``max |y|`` and its time, the first peak
  (the first local extremum of ``|y|``), the RMS over a stated window and the settling
  time into an *absolute* band ``|y| <= band``.

All times are in s, amplitudes in the signal's SI unit.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

__all__ = [
    "StepMetrics",
    "TransientMetrics",
    "step_metrics",
    "transient_metrics",
    "rms",
    "peak",
    "first_peak",
    "settling_time",
    "tyre_load_ratio",
    "working_space",
]


def _arrays(t, y) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape[-1] != t.size:
        raise ValueError(f"t (shape {t.shape}) and y (shape {y.shape}) do not match: the "
                         "last axis of y must be time")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t or y contains NaN or infinite values")
    return t, y


def _window_mask(t: np.ndarray, window) -> np.ndarray:
    if window is None:
        return np.ones(t.shape, bool)
    t0, t1 = window
    t0 = t[0] if t0 is None else t0
    t1 = t[-1] if t1 is None else t1
    if t1 < t0:
        raise ValueError(f"window = {window!r}: end before start")
    mask = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    if mask.sum() < 2:
        raise ValueError(f"window = {window!r} holds fewer than 2 samples of t "
                         f"[{t[0]:g}, {t[-1]:g}] s")
    return mask


def rms(t, y, window=None) -> np.ndarray | float:
    """Root mean square of y over ``window = (t0, t1)`` [s] (default: all of t), by
    trapezoidal integration ``sqrt(∫ y² dt / (t1 - t0))``.  Batched over leading axes."""
    t, y = _arrays(t, y)
    m = _window_mask(t, window)
    tw, yw = t[m], y[..., m]
    val = np.sqrt(np.trapezoid(yw**2, tw, axis=-1) / (tw[-1] - tw[0]))
    return float(val) if np.ndim(val) == 0 else val


def peak(t, y, window=None) -> tuple:
    """``(max |y|, time of it)`` over the window; batched over leading axes."""
    t, y = _arrays(t, y)
    m = _window_mask(t, window)
    tw, yw = t[m], np.abs(y[..., m])
    k = np.argmax(yw, axis=-1)
    val = np.take_along_axis(yw, k[..., None], axis=-1)[..., 0]
    if np.ndim(val) == 0:
        return float(val), float(tw[k])
    return val, tw[k]


def first_peak(t, y, threshold: float = 0.01) -> tuple[float, float]:
    """First local maximum of ``|y|`` that exceeds ``threshold`` times the overall
    peak: ``(signed value, time)``.  For a response that only rises, the end value."""
    t, y = _arrays(t, y)
    a = np.abs(y)
    top = a.max()
    if top == 0:
        return 0.0, float(t[0])
    inner = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:]) & (a[1:-1] >= threshold * top))
    k = int(inner[0] + 1) if inner.size else int(np.argmax(a))
    return float(y[k]), float(t[k])


def settling_time(t, y, band: float, final: float = 0.0) -> float:
    """Time after which ``|y - final| <= band`` for good [s]; ``t[0]`` if always inside
    and ``inf`` if it is still outside at the end."""
    t, y = _arrays(t, y)
    if not (np.isfinite(band) and band > 0):
        raise ValueError(f"band = {band!r}: must be finite and > 0 (same unit as y)")
    outside = np.flatnonzero(np.abs(y - final) > band)
    if outside.size == 0:
        return float(t[0])
    if outside[-1] == t.size - 1:
        return float("inf")
    return float(t[outside[-1] + 1])


@dataclass(frozen=True)
class StepMetrics:
    """Classical step metrics (from :func:`control.step_info`).

    Attributes
    ----------
    overshoot_pct : float
        Peak above the final value, % of the final value.
    rise_time : float
        10 % to 90 % of the final value [s] (``rise_limits``).
    settling_time : float
        Last time outside ±``settling_threshold`` of the final value [s].
    peak : float
        Peak absolute value [signal unit].
    peak_time : float
    final_value : float
    undershoot_pct : float
    """

    overshoot_pct: float
    rise_time: float
    settling_time: float
    peak: float
    peak_time: float
    final_value: float
    undershoot_pct: float


def step_metrics(t, y, final_value: float | None = None, settling_threshold: float = 0.02,
                 rise_limits=(0.1, 0.9), t_step: float = 0.0) -> StepMetrics:
    """Step metrics of a response that settles to a non-zero value.

    Parameters
    ----------
    t, y : array_like
        Times [s] and the response.
    final_value : float, optional
        Steady-state value (default: the last sample, as ``step_info`` does).
    settling_threshold : float
        Settling band as a fraction of the final value (default 2 %).
    rise_limits : tuple
    t_step : float
        Time of the step [s]; times are measured from it.

    Raises
    ------
    ValueError
        If the final value is (near) zero -- below 1 % of the peak: overshoot and
        settling percentages would be meaningless; use :func:`transient_metrics`.
    """
    t, y = _arrays(t, y)
    after = t >= t_step - 1e-12
    t, y = t[after] - t_step, y[after]
    yf = float(y[-1]) if final_value is None else float(final_value)
    if abs(yf) < 0.01 * float(np.abs(y).max()):
        raise ValueError(
            "the final value is zero, so overshoot and settling percentages are "
            "undefined; use suspctl.analysis.transient_metrics (peak, RMS, absolute band)"
        )
    info = control.step_info(y, timepts=t, final_output=yf,
                             SettlingTimeThreshold=settling_threshold,
                             RiseTimeLimits=rise_limits)
    return StepMetrics(
        overshoot_pct=float(info["Overshoot"]),
        rise_time=float(info["RiseTime"]),
        settling_time=float(info["SettlingTime"]),
        peak=float(info["Peak"]),
        peak_time=float(info["PeakTime"]),
        final_value=yf,
        undershoot_pct=float(info["Undershoot"]),
    )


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
    """Peak, first peak, RMS over ``window`` and settling into ``|y| <= band``."""
    t, y = _arrays(t, y)
    if window is None:
        window = (float(t[0]), float(t[-1]))
    pk, tp = peak(t, y)
    fp, tf = first_peak(t, y)
    return TransientMetrics(pk, tp, fp, tf, rms(t, y, window), tuple(window),
                            settling_time(t, y, band), float(band))


def tyre_load_ratio(tyre_force, static_load) -> np.ndarray:
    """Dynamic tyre-load ratio ``F_dyn / F_static`` [-]; |ratio| >= 1 in compression-
    relief means the wheel leaves the road (the linear model no longer holds)."""
    static_load = np.asarray(static_load, dtype=float)
    if np.any(~np.isfinite(static_load)) or np.any(static_load <= 0):
        raise ValueError(f"static_load = {static_load!r}: must be finite and > 0 [N]")
    return np.asarray(tyre_force, dtype=float) / static_load


def working_space(travel) -> dict:
    """Suspension working space of a travel history [m]: ``max`` extension, ``min``
    (compression, negative), ``range`` = max - min and ``peak`` = max |travel|."""
    travel = np.asarray(travel, dtype=float)
    hi, lo = travel.max(axis=-1), travel.min(axis=-1)
    return {"max": hi, "min": lo, "range": hi - lo, "peak": np.maximum(hi, -lo)}
