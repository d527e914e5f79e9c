"""One import path for the robustness analysis of any design over an uncertain car.

The parts live in modules of one job each -- :mod:`.requirements` (metrics and
specs), :mod:`.settings` (:class:`Analysis`), :mod:`.metric_groups` (the batched
metric groups), :mod:`.jobs` (job plumbing), :mod:`.montecarlo` (:func:`analyse`,
:func:`evaluate`), :mod:`.worstcase` (:func:`worst_case`) -- and are re-exported here,
so ``suspctl.robustness.analysis.X`` keeps working.

:func:`analyse` closes the design's controller on every sampled plant (one batched
closed loop per chunk, :func:`~suspctl.robustness.batch.close_batch`) and computes per
sample

* ``stable`` (1/0), ``worst_damping`` (smallest damping ratio of the closed-loop
  poles), ``spectral_abscissa`` [1/s];
* on the ISO 8608 random road of the sample's class and speed, by one batched
  Lyapunov solve per chunk (:class:`~suspctl.robustness.batch.RoadFilter`; left and
  right tracks related by :attr:`Analysis.coherence`):
  ``rms_heave_acc`` [m/s²], ``rms_heave_acc_wk`` (ISO 2631-1 Wk weighted, by a
  Sylvester cascade through the weighting filter), ``rms_pitch_acc`` and
  ``rms_roll_acc`` [rad/s²] (NaN on a car without that motion), ``rms_travel`` [m]
  and ``rms_tyre_load_ratio`` [-] (worst corner), ``rms_force`` [N] (largest actuator);
* on a stated deterministic road (:attr:`Analysis.bump`, under the wheels of
  :attr:`Analysis.bump_side`, at :attr:`Analysis.speed` or else the sample's speed), by
  one :func:`suspctl.simulate_batch` per chunk: ``peak_tyre_load_ratio`` (largest
  dynamic tyre force over the static wheel load of the sample, worst corner),
  ``peak_tyre_force`` [N], ``peak_travel`` [m], ``peak_force`` [N],
  ``peak_heave_acc`` [m/s²], ``peak_pitch`` and ``peak_roll`` [rad];
* ``gamma``: the H-infinity norm of the performance channel -- every road velocity
  input, independently, to the design's weighted performance outputs -- by a batched
  certified search (:func:`~suspctl.robustness.batch.hinf_norm_batch`).  A
  displacement-form loop ``G(s)`` is taken from road velocity as
  ``(G(s) - G(0)) / s``: its dynamic response.  Its static part ``G(0)`` -- the
  weighted outputs per metre of constant road height, which a velocity norm would
  call infinite (a ramp road grows it without bound, a real road is bounded) -- is
  ``static_gain`` [1/m] (σ_max of ``G(0)``; 0 for a velocity-form loop).  A design
  whose static road-height gain is zero on the nominal car (an H-infinity design on
  deflection coordinates) keeps ``gamma`` = its achieved norm there; when a varied
  tyre stiffness makes ``G(0)`` nonzero, ``gamma`` stays the dynamic norm and
  ``static_gain`` says how large the static part has become.

Unstable samples get ``inf`` for every response metric (they fail every spec).

:func:`worst_case` finds the worst case like MATLAB's ``wcgain``: every vertex of the
uncertainty box, then a bounded pattern search from the worst vertex (each poll of
``±step`` along every continuous axis is one batch; the step halves when no poll is
worse); the result says which step found it.
"""

from __future__ import annotations

from .jobs import _chunk_task, _Job, _job, _run, _scheduled_job, passive_design  # noqa: F401
from .metric_groups import _analyse_values, _static_loads, _wk_variance  # noqa: F401
from .montecarlo import (
    RobustResult,
    analyse,
    analysis_bytes,
    check_analysis_memory,
    evaluate,
)
from .requirements import GROUPS, METRICS, Requirement
from .settings import BUMP_SIDES, Analysis
from .worstcase import WorstCase, worst_case, worst_versus

__all__ = [
    "Analysis",
    "Requirement",
    "RobustResult",
    "WorstCase",
    "analyse",
    "evaluate",
    "worst_case",
    "worst_versus",
    "passive_design",
    "METRICS",
    "GROUPS",
    "BUMP_SIDES",
    "analysis_bytes",
    "check_analysis_memory",
]
