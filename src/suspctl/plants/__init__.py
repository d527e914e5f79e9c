"""Plant models as named :class:`control.StateSpace` systems (see :mod:`.models`).

Modules: :mod:`.models` (the builders: quarter car, half cars, full car),
:mod:`._assembly` (springs, dampers and masses -> second-order form -> state space),
:mod:`._common` (the corner and body pieces every builder shares), :mod:`.batch`
(stacks of plants for populations of designs), :mod:`.statics` (static tyre loads:
the car's equilibrium under gravity, the one definition every tyre-load figure uses).
"""

from . import models
from ._assembly import SecondOrderModel, StateMatrices
from .batch import PlantBatch, plant_batch, replace_field
from .models import *  # noqa: F403 -- the builders, listed once in models.__all__
from .statics import static_tyre_deflections, static_tyre_load_array, static_tyre_loads

__all__ = [
    "SecondOrderModel",
    "StateMatrices",
    "PlantBatch",
    "plant_batch",
    "replace_field",
    "static_tyre_loads",
    "static_tyre_load_array",
    "static_tyre_deflections",
    *models.__all__,
]
