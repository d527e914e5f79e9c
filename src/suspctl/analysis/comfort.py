"""ISO 2631-1 (1997) whole-body vibration: frequency weightings, weighted RMS, VDV.

The weightings are the standard's analogue filters (Annex A), each a product of

* a band limit: 2nd-order Butterworth high-pass at f1 and low-pass at f2,
* an acceleration-velocity transition ``(1 + s/ω3) / (1 + s/(Q4 ω4) + (s/ω4)²)``,
* (Wk only) an upward step ``(1 + s/(Q5 ω5) + (s/ω5)²) / (1 + s/(Q6 ω6) + (s/ω6)²) ·
  (ω5/ω6)²``,

with, in Hz: Wk (vertical, seated/standing) f1 = 0.4, f2 = 100, f3 = f4 = 12.5,
Q4 = 0.63, f5 = 2.37, Q5 = 0.91, f6 = 3.35, Q6 = 0.91; Wd (horizontal) f1 = 0.4,
f2 = 100, f3 = f4 = 2.0, Q4 = 0.63.

``weighted_rms`` filters an acceleration history through the weighting (exact
simulation of the filter) and takes the RMS; ``vdv`` is the fourth-power vibration
dose value ``(∫ a_w⁴ dt)^(1/4)`` [m/s^1.75].
"""

from __future__ import annotations

import control
import numpy as np

from ..errors import unknown
from .metrics import rms

__all__ = ["weighting", "weighting_gain", "weighted_acceleration", "weighted_rms", "vdv"]

_PARAMS = {
    "Wk": dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, Q4=0.63, f5=2.37, Q5=0.91, f6=3.35, Q6=0.91),
    "Wd": dict(f1=0.4, f2=100.0, f3=2.0, f4=2.0, Q4=0.63),
}


def weighting(kind: str = "Wk") -> control.TransferFunction:
    """ISO 2631-1 frequency weighting as a transfer function (acceleration in,
    weighted acceleration out, both m/s²).

    Parameters
    ----------
    kind : str
        The weighting: ``"Wk"`` (vertical, seated) or ``"Wd"`` (horizontal).


    Raises
    ------
    UnknownNameError
        ``kind`` is not an implemented weighting (a ValueError; lists the valid ones).
    """
    if kind not in _PARAMS:
        raise unknown("ISO 2631-1 weighting", kind, _PARAMS)
    p = _PARAMS[kind]
    s = control.tf("s")
    w = {k: 2 * np.pi * v for k, v in p.items() if k.startswith("f")}
    q1 = 1 / np.sqrt(2)
    high = s**2 / (s**2 + w["f1"] / q1 * s + w["f1"] ** 2)
    low = w["f2"] ** 2 / (s**2 + w["f2"] / q1 * s + w["f2"] ** 2)
    trans = (1 + s / w["f3"]) / (1 + s / (p["Q4"] * w["f4"]) + (s / w["f4"]) ** 2)
    H = high * low * trans
    if "f5" in p:
        step = ((1 + s / (p["Q5"] * w["f5"]) + (s / w["f5"]) ** 2)
                / (1 + s / (p["Q6"] * w["f6"]) + (s / w["f6"]) ** 2)) * (w["f5"] / w["f6"]) ** 2
        H = H * step
    return control.minreal(H, verbose=False)


def weighting_gain(f, kind: str = "Wk") -> np.ndarray:
    """|W(j 2π f)| at frequencies f [Hz].

    Parameters
    ----------
    f : float or array_like
        Frequencies [Hz].
    kind : str
        ISO 2631-1 weighting (see :func:`weighting`).
    """
    H = weighting(kind)
    f = np.atleast_1d(np.asarray(f, dtype=float))
    return np.abs(np.array([control.evalfr(H, 2j * np.pi * fi) for fi in f]))


def weighted_acceleration(t, a, kind: str = "Wk") -> np.ndarray:
    """Acceleration history filtered through the ISO 2631-1 weighting [m/s²].

    Parameters
    ----------
    t : array_like
        Evenly spaced times [s].
    a : array_like
        Acceleration at ``t`` [m/s²].
    kind : str
        ISO 2631-1 weighting (see :func:`weighting`).
    """
    from ..sim import simulate

    H = control.ss(weighting(kind))
    H = control.ss(H.A, H.B, H.C, H.D, inputs=["a"], outputs=["a_w"], name=kind)
    return simulate(H, {"a": np.asarray(a, dtype=float)}, t)["a_w"]


def weighted_rms(t, a, kind: str = "Wk", window=None) -> float:
    """Frequency-weighted RMS acceleration a_w [m/s²] (ISO 2631-1 eq. 1).

    Parameters
    ----------
    t, a, kind
        Times [s], acceleration [m/s²] and weighting, as in
        :func:`weighted_acceleration`.
    window : (float, float), optional
        Time window of the RMS [s] (default: all of ``t``).
    """
    return rms(t, weighted_acceleration(t, a, kind), window)


def vdv(t, a, kind: str | None = "Wk") -> float:
    """Vibration dose value ``(∫ a_w⁴ dt)^(1/4)`` [m/s^1.75] (weighted unless
    ``kind`` is None).

    Parameters
    ----------
    t, a : array_like
        Times [s] and acceleration [m/s²], as in :func:`weighted_acceleration`.
    kind : str or None

        ISO 2631-1 weighting (see :func:`weighting`); None: ``a`` unweighted.
    """
    t = np.asarray(t, dtype=float)
    aw = np.asarray(a, dtype=float) if kind is None else weighted_acceleration(t, a, kind)
    return float(np.trapezoid(aw**4, t) ** 0.25)
