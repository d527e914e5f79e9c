"""H-infinity synthesis by LMIs, from the generalised plant to the independent checks.

The package holds the generalised plant, the LMI machinery, state and output feedback,
the load-scheduled and the limited designs, standard problems and the independent
checks.
"""
from .checks import (
    hinfsyn_check,
    invariant_point_bound,
    riccati_gamma,
    riccati_gamma_output,
    worst_case_peaks,
)
from .generalised import (
    GeneralisedPlant,
    common_reduction,
    generalised_plant,
    remove_silent_integrators,
)
from .limited import (
    hinf_limited,
    limited_energy_max,
)
from .output_feedback import (
    hinf_output_feedback,
)
from .problems import (
    BENCHMARK_CAR,
    WeightedProblem,
    active_suspension_benchmark,
    weighted_quarter_car,
)
from .scheduled import (
    ScheduledHinfDesign,
    hinf_scheduled,
)
from .state_feedback import (
    HinfDesign,
    PeakConstraint,
    PoleRegion,
    StateFeedbackHinfDesign,
    hinf_state_feedback,
)

__all__ = [
    "PeakConstraint",
    "PoleRegion",
    "HinfDesign",
    "StateFeedbackHinfDesign",
    "hinf_state_feedback",
    "hinf_output_feedback",
    "ScheduledHinfDesign",
    "hinf_scheduled",
    "hinf_limited",
    "limited_energy_max",
    "WeightedProblem",
    "weighted_quarter_car",
    "active_suspension_benchmark",
    "BENCHMARK_CAR",
    "GeneralisedPlant",
    "generalised_plant",
    "remove_silent_integrators",
    "common_reduction",
    "riccati_gamma",
    "riccati_gamma_output",
    "hinfsyn_check",
    "worst_case_peaks",
    "invariant_point_bound",
]
