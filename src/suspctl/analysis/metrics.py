"""The time-domain metrics of responses in one import, and which metric applies where.

The metrics are step metrics, transient metrics, peaks, RMS, settling and tyre load.

Which metric applies where
--------------------------
* Channels that settle to a *non-zero* value after a step (body ``heave`` after a road
  step, a tracked attitude) get classical step metrics -- overshoot, rise, settling and
  peak time -- from :func:`control.step_info` (:func:`step_metrics`), either of a
  system (``step_metrics(system, input, output)``: final value from the model's DC
  gain, horizon extended until settled) or of sampled arrays with the final value the
  caller takes from the model.
* Channels whose final value is *zero* (``heave_acc``, ``travel``, ``tyre_force``,
  rates after a road step; every output after a bump) make ``step_info``'s
  percentages meaningless (they divide by the final value).  For those,
  :func:`transient_metrics` gives the peak ``max |y|`` and its time, the first peak
  (the first local extremum of ``|y|``), the RMS over a stated window and the settling
  time into an *absolute* band ``|y| <= band``.

Settling (one definition for the whole library)
-----------------------------------------------
The settling time is the time, measured from the step, of the last entry into the
band ``|y - final| <= band`` (interpolated linearly between the last sample outside and
the first inside).  A response is *settled* only if it has then stayed inside the band
for a stated ``tail`` before the window ends (default: the last
``DEFAULT_TAIL_FRACTION`` = 10 % of the window after the step).  Otherwise it is "not
settled within T": ``settling_time`` is ``inf``, ``settled`` is False and no number is
invented.  The final value should come from the model (the DC gain of the stable loop
for the step's channel times the step), never from the window's last sample: a
response still creeping towards its final value would otherwise look settled.
:func:`step_metrics`, :func:`settling_time`, the settling and overshoot specs
(:mod:`suspctl.specs`) and the PD tuning (:func:`suspctl.design.tune_pd`) all use
:func:`settling`.

All times are in s, amplitudes in the signal's SI unit.

Each metric lives in the module of its job -- :mod:`~suspctl.analysis.statistics` (RMS,
peak, first peak), :mod:`~suspctl.analysis.settling` (the settling rule),
:mod:`~suspctl.analysis.step` (step metrics), :mod:`~suspctl.analysis.transient`
(metrics of a response returning to zero) and :mod:`~suspctl.analysis.suspension`
(tyre-load ratio, working space); this module re-exports them all.
"""

from .settling import DEFAULT_TAIL_FRACTION, Settling, settling, settling_time
from .statistics import first_peak, peak, rms
from .step import StepMetrics, step_metrics
from .suspension import tyre_load_ratio, working_space
from .transient import TransientMetrics, transient_metrics

__all__ = [
    "DEFAULT_TAIL_FRACTION",
    "Settling",
    "settling",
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
