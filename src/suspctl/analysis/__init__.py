"""Analysis of plants and closed loops: modes, time metrics, comfort, frequency."""

from .comfort import vdv, weighted_acceleration, weighted_rms, weighting, weighting_gain
from .frequency import (FrequencyResponse, frequency_response, loop_margins, named_poles,
                        Resonance, peak_gain, resonance, subsystem, transmissibility)
from .metrics import (Settling, StepMetrics, TransientMetrics, first_peak, peak, rms, settling,
                      settling_time, step_metrics, transient_metrics, tyre_load_ratio,
                      working_space)
from .modes import ModalAnalysis, Mode, modes

__all__ = [
    "Mode", "ModalAnalysis", "modes",
    "StepMetrics", "TransientMetrics", "step_metrics", "transient_metrics", "rms", "peak",
    "first_peak", "settling_time", "Settling", "settling", "tyre_load_ratio", "working_space",
    "weighting", "weighting_gain", "weighted_acceleration", "weighted_rms", "vdv",
    "FrequencyResponse", "frequency_response", "transmissibility", "peak_gain",
    "Resonance", "resonance",
    "named_poles", "loop_margins", "subsystem",
]
