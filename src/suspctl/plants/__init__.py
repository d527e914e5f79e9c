"""Plant models as named :class:`control.StateSpace` systems (see :mod:`.models`)."""

from ._assembly import SecondOrderModel, StateMatrices
from .batch import PlantBatch, plant_batch, replace_field
from .models import (
    full_car,
    full_car_mechanics,
    half_car_pitch,
    half_car_pitch_mechanics,
    half_car_roll,
    half_car_roll_mechanics,
    mechanics,
    plant,
    quarter_car,
    quarter_car_mechanics,
)

__all__ = [
    "SecondOrderModel",
    "StateMatrices",
    "PlantBatch",
    "plant_batch",
    "replace_field",
    "quarter_car",
    "half_car_pitch",
    "half_car_roll",
    "full_car",
    "quarter_car_mechanics",
    "half_car_pitch_mechanics",
    "half_car_roll_mechanics",
    "full_car_mechanics",
    "mechanics",
    "plant",
]
