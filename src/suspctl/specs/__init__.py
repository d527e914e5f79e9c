"""Declarative closed-loop specifications, evaluated on any closed loop.

A spec names what is measured, on which test (:class:`Scenario`: a road, a duration,
a speed), and the limit.  :func:`evaluate_specs` returns one :class:`SpecRow`
``(id, description, value, limit, passed)`` per spec -- the same rows a report prints
and a test asserts with :func:`assert_specs`, whose failure message lists every
failing row.  Scenarios are simulated once per closed loop and shared by the specs
that use them.

>>> from suspctl import plants, presets, roads
>>> from suspctl.specs import PeakTravel, Scenario, Stable, evaluate_specs
>>> car = plants.plant(presets.get("study002").params)
>>> bump = Scenario("bump", roads.HalfSineBump(0.05, 1.0), duration=3.0, speed=10.0)
>>> rows = evaluate_specs(car, [Stable(), PeakTravel(0.08, bump)])
>>> [(r.id, r.passed) for r in rows]
[('stable', True), ('peak.travel', True)]

The package holds one job per module: :mod:`~suspctl.specs.base` (the Spec protocol
and its SpecRow), :mod:`~suspctl.specs.time_domain` (the specs measured on poles and
responses), :mod:`~suspctl.specs.margins` (gain and phase margins at an actuator) and
:mod:`~suspctl.specs.evaluate` (evaluating a list of specs).  Every name is importable
from ``suspctl.specs`` as before.
"""

from ..display import format_rows
from ..scenario import Scenario
from .base import Spec, SpecRow
from .evaluate import SpecResults, assert_specs, evaluate_specs, planned_ids
from .margins import GainMargin, PhaseMargin
from .time_domain import (
    ComfortLimit,
    ForceLimit,
    OutputLimit,
    Overshoot,
    PeakLimit,
    PeakTravel,
    RmsLimit,
    SettlingTime,
    Stable,
    TyreLoadRatio,
    WorstPeak,
)

__all__ = [
    "Scenario",
    "SpecRow",
    "Spec",
    "Stable",
    "Overshoot",
    "SettlingTime",
    "OutputLimit",
    "RmsLimit",
    "PeakLimit",
    "WorstPeak",
    "PeakTravel",
    "TyreLoadRatio",
    "ForceLimit",
    "GainMargin",
    "PhaseMargin",
    "ComfortLimit",
    "SpecResults",
    "evaluate_specs",
    "planned_ids",
    "assert_specs",
    "format_rows",
]
