import itertools
import math

import numpy as np
import pytest
import scipy.signal

from suspctl import presets, roads
from suspctl.plants import full_car, half_car_pitch, half_car_roll, quarter_car
from suspctl.sim import time_vector

QC = presets.get("study002").params


def test_speed_helpers():
    assert roads.kmh(36.0) == pytest.approx(10.0)
    assert roads.to_kmh(10.0) == pytest.approx(36.0)
    with pytest.raises(ValueError, match="speed"):
        roads.kmh(-5)


@pytest.mark.parametrize("make, name", [
    (lambda: roads.Step(0.0), "Step.height_m"),
    (lambda: roads.Step(math.nan), "Step.height_m"),
    (lambda: roads.HalfSineBump(0.1, 0.0), "HalfSineBump.length"),
    (lambda: roads.HalfSineBump(0.1, -1.0), "HalfSineBump.length"),
    (lambda: roads.CubicStepBump(0.05, math.inf), "CubicStepBump.rise"),
    (lambda: roads.Sine(0.05, -1.0), "Sine.period"),
    (lambda: roads.PulseTrain(0.05, 2.0, 1.0), "PulseTrain.width"),
    (lambda: roads.Square(math.nan, 1.0), "Square.amplitude"),
    (lambda: roads.Triangle(0.05, 0.0), "Triangle.period"),
    (lambda: roads.GaussianPulse(0.05, -0.2), "GaussianPulse.width"),
    (lambda: roads.ISO8608("C", n_min=-1.0), "ISO8608.n_min"),
    (lambda: roads.Sine(0.05, 1.0, domain="distance"), "Sine.domain"),
    (lambda: roads.Sine(0.05, 1.0, ramp_in=-1.0), "Sine.ramp_in"),
    (lambda: roads.Sine(0.05, 1.0, cycles=0), "Sine.cycles"),
    (lambda: roads.CubicStepBump(0.05, 0.1, fall=-0.1), "CubicStepBump.fall"),
    (lambda: roads.ISO8608("C", fade_in=-5.0), "ISO8608.fade_in"),
    (lambda: roads.Step("0.1"), "Step.height_m"),
])
def test_bad_profile_values_raise_naming_them(make, name):
    with pytest.raises(ValueError, match=name.replace(".", r"\.")):
        make()


def test_profile_fields_carry_units_and_are_coerced_to_float():
    from suspctl.params import units

    bump = roads.CubicStepBump(1, 2)
    assert bump.fall == 2.0 and isinstance(bump.height_m, float)
    assert units(roads.HalfSineBump(0.05, 1.0))["height_m"] == "m"
    assert units(roads.ISO8608("C"))["n_min"] == "cycles/m"


def test_unknown_iso_class_lists_valid_ones():
    with pytest.raises(ValueError, match="unknown ISO 8608 road class 'Z'; valid: A, B"):
        roads.ISO8608("Z")


def test_profiles_have_the_advertised_shape():
    x = np.linspace(-1, 3, 4001)
    bump = roads.HalfSineBump(0.1, 2.0, at=0.5).height(x)
    assert bump.max() == pytest.approx(0.1, rel=1e-6)
    assert x[np.argmax(bump)] == pytest.approx(1.5, abs=1e-3)
    assert bump[x < 0.5].max() == 0 and bump[x > 2.5].max() == 0
    adams = roads.CubicStepBump(0.05, 0.25, at=0.0).height(np.array([0, 0.125, 0.25, 0.375, 0.5, 0.6]))
    np.testing.assert_allclose(adams, [0, 0.025, 0.05, 0.025, 0, 0], atol=1e-15)
    g = roads.GaussianPulse(0.04, 0.3, at=1.0)
    assert g.height(1.0) == pytest.approx(0.04)
    assert g.height(1.3) == pytest.approx(0.04 * math.exp(-0.5))
    sq = roads.Square(0.02, 1.0).height(np.array([0.1, 0.6, 1.1]))
    np.testing.assert_allclose(sq, [0.02, -0.02, 0.02])
    tri = roads.Triangle(0.03, 1.0).height(np.array([0.0, 0.25, 0.5, 0.75]))
    np.testing.assert_allclose(tri, [0, 0.03, 0, -0.03], atol=1e-15)
    pulse = roads.PulseTrain(0.01, 0.2, 1.0, count=2).height(np.array([0.1, 0.5, 1.1, 2.1]))
    np.testing.assert_allclose(pulse, [0.01, 0, 0.01, 0])


@pytest.mark.parametrize("profile", [
    roads.HalfSineBump(0.1, 2.0, at=0.3), roads.CubicStepBump(0.05, 0.4, domain="space"),
    roads.Sine(0.02, 3.0), roads.Triangle(0.02, 2.0), roads.GaussianPulse(0.05, 0.4, at=1),
    roads.ISO8608("D", seed=4, fade_in=2.0),
])
def test_slope_is_the_derivative_of_height(profile):
    from scipy.integrate import cumulative_trapezoid

    x = np.linspace(0.01, 4.0, 16001)
    h = profile.height(x)
    slope = profile.slope(x)
    integrated = cumulative_trapezoid(slope, x, initial=0.0)
    # the trapezoid rule errs by at most ~|slope jump| * dx at a kink (bump edges)
    tol = 2 * np.abs(slope).max() * (x[1] - x[0])
    assert np.abs(integrated - (h - h[0])).max() < tol
    assert np.abs(integrated - (h - h[0])).max() < 1e-3 * np.abs(h).max()


def test_rear_wheels_see_the_front_road_one_wheelbase_later():
    car = presets.get("study003").params
    plant = half_car_pitch(car)
    v = roads.kmh(40)
    t = time_vector(3.0, 1e-3)
    u = roads.road_inputs(plant, t, roads.Step(0.05, at=10.0), speed=v, wheelbase=car.wheelbase)
    front, rear = u["road_front"], u["road_rear"]
    delay = car.wheelbase / v
    k_front = np.argmax(front > 0)
    k_rear = np.argmax(rear > 0)
    assert abs((k_rear - k_front) - delay / 1e-3) <= 1.0  # exact to one sample
    smooth = roads.road_inputs(plant, t, roads.HalfSineBump(0.05, 2.0, at=5.0), speed=v,
                               wheelbase=car.wheelbase)
    np.testing.assert_allclose(smooth["road_rear"],
                               roads.HalfSineBump(0.05, 2.0, at=5.0).height(v * (t - delay)))


def test_full_car_tracks_identical_independent_and_one_sided():
    car = presets.get("study001").params
    plant = full_car(car)
    t = time_vector(2.0, 1e-3)
    left = roads.ISO8608("C", seed=1)
    same = roads.road_inputs(plant, t, left, speed=20.0, wheelbase=car.wheelbase)
    np.testing.assert_array_equal(same["road_fl"], same["road_fr"])
    indep = roads.road_inputs(plant, t, left, speed=20.0, wheelbase=car.wheelbase,
                              right=roads.ISO8608("C", seed=2))
    assert np.corrcoef(indep["road_fl"], indep["road_fr"])[0, 1] < 0.9
    roll = half_car_roll(presets.get("study004").params)
    one = roads.road_inputs(roll, t, roads.CubicStepBump(0.05, 0.25), right=None)
    assert one["road_left"].max() == pytest.approx(0.05, rel=1e-3)
    assert np.all(one["road_right"] == 0)


def test_road_mapping_errors_are_clear():
    car = presets.get("study003").params
    plant = half_car_pitch(car)
    t = time_vector(1.0, 1e-3)
    with pytest.raises(ValueError, match="wheelbase"):
        roads.road_inputs(plant, t, roads.Step(0.05))
    with pytest.raises(ValueError, match="speed"):
        roads.road_inputs(quarter_car(QC), t, roads.HalfSineBump(0.1, 1.0))
    vplant = quarter_car(QC, road="velocity")
    with pytest.raises(ValueError, match="no finite slope"):
        roads.road_inputs(vplant, t, roads.Step(0.05), speed=10.0)
    with pytest.raises(ValueError, match="speed"):
        roads.road_inputs(quarter_car(QC), t, roads.HalfSineBump(0.1, 1.0), speed=math.nan)


def test_velocity_form_gets_the_road_slope_times_speed():
    t = time_vector(1.0, 1e-3)
    bump = roads.HalfSineBump(0.1, 1.0, at=2.0)
    u = roads.road_inputs(quarter_car(QC, road="velocity"), t, bump, speed=5.0)
    np.testing.assert_allclose(u["road_vel"], 5.0 * bump.slope(5.0 * t))


def test_iso8608_psd_matches_the_class_within_10_percent():
    dx = 0.1
    x = np.arange(0, 3000, dx)
    estimates = []
    for seed in range(3):
        h = roads.ISO8608("C", seed=seed).height(x)
        n, G = scipy.signal.welch(h, fs=1 / dx, nperseg=4096, detrend="linear")
        estimates.append(G)
    G = np.mean(estimates, axis=0)
    band = (n >= 0.05) & (n <= 2.0)
    target = roads.ISO8608("C").psd(n[band])
    ratio = G[band] / target
    # average over octave bands (Welch bins are noisy individually)
    edges = 0.05 * 2.0 ** np.arange(0, 6)
    for lo, hi in itertools.pairwise(edges):
        sel = (n[band] >= lo) & (n[band] < hi)
        assert abs(np.mean(ratio[sel]) - 1) < 0.10, (lo, hi, np.mean(ratio[sel]))
    assert roads.ISO8608("C").psd(0.1) == pytest.approx(256e-6)


def test_iso8608_is_reproducible_by_seed():
    x = np.linspace(0, 50, 500)
    np.testing.assert_array_equal(roads.ISO8608("B", seed=7).height(x),
                                  roads.ISO8608("B", seed=7).height(x))
    assert not np.allclose(roads.ISO8608("B", seed=7).height(x), roads.ISO8608("B", seed=8).height(x))
