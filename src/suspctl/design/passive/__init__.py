"""Passive-parameter optimisation by genetic algorithms: objectives on the car's own
parameters, the GA and its Pareto front, and the studies' problems ready to run.
"""
from .ga import (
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
    output_name,
)
from .problems import GaProblem, study002_ga

__all__ = ["Bump", "TimeRoad", "NonlinearRoad", "RandomRoad", "Objective", "Constraint",
           "PassiveResult", "optimise_passive", "knee_point", "output_name",
           "evaluate_objectives", "GaProblem", "study002_ga"]
