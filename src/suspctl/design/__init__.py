"""Controller designs behind one protocol.

The first argument of every design entry point is the car: a
:class:`suspctl.model.CarModel` (``car_model(params)``: the validated parameters and
the plant built from them), or, where no geometry is needed, also a bare named-signal
``control.StateSpace`` plant.  Designs that need geometry (``sas_design``,
``sas_controller``, ``pd_cascade``, ``clipped_skyhook``, ``idt_for``,
``optimise_passive``) refuse a bare parameter set or plant with a ``TypeError`` naming
``car_model(params)``.

Every result satisfies :class:`Design` (the exceptions are the scheduled H∞ gain and
the constrained MPC, below): ``controller``, ``closed_loop``, ``timings``
(seconds by phase, ``"wall_s"`` the whole design) and ``close(plant)`` (the same
controller closed on another plant with the same signals, e.g.
``model.replace(sprung_mass=...).plant``).

Names say how the gains are found:

* ``*_design`` -- gains from a rule or a closed form: ``skyhook_design``,
  ``groundhook_design``, ``sas_design`` (given gains), ``lqr_design`` (Riccati)
  return a :class:`DesignResult`; ``pd_cascade`` (given PD gains) too, and
  ``clipped_skyhook`` returns a :class:`SemiActiveSkyhook` (nonlinear: its
  ``closed_loop`` is itself, simulated by its ``simulate``);
* ``tune_*`` -- gains searched numerically: ``tune_pd`` (differential evolution under
  step-response limits) returns a :class:`DesignResult`; ``tune_to_limits`` (a family
  scaled until a :class:`LimitSet` holds) returns a :class:`TunedToLimits`;
  ``pid_sweep`` (one gain swept) returns a :class:`PidStudy`;
* ``optimise_*`` -- a genetic algorithm over the car's own parameters:
  ``optimise_passive`` returns a :class:`PassiveResult` (no controller: an empty one;
  its ``closed_loop`` is the chosen car's plant; ``close(model)`` puts the chosen
  parameters on another :class:`~suspctl.model.CarModel`); :func:`study002_ga` is
  study 002's problem ready to run (a :class:`GaProblem`);
* ``hinf_*`` -- H∞ synthesis by LMIs: ``hinf_state_feedback`` and
  ``hinf_output_feedback`` return an :class:`HinfDesign` (a :class:`DesignResult`
  with the LMI bound and the achieved norm); ``hinf_scheduled`` returns a
  :class:`ScheduledHinfDesign`, a gain schedule ``K0 + θ K1`` with no single loop:
  ``close_at(plant, θ)`` closes it at one load and ``close(plant)`` at the plant's own
  θ, each returning an :class:`HinfDesign`; ``hinf_limited`` is the state feedback
  with travel, tyre-load and force limits on any car in one call (the largest energy
  the limits hold for: ``limited_energy_max``).

:mod:`suspctl.design.rules` holds the tuning rules the studies share (skyhook, SAS and
Bryson rules, modal mass and stiffness, study 004's heave PD, peak constraints, the
semi-active damper range).

Building blocks (``pid_controller``, ``sas_controller``, ``static_controller``,
``combine_controllers``) return a bare named ``control.StateSpace`` controller, and
``idt_*`` an :class:`IDT`.

Preview (:mod:`suspctl.design.preview`): ``preview_lqr_design`` -- a discrete LQ
preview design (state feedback plus feed-forward of the road ahead, from a look-ahead
sensor or the front axle) -- returns a :class:`PreviewDesign`, whose ``controller`` and
``closed_loop`` are discrete-time systems with the previewed road as input.
``preview_mpc`` (:mod:`suspctl.design.preview.mpc`) adds hard actuator and soft car limits to
the same model and returns a :class:`PreviewMpc`: the second exception to
:class:`Design` besides the scheduled H∞ -- a constrained MPC has no linear closed loop;
it is run step by step (``simulate`` on the linear car, ``simulate_nonlinear`` on
:mod:`suspctl.nonlinear`'s), and ``design`` is the preview LQR it equals while no limit
is active.

Layout, one sub-package per family (each re-exports its names; every public name is
also here):

* shared, at this level: :mod:`.result` (the :class:`Design` protocol, results and
  controller building blocks), :mod:`.rules` (the studies' tuning rules),
  :mod:`.limits` (limit sets and tuning a family to them);
* :mod:`.hinf` -- H∞ by LMIs: :mod:`~.hinf.generalised` (the generalised plant),
  :mod:`~.hinf.lmi` (the LMI machinery and the solver-status rule),
  :mod:`~.hinf.state_feedback`, :mod:`~.hinf.output_feedback`, :mod:`~.hinf.scheduled`,
  :mod:`~.hinf.limited`, :mod:`~.hinf.problems` (standard weighted problems) and
  :mod:`~.hinf.checks` (independent checks and bounds);
* :mod:`.velocity` -- velocity feedback: :mod:`~.velocity.skyhook`,
  :mod:`~.velocity.groundhook` and their shared :mod:`~.velocity.law`;
* :mod:`.passive` -- the GA over the car's own parameters: :mod:`~.passive.objectives`,
  :mod:`~.passive.ga`, :mod:`~.passive.problems`;
* :mod:`.pid` -- :mod:`~.pid.controller`, :mod:`~.pid.step` (the step responses a gain
  is judged by), :mod:`~.pid.sweep`, :mod:`~.pid.tune`;
* :mod:`.sas` -- :mod:`~.sas.cascade` (the SAS) and :mod:`~.sas.idt` (input decoupling);
* :mod:`.lqr` -- :mod:`~.lqr.riccati` (LQR on physical outputs, and the road-input
  helpers the preview, MPC and H∞ designs share);
* :mod:`.preview` -- designs that see the road ahead: :mod:`~.preview.model` (the
  preview-augmented model), :mod:`~.preview.lq` (preview LQR), :mod:`~.preview.simulate`
  (its sampled runs) and :mod:`~.preview.mpc` (the constrained MPC).

What makes a design implementable (estimators, sampled controllers, margins, C export)
is the next layer, :mod:`suspctl.implement`, not a design family.
"""

from . import rules
from .hinf.checks import hinfsyn_check, invariant_point_bound, riccati_gamma, riccati_gamma_output
from .hinf.generalised import GeneralisedPlant, generalised_plant
from .hinf.limited import hinf_limited, limited_energy_max
from .hinf.output_feedback import hinf_output_feedback
from .hinf.problems import (
    BENCHMARK_CAR,
    WeightedProblem,
    active_suspension_benchmark,
    weighted_quarter_car,
)
from .hinf.scheduled import ScheduledHinfDesign, hinf_scheduled
from .hinf.state_feedback import HinfDesign, PeakConstraint, PoleRegion, hinf_state_feedback
from .hinf.weights import comfort_band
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
from .passive.problems import GaProblem, study002_ga
from .pid import PidStudy, pid_controller, pid_sweep, tune_pd
from .preview import PreviewDesign, preview_lqr_design
from .preview.mpc import MpcLimits, PreviewMpc, preview_mpc
from .result import Design, DesignResult, combine_controllers, empty_controller, static_controller
from .sas.cascade import GAINS_003, SasGains, pd_cascade, sas_controller, sas_design
from .sas.idt import IDT, idt_for, idt_full, idt_pitch, idt_roll
from .velocity.groundhook import groundhook_design
from .velocity.skyhook import SemiActiveSkyhook, clipped_skyhook, skyhook_design

__all__ = [
    "rules",
    "Design", "DesignResult", "static_controller", "combine_controllers", "empty_controller",
    "IDT", "idt_for", "idt_full", "idt_pitch", "idt_roll",
    "pid_controller", "pid_sweep", "tune_pd", "PidStudy",
    "SasGains", "GAINS_003", "sas_controller", "sas_design", "pd_cascade",
    "skyhook_design", "clipped_skyhook", "SemiActiveSkyhook", "groundhook_design",
    "lqr_design", "lqr_weights", "road_invariant_sensors",
    "preview_lqr_design", "PreviewDesign", "preview_mpc", "PreviewMpc", "MpcLimits",
    "LimitSet", "LimitCheck", "TunedToLimits", "tune_to_limits", "simulate_scenario",
    "GeneralisedPlant", "generalised_plant", "HinfDesign", "PeakConstraint", "PoleRegion",
    "hinf_state_feedback", "hinf_output_feedback", "riccati_gamma", "invariant_point_bound",
    "comfort_band",
    "hinfsyn_check", "riccati_gamma_output", "WeightedProblem", "weighted_quarter_car",
    "active_suspension_benchmark", "BENCHMARK_CAR",
    "ScheduledHinfDesign", "hinf_scheduled", "hinf_limited", "limited_energy_max",
    "optimise_passive", "GaProblem", "study002_ga", "PassiveResult", "Objective", "Constraint", "Bump", "TimeRoad",
    "RandomRoad", "NonlinearRoad", "knee_point", "evaluate_objectives",
]
