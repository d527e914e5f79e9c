"""Closed-loop specs of the pickup study as a pytest test: ``pytest examples/pickup``."""

import importlib.util
from pathlib import Path

import pytest

from suspctl import presets, roads
from suspctl.plants import static_tyre_loads
from suspctl.specs import (
    ComfortLimit,
    PeakTravel,
    Scenario,
    Stable,
    TyreLoadRatio,
    assert_specs,
)

HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location("pickup_study", HERE / "pickup_study.py")
study = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(study)


@pytest.fixture(scope="module")
def car():
    return presets.load(HERE / "pickup.toml").params


@pytest.mark.parametrize("name", ["LQR", "H∞"])
def test_active_designs_meet_the_specs(car, name):
    _, _, active = study.designs(car)
    bump = Scenario("bump", roads.CosineBump(0.05, 2.0), duration=3.0, speed=study.SPEED)
    assert_specs(active[name], [Stable(), PeakTravel(study.STROKE, bump),
                                TyreLoadRatio(static_tyre_loads(car), bump),
                                ComfortLimit(1.0, bump)])
