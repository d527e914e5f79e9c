"""suspctl: a control-design workbench for vehicle suspensions.

Data flows one way: parameters (:mod:`suspctl.params`, :mod:`suspctl.presets`) ->
plants (:mod:`suspctl.plants`) -> roads and simulation (:mod:`suspctl.roads`,
:mod:`suspctl.sim`, :mod:`suspctl.covariance`) -> designs -> closed loops -> analysis
(:mod:`suspctl.analysis`) -> plots and reports.
"""

from . import params, plants, presets, roads, signals
from .sim import simulate, simulate_batch

__version__ = "0.1.0"

__all__ = ["params", "plants", "presets", "roads", "signals", "simulate", "simulate_batch",
           "__version__"]
