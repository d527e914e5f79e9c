"""Analysis of plants and closed loops: modes, metrics, comfort, frequency and RMS.

It covers modes, time metrics, comfort, frequency, and the closed-form random-road RMS.

:func:`iso8608_rms` (from :mod:`suspctl.covariance`) gives the stationary RMS of every
output of a velocity-input plant or closed loop on an ISO 8608 road of class A-H at a
speed, from one Lyapunov equation (no simulation, no seed); :func:`white_noise_rms`
does the same for any white-noise intensities::

    from suspctl.analysis import iso8608_rms
    iso8608_rms(quarter_car(car, road="velocity"), "C", speed=20.0,
                outputs=["heave_acc", "travel"])      # {"heave_acc": ..., "travel": ...}
"""

from ..covariance import iso8608_rms, white_noise_rms
from .comfort import vdv, weighted_acceleration, weighted_rms, weighting, weighting_gain
from .frequency import (
                        FrequencyResponse,
                        Resonance,
                        frequency_response,
                        loop_margins,
                        named_poles,
                        peak_gain,
                        resonance,
                        subsystem,
                        transmissibility,
)
from .harmonic import steady_sine_amplitude
from .metrics import (
                        Settling,
                        StepMetrics,
                        TransientMetrics,
                        first_peak,
                        peak,
                        rms,
                        settling,
                        settling_time,
                        step_metrics,
                        transient_metrics,
                        tyre_load_ratio,
                        working_space,
)
from .modes import ModalAnalysis, Mode, modes

__all__ = [
    "Mode", "ModalAnalysis", "modes",
    "StepMetrics", "TransientMetrics", "step_metrics", "transient_metrics", "rms", "peak",
    "first_peak", "settling_time", "Settling", "settling", "tyre_load_ratio", "working_space",
    "weighting", "weighting_gain", "weighted_acceleration", "weighted_rms", "vdv",
    "FrequencyResponse", "frequency_response", "transmissibility", "peak_gain",
    "Resonance", "resonance",
    "named_poles", "loop_margins", "subsystem", "steady_sine_amplitude",
    "iso8608_rms", "white_noise_rms",
]
