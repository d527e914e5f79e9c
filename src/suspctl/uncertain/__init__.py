"""Uncertain cars and reproducible samples of them.

An uncertain car (:mod:`.car`) is a validated parameter set plus ranges for named
quantities; :mod:`.sampling` gives reproducible samples of it.
"""

from .car import Choice, Range, UncertainCar, sample_bytes, structured_rows
from .sampling import (
    METHODS,
    SEED_BLOCK,
    Samples,
    positive_count,
    sample,
    sample_count,
    sample_rows,
)

__all__ = [
    "Range",
    "Choice",
    "UncertainCar",
    "Samples",
    "sample",
    "sample_rows",
    "sample_count",
    "structured_rows",
    "sample_bytes",
    "positive_count",
    "SEED_BLOCK",
    "METHODS",
]
