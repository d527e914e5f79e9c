"""PID/PD control with a filtered derivative: the controller, one-gain studies and tuning
by minimum RMS of the step response (study 004).
"""
from .sweep import (
    LIMIT_MARGIN,
    ON_BOUND_REL,
    PidStudy,
    pid_controller,
    pid_matrices,
    pid_sweep,
    step_response_metrics,
    tune_pd,
)

__all__ = ["pid_controller", "pid_matrices", "PidStudy", "pid_sweep", "tune_pd",
           "step_response_metrics", "ON_BOUND_REL", "LIMIT_MARGIN"]
