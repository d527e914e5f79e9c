"""Passive-parameter optimisation by genetic algorithms.

The package holds the objectives and constraints on a road (:mod:`.objectives`), the GA
and its Pareto front (:mod:`.ga`), and the studies' problems ready to run
(:mod:`.problems`).
"""

from .ga import PassiveResult, knee_point, optimise_passive
from .objectives import (
    Bump,
    Constraint,
    NonlinearRoad,
    Objective,
    RandomRoad,
    TimeRoad,
    evaluate_objectives,
    output_name,
)
from .problems import GaProblem, study002_ga

__all__ = ["Bump", "TimeRoad", "NonlinearRoad", "RandomRoad", "Objective", "Constraint",
           "PassiveResult", "optimise_passive", "knee_point", "output_name",
           "evaluate_objectives", "GaProblem", "study002_ga"]
