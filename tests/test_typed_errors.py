"""Typed errors of analysis, uncertain and nonlinear helpers: the type callers catch
and a message that names the fix."""

import pytest

from suspctl.analysis import modes
from suspctl.errors import InvalidRangeError, UnknownNameError
from suspctl.params import QuarterCar
from suspctl.signals import base_of, corner_of, signal_name
from suspctl.uncertain import Range, UncertainCar, positive_count, sample, sample_count

CAR = QuarterCar(sprung_mass=250.0, unsprung_mass=30.0, spring_stiffness=16e3, damping=1e3,
                 tyre_stiffness=160e3)


def test_unknown_mode_name_is_an_unknown_name_error_listing_the_modes():
    m = modes(CAR)
    with pytest.raises(UnknownNameError, match=r"unknown damped mode 'pitch'; valid: heave, wheel hop") as err:
        m.find("pitch")
    assert isinstance(err.value, KeyError)  # old `except KeyError` still catches it


def test_mode_index_past_the_last_match_names_the_index_and_the_modes():
    with pytest.raises(UnknownNameError, match=r"index of the damped 'heave' modes.* 5; valid: 0$"):
        modes(CAR).find("heave", index=5)


@pytest.mark.parametrize("n", [0, -3, 2.5, True])
def test_a_count_that_is_not_a_positive_integer_says_so(n):
    with pytest.raises(InvalidRangeError, match="positive integer|at least one"):
        positive_count(n, "samples")


def test_sample_count_is_the_number_of_rows_sample_draws():
    car = UncertainCar(CAR, [Range.tolerance("sprung_mass", 0.1),
                                      Range.tolerance("spring_stiffness", 0.2)])
    for method, n in [("random", 7), ("lhs", 5), ("vertices", None), ("grid", None)]:
        assert sample_count(car, n, method, levels=3) == len(sample(car, n, method, levels=3))
    assert sample_count(car, None, "vertices") == 4
    assert sample_count(car, None, "grid", levels=3) == 9


@pytest.mark.parametrize("base, corner, name", [("travel", "fl", "travel_fl"),
                                                ("tyre_force", "", "tyre_force"),
                                                ("lift_off", "rear", "lift_off_rear")])
def test_suffixed_builds_what_corner_of_and_base_of_parse(base, corner, name):
    assert signal_name(base, corner) == name
    assert corner_of(name) == corner and base_of(name) == base


def test_unknown_comfort_weighting_lists_the_valid_ones_and_stays_a_value_error():
    from suspctl.analysis.comfort import weighting

    with pytest.raises(UnknownNameError, match=r"unknown ISO 2631-1 weighting 'Wz'; valid: Wk, Wd"):
        weighting("Wz")
    with pytest.raises(ValueError):  # what callers caught before
        weighting("Wz")
