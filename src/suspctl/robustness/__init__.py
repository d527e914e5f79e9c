"""Robustness at scale: any design over an uncertain car, in chunks, on Dask or not.

* :mod:`suspctl.uncertain` -- uncertain cars and their samples;
* :mod:`.analysis` -- Monte Carlo metrics, yield, worst case (vertices + local search),
  one import path for the modules that hold them: :mod:`.requirements` (metrics and
  specs), :mod:`.settings` (:class:`Analysis`), :mod:`.metric_groups` (batched metric
  groups), :mod:`.jobs` (job plumbing), :mod:`.montecarlo` (:func:`analyse`),
  :mod:`.worstcase` (:func:`worst_case`);
* :mod:`.randomroad` -- random-road variances with the rear wheels' delay exact;
* :mod:`.batch` -- batched closed loops, the random road as a filter, batched H∞ norms;
* :mod:`suspctl.executor` -- in-process, ``"local"`` LocalCluster, or any Dask scheduler;
* :mod:`.plan` -- :class:`DesignSet`, what a study's ``export_designs(fast)`` hands to
  ``suspctl robust`` (and ``suspctl export``).
"""

from ..executor import CONNECT_TIMEOUT, connect, run_chunks
from .analysis import (
                       BUMP_SIDES,
                       GROUPS,
                       METRICS,
                       Analysis,
                       Requirement,
                       RobustResult,
                       WorstCase,
                       analyse,
                       check_analysis_memory,
                       evaluate,
                       passive_design,
                       worst_case,
                       worst_versus,
)
from .batch import (
                       COHERENCE_MODELS,
                       Coherence,
                       RoadFilter,
                       close_batch,
                       hinf_norm_batch,
                       sampled_plants,
)
from .plan import HOOK, DesignSet, design_sets, exported_designs

__all__ = [
    "Analysis", "Requirement", "RobustResult", "WorstCase", "analyse", "evaluate",
    "worst_case", "worst_versus", "passive_design", "GROUPS", "METRICS", "BUMP_SIDES",
    "RoadFilter", "Coherence", "COHERENCE_MODELS", "close_batch", "hinf_norm_batch", "sampled_plants",
    "run_chunks", "connect", "CONNECT_TIMEOUT", "DesignSet", "design_sets", "exported_designs",
    "HOOK",
    "check_analysis_memory",
]
