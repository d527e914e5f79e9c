"""PID/PD control with a filtered derivative, from the controller to its tuning.

The package holds the controller (:mod:`.controller`), the step responses a gain is
judged by (:mod:`.step`), one-gain studies (:mod:`.sweep`) and tuning by minimum RMS of
the step response (:mod:`.tune`, study 004).
"""

from .controller import pid_controller, pid_matrices
from .step import step_response_metrics
from .sweep import PidStudy, pid_sweep
from .tune import LIMIT_MARGIN, ON_BOUND_REL, tune_pd

__all__ = ["pid_controller", "pid_matrices", "PidStudy", "pid_sweep", "tune_pd",
           "step_response_metrics", "ON_BOUND_REL", "LIMIT_MARGIN"]
