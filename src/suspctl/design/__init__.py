"""Controller designs; each returns a :class:`DesignResult` (controller, closed loop,
gains, sensors, info)."""

from .generalised import GeneralisedPlant, generalised_plant
from .groundhook import groundhook_design
from .hinf import HinfDesign, PeakConstraint, PoleRegion, hinf_state_feedback
from .hinf_checks import hinfsyn_check, invariant_point_bound, riccati_gamma, riccati_gamma_output
from .hinf_output import hinf_output_feedback
from .hinf_problems import WeightedProblem, weighted_quarter_car
from .hinf_scheduled import ScheduledHinfDesign, hinf_scheduled
from .idt import IDT, idt_for, idt_full, idt_pitch, idt_roll
from .limits import LimitCheck, LimitSet, TunedToLimits, simulate_scenario, tune_to_limits
from .lqr import lqr_design, lqr_weights, road_invariant_sensors
from .passive import (
                   Bump,
                   Constraint,
                   NonlinearRoad,
                   Objective,
                   PassiveResult,
                   RandomRoad,
                   TimeRoad,
                   evaluate_objectives,
                   knee_point,
                   optimise_passive,
)
from .pid import PidStudy, pid_controller, pid_sweep, tune_pd
from .result import DesignResult, combine_controllers, static_controller
from .sas import GAINS_003, SasGains, pd_cascade, sas_controller, sas_design
from .skyhook import SemiActiveSkyhook, clipped_skyhook, skyhook_design

__all__ = [
    "DesignResult", "static_controller", "combine_controllers",
    "IDT", "idt_for", "idt_full", "idt_pitch", "idt_roll",
    "pid_controller", "pid_sweep", "tune_pd", "PidStudy",
    "SasGains", "GAINS_003", "sas_controller", "sas_design", "pd_cascade",
    "skyhook_design", "clipped_skyhook", "SemiActiveSkyhook", "groundhook_design",
    "lqr_design", "lqr_weights", "road_invariant_sensors",
    "LimitSet", "LimitCheck", "TunedToLimits", "tune_to_limits", "simulate_scenario",
    "GeneralisedPlant", "generalised_plant", "HinfDesign", "PeakConstraint", "PoleRegion",
    "hinf_state_feedback", "hinf_output_feedback", "riccati_gamma", "invariant_point_bound",
    "hinfsyn_check", "riccati_gamma_output", "WeightedProblem", "weighted_quarter_car",
    "ScheduledHinfDesign", "hinf_scheduled",
    "optimise_passive", "PassiveResult", "Objective", "Constraint", "Bump", "TimeRoad",
    "RandomRoad", "NonlinearRoad", "knee_point", "evaluate_objectives",
]
