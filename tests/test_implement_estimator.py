"""Designs fed by what a car measures (suspctl.implement.sensors / .estimator): the
estimated loop's poles are the ideal loop's and the filter's (separation), the loss
vanishes as the sensors become perfect, the full car's road warp is handled in both
road forms, and bad input is a typed error naming its cause."""

import numpy as np
import pytest
from cars import QC

from suspctl import presets
from suspctl.design import lqr_design, rules, skyhook_design
from suspctl.errors import InvalidNoiseError, UnknownNameError, UnobservableError
from suspctl.implement import (
    RoadModel,
    estimated_design,
    sensor_set,
    with_sensor_outputs,
)
from suspctl.implement.structure import silent_integrators, unstable_modes
from suspctl.model import car_model
from suspctl.plants import plant

FULL = presets.get("study000").params


def _lqr(params, comfort=1.0):
    model = car_model(params)
    return lqr_design(model.plant, rules.bryson_weights(model, 0.08, comfort=comfort),
                      force_weight=1 / 2500.0**2)


def _sorted(z):
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((z.imag, z.real))]


@pytest.mark.parametrize("kinds", ["body_acc+travel", "accelerometers", "all"])
def test_separation_the_estimated_loop_has_the_ideal_and_the_filter_poles(kinds):
    d = _lqr(QC)
    e = estimated_design(d, sensor_set(d.plant, kinds))
    assert e.controller.input_labels == list(sensor_set(d.plant, kinds))
    assert e.controller.output_labels == ["force"]
    got = _sorted(np.linalg.eigvals(np.asarray(e.closed_loop.A)))
    want = _sorted(np.concatenate([d.poles(), e.info["estimator"]["estimator_poles"]]))
    assert np.allclose(got, want, rtol=1e-6, atol=1e-6)
    # corrupt the filter's gain: the separation no longer holds
    assert not np.allclose(want, _sorted(np.concatenate([d.poles(), 1.1 * want[:4]])))


def test_perfect_sensors_give_back_the_ideal_design():
    """As the noise goes to zero the estimated design's response tends to the ideal
    one (the frequency response from the road to the body acceleration)."""
    d = _lqr(QC)
    w = np.logspace(0, 2.5, 60)

    def gain(sys):
        i = sys.input_labels.index("road")
        o = sys.output_labels.index("heave_acc")
        return np.abs(sys[o, i](1j * w))

    ideal = gain(d.closed_loop)
    errs = []
    for scale in (1.0, 1e-1, 1e-2):
        e = estimated_design(d, sensor_set(d.plant, "all"), noise={
            "body_acc": 1e-2 * scale, "wheel_acc": 1e-1 * scale, "travel": 1e-4 * scale})
        errs.append(np.max(np.abs(gain(e.closed_loop) - ideal) / ideal))
    assert errs[0] > errs[1] > errs[2]
    assert errs[0] > 0.01 and errs[2] < 2e-3


@pytest.mark.parametrize("mass", [0.8, 1.0, 1.4])
def test_full_car_lqr_on_a_non_preset_car(mass):
    import dataclasses

    car = dataclasses.replace(FULL, sprung_mass=mass * FULL.sprung_mass)
    d = _lqr(car)
    for kinds, warp in (("accelerometers", False), ("body_acc+travel", True)):
        e = estimated_design(d, sensor_set(d.plant, kinds))
        notes = " ".join(e.info["estimator"]["notes"])
        assert ("road warp" in notes) == warp  # travel sees the warp statically
        assert np.linalg.eigvals(np.asarray(e.closed_loop.A)).real.max() < 0


def test_velocity_form_full_car_keeps_or_projects_the_warp():
    pv = plant(FULL, road="velocity")
    assert silent_integrators(pv) == 1
    sk = skyhook_design(pv, 2000.0)
    acc = estimated_design(sk, sensor_set(pv, "accelerometers"))
    assert "projected out" in " ".join(acc.info["estimator"]["notes"])
    trav = estimated_design(sk, sensor_set(pv, "body_acc+travel"))
    assert "seen by the travel sensors" in " ".join(trav.info["estimator"]["notes"])
    for e in (acc, trav):
        A = np.asarray(e.closed_loop.A)
        assert unstable_modes(A, 1).size == 0
        # exactly one mode at s = 0 is left (the plant's warp), no more
        lam = np.linalg.eigvals(A)
        assert np.sum(np.abs(lam) < 1e-9 * np.abs(lam).max()) == 1


def test_body_accelerometer_is_the_derivative_of_the_corner_velocity():
    p = plant(FULL)
    ps = with_sensor_outputs(p, ["body_acc_fl"])
    i = p.input_labels.index("road_fl")
    w = 2 * np.pi * np.array([1.0, 3.0, 12.0])
    acc = ps[ps.output_labels.index("body_acc_fl"), i](1j * w)
    vel = p[p.output_labels.index("body_vel_fl"), i](1j * w)
    assert np.allclose(acc, 1j * w * vel, rtol=1e-9)


def test_estimated_design_closes_on_a_perturbed_car():
    from suspctl.design import Design

    d = _lqr(QC)
    e = estimated_design(d, sensor_set(d.plant, "accelerometers"))
    assert isinstance(e, Design) and e.timings["wall_s"] > 0
    heavy = car_model(QC).replace(sprung_mass=1.3 * QC.sprung_mass)
    loop = e.close(heavy)
    assert "body_acc" in loop.output_labels
    assert np.linalg.eigvals(np.asarray(loop.A)).real.max() < 0
    assert not np.allclose(np.asarray(loop.A), np.asarray(e.closed_loop.A))


def test_unknown_sensor_is_named():
    d = _lqr(QC)
    with pytest.raises(UnknownNameError, match="tyre_defl"):
        estimated_design(d, ["body_acc", "tyre_defl"])
    with pytest.raises(UnknownNameError, match="body_acc_fl"):
        estimated_design(d, ["body_acc_fl"])  # a quarter car has no corners
    with pytest.raises(UnknownNameError, match="sensor set"):
        sensor_set(d.plant, "gyros")


@pytest.mark.parametrize("bad", [-1e-3, 0.0, float("nan"), float("inf"), "loud"])
def test_bad_noise_is_named(bad):
    d = _lqr(QC)
    with pytest.raises(InvalidNoiseError, match="travel"):
        estimated_design(d, ["body_acc", "travel"], noise={"travel": bad})


def test_unobservable_set_names_the_mode():
    """An absolute-coordinates LQR reads the body's absolute height; accelerometers
    cannot see a static road height, so the filter cannot be built: the error names
    the static mode."""
    model = car_model(QC)
    d = lqr_design(model.plant, {"heave": 1e2, "heave_acc": 1.0}, force_weight=1e-6,
                   coordinates="absolute")
    with pytest.raises(UnobservableError, match=r"static \(s = 0\)"):
        estimated_design(d, ["body_acc", "wheel_acc"])


def test_road_model_changes_the_filter():
    d = _lqr(QC)
    a = estimated_design(d, ["body_acc", "travel"], road_model=RoadModel("A", 10.0))
    b = estimated_design(d, ["body_acc", "travel"], road_model=RoadModel("E", 30.0))
    assert not np.allclose(a.gains["L"], b.gains["L"])
    assert "class E" in b.info["estimator"]["road"]


def test_hinf_output_feedback_on_the_same_sensors():
    from suspctl.implement import hinf_on_sensors

    pv = plant(QC, road="velocity")
    perf = {"heave_acc": 1.0, "force": 1e-4}
    d = hinf_on_sensors(pv, ["body_acc", "travel"], ["road_vel"], perf)
    assert d.controller.input_labels == ["body_acc", "travel"]
    assert d.gamma_achieved <= d.gamma_lmi * (1 + 1e-3)
    assert np.linalg.eigvals(np.asarray(d.closed_loop.A)).real.max() < 0
    from suspctl.design import hinf_state_feedback

    full_information = hinf_state_feedback(pv, ["road_vel"], perf)
    # measuring two noisy sensors cannot beat feeding back every state
    assert full_information.gamma_achieved <= d.gamma_achieved * (1 + 1e-3)
    with pytest.raises(InvalidNoiseError):
        hinf_on_sensors(pv, ["body_acc"], ["road_vel"], perf, noise=-1.0)


def test_a_discrete_controller_is_refused_with_the_way_to_estimate_it():
    """A sampled or preview design's controller is discrete: the continuous filter would
    read it as continuous (a regression once SampledDesign gained a plant)."""
    from suspctl.design.preview import preview_lqr_design
    from suspctl.implement import sampled_design, sampled_estimated_design

    model = car_model(QC)
    lqr = lqr_design(model.plant, rules.bryson_weights(model, 0.08, comfort=1.0),
                     force_weight=1 / 2500.0**2)
    names = sensor_set(lqr.plant, "body_acc+travel")
    for d in (sampled_design(lqr, 1e-3, 0), sampled_design(lqr, 1e-3, 1),
              preview_lqr_design(model, {"heave_acc": 1.0, "travel": 1e3}, 1e-6, 0.01,
                                 preview_time=0.1)):
        with pytest.raises(TypeError, match="discrete controller"):
            estimated_design(d, names)
        with pytest.raises(TypeError, match="discrete controller"):
            sampled_estimated_design(d, names, 1e-3)
