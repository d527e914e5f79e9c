"""Closed-loop specs of the SUV study as a pytest test: ``pytest examples/suv``.

The designs are made once per module (the H-infinity LMI takes a few seconds); every
spec is checked on the left-side bump the report shows, and the robustness hook is
checked to hand ``suspctl robust`` what it needs.
"""

import importlib.util
from pathlib import Path

import pytest

from suspctl.plants import static_tyre_loads
from suspctl.specs import ForceLimit, PeakTravel, Stable, TyreLoadRatio, assert_specs

HERE = Path(__file__).parent
_spec = importlib.util.spec_from_file_location("suv_study", HERE / "suv_study.py")
study = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(study)


@pytest.fixture(scope="module")
def car():
    return study.load_car().params


@pytest.fixture(scope="module")
def designs(car):
    return study.designs(car)


@pytest.mark.parametrize("name", ["skyhook", "LQR", "H∞"])
def test_active_designs_meet_the_specs_on_a_left_bump(car, designs, name):
    bump = study.bump_left(car)
    assert_specs(designs[name], [Stable(), PeakTravel(study.STROKE, bump),
                                 ForceLimit(study.FORCE, bump),
                                 TyreLoadRatio(static_tyre_loads(car), bump)])


def test_the_robustness_hook_exports_every_design_and_scenario():
    ds = study.export_designs(fast=True)
    assert set(ds.designs) == {"passive", "skyhook", "LQR", "H∞"}
    assert [sc.bump_side for sc in ds.scenarios] == ["left", "both"]
    assert ds.scenarios[1].coherence.model == "rational"
