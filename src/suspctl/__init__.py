"""suspctl: a control-design workbench for vehicle suspensions.

Data flows one way: parameters (:mod:`suspctl.params`, :mod:`suspctl.presets`) ->
plants (:mod:`suspctl.plants`) -> designs -> closed loops -> simulation and analysis
(:mod:`suspctl.analysis`) -> reports.
"""

from . import params, plants, presets, signals

__version__ = "0.1.0"

__all__ = ["params", "plants", "presets", "signals", "__version__"]
