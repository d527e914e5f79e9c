"""The signal vocabulary: names built and parsed in one place (suspctl.signals)."""

import pytest

from suspctl import presets, roads
from suspctl.design import NonlinearRoad, TimeRoad
from suspctl.plants import PlantBatch, StateMatrices, plant, plant_batch
from suspctl.scenario import Scenario
from suspctl.signals import (
    CORNER_SETS,
    base_of,
    corner_of,
    corners_of,
    force_input,
    force_inputs_of,
    front_of,
    is_road_input,
    is_velocity_road,
    road_input,
    road_inputs_of,
    signal_name,
)
from suspctl.specs import Scenario as SpecScenario


@pytest.mark.parametrize("base, corner, name", [
    ("travel", "fl", "travel_fl"), ("travel", "", "travel"), ("road_vel", "rear", "road_vel_rear"),
    ("tyre_force", "left", "tyre_force_left"),
])
def test_signal_name_round_trips_through_base_and_corner(base, corner, name):
    assert signal_name(base, corner) == name
    assert (base_of(name), corner_of(name)) == (base, corner)


def test_inputs_named_as_every_plant_names_them():
    for preset in ("study002", "study003", "study004", "study000"):
        p = plant(presets.get(preset).params, road="velocity")
        corners = corners_of(p.input_labels)
        assert corners in CORNER_SETS.values()
        assert [road_input(c, velocity=True) for c in corners] == road_inputs_of(p.input_labels)
        assert all(force_input(c) in p.input_labels for c in corners)
        assert all(is_velocity_road(n) for n in road_inputs_of(p.input_labels))


def test_road_inputs_are_told_from_other_inputs():
    assert is_road_input("road") and is_road_input("road_vel_rr") and is_road_input("road_left")
    assert not is_road_input("force_fl") and not is_road_input("roadster")
    assert not is_velocity_road("road_fl")


def test_force_inputs_are_the_actuators_of_every_plant_and_not_a_command():
    for preset in ("study002", "study003", "study004", "study000"):
        p = plant(presets.get(preset).params)
        assert force_inputs_of(p.input_labels) == [force_input(c)
                                                   for c in corners_of(p.input_labels)]
    assert force_inputs_of(["road_w", "force_cmd", "force_rl", "force"]) == ["force_rl", "force"]


def test_front_of_a_rear_signal_and_a_clear_error_for_a_front_one():
    assert front_of("road_vel_rl") == "road_vel_fl"
    assert front_of("road_rear") == "road_front"
    with pytest.raises(ValueError, match="not a rear-corner signal"):
        front_of("road_fl")


def test_one_scenario_class_behind_specs_and_passive_design():
    bump = roads.HalfSineBump(0.05, 1.0)
    assert SpecScenario is Scenario
    lin = TimeRoad(bump, duration=2.0, speed=10.0, road="velocity")
    assert isinstance(lin, Scenario) and lin.form == "velocity" and not lin.nonlinear
    assert lin.road is bump
    from suspctl.nonlinear import Limits

    nl = NonlinearRoad(bump, duration=2.0, limits=Limits(), speed=10.0)
    assert isinstance(nl, Scenario) and nl.nonlinear
    with pytest.raises(ValueError, match="form"):
        Scenario("x", bump, form="speed")
    with pytest.raises(TypeError, match="Profile"):
        Scenario("x", "bump")


def test_plant_batch_is_state_matrices_with_a_name():
    b = plant_batch([presets.get("study002").params] * 3)
    assert isinstance(b, PlantBatch) and isinstance(b, StateMatrices)
    assert len(b) == 3 and b.A.shape[1:] == (4, 4)
