"""Classical step metrics of channels that settle to a non-zero value.

:func:`step_metrics` gives the overshoot, rise, settling and peak time of a system or of
sampled arrays.

Moved verbatim from ``analysis/metrics.py`` (issue 25), which re-exports them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from ..errors import UnstableSystemError
from ..plants.silent import minimal_without_warp
from .settling import settling
from .statistics import _arrays

__all__ = ["StepMetrics", "step_metrics"]


@dataclass(frozen=True)
class StepMetrics:
    """Classical step metrics (from :func:`control.step_info`, settling by
    :func:`settling`).

    Attributes
    ----------
    overshoot_pct : float
        Peak above the final value, % of the final value.
    rise_time : float
        10 % to 90 % of the final value [s] (``rise_limits``); NaN if not reached.
    settling_time : float
        Last entry into ±``settling_threshold`` of the final value [s] from the step;
        ``inf`` if not settled within the window (see ``settled``).
    peak : float
        Peak absolute value [signal unit]; ``|final_value|`` for a response still
        rising at the window's end.
    peak_time : float
        [s] from the step; NaN for a response still rising at the window's end.
    final_value : float
        The value the response settles to [signal unit].
    undershoot_pct : float
    settled : bool
        Inside the band for ``tail`` seconds before the window ends.
    horizon : float
        Length of the judged window after the step [s].
    tail : float
        [s].
    final_source : str
        Where the final value came from: ``"dcgain"``, ``"given"`` or ``"last sample"``.
    """

    overshoot_pct: float
    rise_time: float
    settling_time: float
    peak: float
    peak_time: float
    final_value: float
    undershoot_pct: float
    settled: bool = True
    horizon: float = math.nan
    tail: float = math.nan
    final_source: str = "given"

    def settling_text(self) -> str:
        """``"2.099 s"`` or ``"not settled within 3 s"``."""
        if self.settled:
            return f"{self.settling_time:.4g} s"
        return f"not settled within {self.horizon:.4g} s"


def _metrics_of_arrays(t, y, yf, threshold, rise_limits, tail, source) -> StepMetrics:
    band = threshold * abs(yf)
    st = settling(t, y, band, yf, tail)
    sign = np.sign(yf)
    if np.any(sign * (y - rise_limits[1] * yf) >= 0):
        info = control.step_info(y, timepts=t, final_output=yf,
                                 SettlingTimeThreshold=threshold, RiseTimeLimits=rise_limits)
        over, rise = float(info["Overshoot"]), float(info["RiseTime"])
        pk, tpk, under = float(info["Peak"]), float(info["PeakTime"]), float(info["Undershoot"])
    else:  # never reaches the upper rise limit (step_info would fail): no rise, no overshoot
        k = int(np.argmax(np.abs(y)))
        over, rise, pk, tpk = 0.0, math.nan, float(abs(y[k])), float(t[k])
        low = float(np.min(sign * y))
        under = float(-100 * low / abs(yf)) if low < 0 else 0.0
    if int(np.argmax(np.abs(y))) == y.size - 1:
        if abs(y[-1]) <= abs(yf):
            # still rising at the window's end: the "peak" is the final value, not reached
            pk, tpk = float(abs(yf)), math.nan
        else:
            # still climbing *above* the final value at the window's end: the peak lies
            # beyond the window, so the overshoot is unknown (at least the last sample's);
            # inf, so that an overshoot limit fails instead of passing on a window edge
            pk, tpk, over = float(abs(y[-1])), math.nan, math.inf
    return StepMetrics(overshoot_pct=over, rise_time=rise, settling_time=st.time, peak=pk,
                       peak_time=tpk, final_value=float(yf), undershoot_pct=under,
                       settled=st.settled, horizon=st.window_end, tail=st.tail,
                       final_source=source)


def _refuse_zero_final(yf: float, y) -> None:
    if not np.isfinite(yf):
        raise ValueError(f"final value {yf!r} is not finite: the channel has no steady state "
                         "after a step (an integrator?)")
    if abs(yf) < 0.01 * float(np.abs(y).max()) or yf == 0:
        raise ValueError(
            "the final value is zero, so overshoot and settling percentages are "
            "undefined; use suspctl.analysis.transient_metrics (peak, RMS, absolute band)"
        )


def step_metrics(t, y=None, output=None, *, final_value: float | None = None,
                 settling_threshold: float = 0.02, rise_limits=(0.1, 0.9), t_step: float = 0.0,
                 tail: float | None = None, amplitude: float = 1.0, horizon: float | None = None,
                 dt: float | None = None, max_horizon: float | None = None) -> StepMetrics:
    """Step metrics of a system's step response, or of sampled arrays.

    Two forms:

    * ``step_metrics(system, input, output, amplitude=...)`` -- like
      ``control.step_info(sys)``: the final value is the DC gain of the (stable)
      channel ``input -> output`` times ``amplitude``, and the horizon is doubled from
      an estimate based on the slowest pole until the response has settled within the
      first half of it (the tail is the second half).
    * ``step_metrics(t, y, final_value=...)`` -- arrays of a response to a step at
      ``t_step``.  Pass the final value from the model (e.g. ``dcgain`` of the loop
      times the step); without it the last sample is used (``final_source = "last
      sample"``), which makes a response still creeping towards its final value look
      settled.

    Parameters
    ----------
    t : array_like or control.StateSpace or control.TransferFunction
        Times [s], or the system.
    y : array_like or str, optional
        The response, or the input name (system form; may be omitted for SISO).
    output : str, optional
        Output name (system form; may be omitted for SISO).
    final_value : float, optional
        Steady-state value [signal unit] (array form).
    settling_threshold : float
        Settling band as a fraction of the final value (default 2 %).
    rise_limits : tuple
        Rise-time limits as fractions of the final value.
    t_step : float
        Time of the step [s] (array form); times are measured from it.
    tail : float, optional
        Array form: time [s] the response must stay inside the band before the window
        ends (default ``DEFAULT_TAIL_FRACTION`` of the window after the step).
    amplitude : float
        Step height (system form) [input unit].
    horizon, dt : float, optional
        System form: first horizon and time step [s] (default: from the poles).
    max_horizon : float, optional
        System form: longest horizon tried [s] (default 64 x the first); a response
        not settled by then gets ``settled = False``.

    Returns
    -------
    StepMetrics

    Raises
    ------
    ValueError
        If the final value is (near) zero -- below 1 % of the peak: overshoot and
        settling percentages would be meaningless; use :func:`transient_metrics`.
    UnstableSystemError
        System form, if the system is not stable (it has no final value).
    """
    if isinstance(t, (control.StateSpace, control.TransferFunction)):
        return _system_step_metrics(t, y, output, amplitude=amplitude,
                                    settling_threshold=settling_threshold,
                                    rise_limits=rise_limits, horizon=horizon, dt=dt,
                                    max_horizon=max_horizon)
    t, y = _arrays(t, y)
    after = t >= t_step - 1e-12
    if int(after.sum()) < 2:
        raise ValueError(f"t_step = {t_step!r} s leaves {int(after.sum())} sample(s) of t "
                         f"[{t[0]:g}, {t[-1]:g}] s after the step; give t_step inside the "
                         "window")
    t, y = t[after] - t_step, y[after]
    source = "last sample" if final_value is None else "given"
    yf = float(y[-1]) if final_value is None else float(final_value)
    _refuse_zero_final(yf, y)
    return _metrics_of_arrays(t, y, yf, settling_threshold, rise_limits, tail, source)


def _system_step_metrics(system, input, output, *, amplitude, settling_threshold,
                         rise_limits, horizon, dt, max_horizon) -> StepMetrics:
    from .frequency import subsystem

    if isinstance(system, control.TransferFunction):
        system = control.ss(system)
    if input is None and output is None and system.ninputs == 1 and system.noutputs == 1:
        sub = system
    elif input is None or output is None:
        raise ValueError("step_metrics(system, input, output): name the input and the output "
                         f"(inputs {list(system.input_labels)}, outputs "
                         f"{list(system.output_labels)})")
    else:
        sub = subsystem(system, input, output)
    amplitude = float(amplitude)
    if not (np.isfinite(amplitude) and amplitude != 0):
        raise ValueError(f"amplitude = {amplitude!r}: must be finite and non-zero")
    reduced = minimal_without_warp(sub)  # a road-warp integrator the channel never meets
    if reduced is not None:
        sub = reduced
    A = np.asarray(sub.A, dtype=float)
    poles = np.linalg.eigvals(A) if A.size else np.zeros(0)
    if poles.size and poles.real.max() >= 0:
        raise UnstableSystemError(
            f"step_metrics: {sub.name} is not stable (pole {poles[np.argmax(poles.real)]:.3g}),"
            " so its step response has no final value; stabilise the loop first")
    yf = float(np.real(np.squeeze(control.dcgain(sub)))) * amplitude
    if poles.size:
        slowest = float(-poles.real.max())
        fastest = float(np.abs(poles).max())
        T = horizon or 2.0 * np.log(1.0 / settling_threshold) / slowest
    else:
        fastest, T = 1.0, horizon or 1.0
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"horizon = {horizon!r}: must be finite and > 0 [s]")
    T_max = max_horizon or 64.0 * T
    while True:
        step = dt or min(T / 4000.0, 0.2 / max(fastest, 1e-12))
        n = int(np.ceil(T / step))
        tv = np.linspace(0.0, T, n + 1)
        yv = np.asarray(control.step_response(sub, timepts=tv).outputs, float).reshape(-1)
        yv = yv * amplitude
        if n == 0 or not np.all(np.isfinite(yv)):
            raise ValueError(f"the step response of {sub.name} is not finite")
        _refuse_zero_final(yf, yv)
        m = _metrics_of_arrays(tv, yv, yf, settling_threshold, rise_limits, 0.5 * T, "dcgain")
        if m.settled or 2 * T > T_max * (1 + 1e-12):
            return m
        T *= 2.0
