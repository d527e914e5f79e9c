"""Statistics of a sampled signal: RMS and peak over a time window, and the first peak.

Moved verbatim from ``analysis/metrics.py`` (issue 25), which re-exports them.
"""

from __future__ import annotations

import numpy as np

__all__ = ["first_peak", "peak", "rms"]


def _arrays(t, y) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    if t.ndim != 1 or y.shape[-1] != t.size:
        raise ValueError(f"t (shape {t.shape}) and y (shape {y.shape}) do not match: the "
                         "last axis of y must be time")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(y))):
        raise ValueError("t or y contains NaN or infinite values")
    if t.size < 2:
        raise ValueError(f"t has {t.size} sample(s): a metric needs at least 2 times [s]")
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
    trapezoidal integration ``sqrt(∫ y² dt / (t1 - t0))``.  Batched over leading axes.

    Parameters
    ----------
    t : array_like
        Times (T,) [s].
    y : array_like
        Samples (..., T), any unit (the result has the same).
    window : (float, float), optional
        ``(t0, t1)`` [s]; at least 2 samples of ``t`` inside.
    """
    t, y = _arrays(t, y)
    m = _window_mask(t, window)
    tw, yw = t[m], y[..., m]
    val = np.sqrt(np.trapezoid(yw**2, tw, axis=-1) / (tw[-1] - tw[0]))
    return float(val) if np.ndim(val) == 0 else val


def peak(t, y, window=None) -> tuple:
    """``(max |y|, time of it)`` over the window; batched over leading axes.

    Parameters
    ----------
    t : array_like
        Times (T,) [s].
    y : array_like
        Samples (..., T), any unit.
    window : (float, float), optional
        ``(t0, t1)`` [s] (default: all of ``t``).
    """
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
    peak: ``(signed value, time)``.  For a response that only rises, the end value.

    Parameters
    ----------
    t, y : array_like
        Times (T,) [s] and the samples at them (any unit).
    threshold : float
        Smallest first peak, as a fraction of the overall peak [-] (ignores ripple).
    """
    t, y = _arrays(t, y)
    a = np.abs(y)
    top = a.max()
    if top == 0:
        return 0.0, float(t[0])
    inner = np.flatnonzero((a[1:-1] >= a[:-2]) & (a[1:-1] > a[2:]) & (a[1:-1] >= threshold * top))
    k = int(inner[0] + 1) if inner.size else int(np.argmax(a))
    return float(y[k]), float(t[k])
