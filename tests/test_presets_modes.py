import numpy as np
import pytest

from suspctl import presets
from suspctl.analysis import modes
from suspctl.errors import UnknownNameError
from suspctl.params import FullCar, HalfCarPitch, HalfCarRoll, QuarterCar


def test_names_and_unknown_name_lists_valid_ones():
    names = presets.names()
    assert names == sorted(names)
    for required in ("study000", "study000_absorber", "study001", "study002", "study002_case3",
                     "study003", "study004"):
        assert required in names
    with pytest.raises(KeyError) as err:
        presets.get("study005")
    assert isinstance(err.value, UnknownNameError)
    for n in names:
        assert n in str(err.value)


def test_presets_record_source_and_assumptions(preset):
    assert preset.source and len(preset.source) > 20
    assert isinstance(preset.params, (QuarterCar, HalfCarPitch, HalfCarRoll, FullCar))
    if preset.study is not None:
        assert preset.source == presets.SOURCES[preset.study]


@pytest.mark.parametrize("name, words", [
    ("study001", ["Pitch inertia", "Roll inertia", "Seat stiffness", "Track width"]),
    ("study003", ["Front distance"]),
    ("study004", ["Track width", "roll inertia"]),
    ("study000", ["Seat position"]),
    ("study000_absorber", ["Absorber attachment"]),
])
def test_omitted_values_are_named_assumptions(name, words):
    text = " ".join(presets.get(name).assumptions)
    for w in words:
        assert w in text, w


def test_study003_front_distance_follows_from_the_wheelbase():
    car = presets.get("study003").params
    assert car.wheelbase == pytest.approx(3.1)
    assert car.rear_distance == 1.7


def test_study002_presets_honour_the_thesis_ties():
    for name in ("study002", "study002_case1", "study002_case2", "study002_case3"):
        car = presets.get(name).params
        # printed m2 = 34.9 kg is m1/10 = 34.99 kg truncated to one decimal
        assert car.sprung_mass / 10 == pytest.approx(car.unsprung_mass, abs=0.1)
        assert car.tyre_stiffness == pytest.approx(12 * car.spring_stiffness, rel=1e-6)


def test_modes_are_named_sorted_and_complete(preset):
    result = modes(preset.params)
    f = [m.frequency_hz for m in result.damped]
    assert f == sorted(f)
    names = {m.name for m in result.damped}
    assert {"heave", "wheel hop"} <= names
    p = preset.params
    if isinstance(p, (HalfCarPitch, FullCar)):
        assert "pitch" in names
    if isinstance(p, (HalfCarRoll, FullCar)):
        assert "roll" in names
    if getattr(p, "seat", None) is not None:
        assert "seat" in names
    if getattr(p, "absorber", None) is not None:
        assert "absorber" in names
    for m in result.damped:
        assert 0 < m.damping_ratio <= 1
        assert sum(m.energy.values()) == pytest.approx(1.0)
        assert max(abs(v) for v in m.shape.values()) == pytest.approx(1.0)
    assert len(result.undamped) == len(result.dofs)


def test_damped_modes_of_a_lightly_damped_car_are_near_the_undamped_ones():
    result = modes(presets.get("study003").params)
    for m in result.damped:
        assert m.frequency_hz == pytest.approx(result.undamped_partner(m).frequency_hz, rel=0.01)


def test_quarter_car_damping_ratio_against_hand_calculation():
    # with a rigid tyre the body mode is a 1-DOF oscillator: zeta = c / (2 sqrt(k m))
    car = QuarterCar(sprung_mass=250.0, unsprung_mass=30.0, spring_stiffness=16e3,
                     damping=1e3, tyre_stiffness=1e9)
    body = modes(car).find("heave")
    assert body.damping_ratio == pytest.approx(1e3 / (2 * np.sqrt(16e3 * 250.0)), rel=1e-3)
    assert body.frequency_hz == pytest.approx(np.sqrt(16e3 / 250.0) / (2 * np.pi), rel=1e-3)


def test_modes_of_a_state_space_name_states_by_dof():
    from suspctl.plants import mechanics, plant

    car = presets.get("study001").params
    by_model = modes(car)
    by_ss = modes(plant(car), mechanics_model=mechanics(car))
    assert [m.name for m in by_ss] == [m.name for m in by_model]
    np.testing.assert_allclose([m.frequency_hz for m in by_ss],
                               [m.frequency_hz for m in by_model], rtol=1e-9)
    print(by_model.table())
