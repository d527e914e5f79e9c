import dataclasses

import control
import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.plants import PlantBatch, plant, plant_batch, quarter_car
from suspctl.sim import BatchResponse, discretise, simulate, simulate_batch, time_vector

QC = presets.get("study002").params


def _rel_err(y, ref):
    """Largest error of each output relative to that output's largest magnitude."""
    scale = np.maximum(np.abs(ref).max(axis=-1, keepdims=True), 1e-300)
    tiny = np.abs(ref).max(axis=-1) < 1e-14  # outputs that are exactly zero
    err = np.abs(y - ref) / scale
    err[tiny] = np.abs(y - ref)[tiny]
    return err.max()


@pytest.mark.parametrize("name", ["study002", "study003", "study004", "study001",
                                  "study000_absorber"])
@pytest.mark.parametrize("method", ["foh"])
def test_simulate_agrees_with_forced_response(name, method):
    car = presets.get(name).params
    sys = plant(car)
    t = time_vector(4.0, 1e-3)
    rng = np.random.default_rng(0)
    u = np.cumsum(rng.normal(size=(sys.ninputs, t.size)), axis=1) * 1e-3  # rough but FOH-exact
    u[len(u) // 2:] *= 100.0  # forces [N] on the scale of roads [mm]
    ours = simulate(sys, u, t, method=method)
    ref = control.forced_response(sys, t, u).outputs
    assert _rel_err(ours.outputs, ref) < 1e-9


def test_zero_order_hold_differs_from_foh_and_matches_a_sampled_system():
    sys = quarter_car(QC)
    t = time_vector(2.0, 2e-3)
    u = {"road": 0.05 * np.sin(2 * np.pi * 1.5 * t)}
    zoh = simulate(sys, u, t, method="zoh")
    dsys = control.c2d(sys, 2e-3, method="zoh")
    ref = control.forced_response(dsys, t, np.vstack([u["road"], 0 * t])).outputs
    assert _rel_err(zoh.outputs, ref) < 1e-9
    foh = simulate(sys, u, t)
    assert np.abs(foh["heave"] - zoh["heave"]).max() > 1e-6


def test_batch_of_different_quarter_cars_equals_single_simulations():
    cars = [dataclasses.replace(QC, damping=c, sprung_mass=m)
            for c, m in [(500.0, 180.0), (1400.0, 210.0), (3000.0, 260.0), (9000.0, 200.0)]]
    systems = [quarter_car(c) for c in cars]
    t = time_vector(3.0, 1e-3)
    u = np.zeros((2, t.size))
    u[0] = roads.HalfSineBump(0.1, 1.0).height(10.0 * t)
    batch = simulate_batch(systems, t, u)
    assert isinstance(batch, BatchResponse)
    assert batch.outputs.shape == (4, len(systems[0].output_labels), t.size)
    assert np.asarray(batch).shape == batch.outputs.shape
    for k, sys in enumerate(systems):
        ref = control.forced_response(sys, t, u).outputs
        assert _rel_err(batch.outputs[k], ref) < 1e-9


def test_batch_of_one_agrees_with_forced_response_and_per_design_inputs():
    car = presets.get("study001").params
    t = time_vector(2.0, 1e-3)
    batch = plant_batch(car, fields={"fl.damping": [600.0, 900.0, 1500.0]})
    rng = np.random.default_rng(1)
    u = rng.normal(size=(3, len(batch.inputs), t.size)) * 1e-3
    res = simulate_batch(batch, t, u)
    for k in range(3):
        ref = control.forced_response(batch.system(k), t, u[k]).outputs
        assert _rel_err(res.outputs[k], ref) < 1e-9


def test_parameter_field_batch_equals_rebuilt_plants():
    t = time_vector(1.0, 1e-3)
    vals = np.array([15.0, 21.0, 40.0])
    batch = plant_batch(QC, fields={"unsprung_mass": vals, "tyre_stiffness": 12 * QC.spring_stiffness * vals / 21})
    for k, m in enumerate(vals):
        sys = quarter_car(dataclasses.replace(QC, unsprung_mass=m,
                                              tyre_stiffness=12 * QC.spring_stiffness * m / 21))
        np.testing.assert_allclose(batch.A[k], sys.A, rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(batch.C[k], sys.C, rtol=1e-13, atol=1e-9)
        np.testing.assert_allclose(batch.D[k], sys.D, rtol=1e-13, atol=1e-12)


def test_dense_fallback_is_exact_too(monkeypatch):
    import suspctl.sim as sim

    monkeypatch.setattr(sim, "_MODAL_COND_LIMIT", 0.0)  # force the dense path
    sys = quarter_car(QC)
    t = time_vector(1.0, 1e-3)
    u = np.vstack([0.05 * (t > 0.2), 0 * t])
    ref = control.forced_response(sys, t, u).outputs
    assert _rel_err(simulate(sys, u, t).outputs, ref) < 1e-9


def test_repeated_eigenvalues_of_a_symmetric_full_car():
    c = presets.get("study000").params  # identical front corners: repeated wheel-hop modes
    sys = plant(c)
    t = time_vector(2.0, 1e-3)
    u = np.zeros((8, t.size))
    u[0] = 0.02 * (t > 0.1)
    ref = control.forced_response(sys, t, u).outputs
    assert _rel_err(simulate(sys, u, t).outputs, ref) < 1e-9


def test_initial_state_free_response():
    sys = quarter_car(QC)
    t = time_vector(2.0, 1e-3)
    x0 = np.array([0.05, 0.0, 0.0, 0.0])
    ours = simulate(sys, {}, t, x0=x0)
    ref = control.forced_response(sys, t, 0.0, initial_state=x0).outputs
    assert _rel_err(ours.outputs, ref) < 1e-9
    np.testing.assert_allclose(ours.final_state[0], ref[0, -1], rtol=1e-9)


def test_simulate_on_a_road_profile_by_name():
    car = presets.get("study003").params
    res = simulate(plant(car), roads.Step(0.05, at=1.0), time_vector(3.0, 1e-3),
                   speed=roads.kmh(40), wheelbase=car.wheelbase)
    assert res["road_front"].max() == pytest.approx(0.05)
    assert res["heave"][-1] == pytest.approx(0.05, rel=0.05)
    window = res.window(1.0, 2.0)
    assert window.t[0] == pytest.approx(1.0) and window.t[-1] == pytest.approx(2.0)
    with pytest.raises(KeyError, match="unknown signal 'nope'"):
        res["nope"]


def test_bad_inputs_are_clear_errors():
    sys = quarter_car(QC)
    t = time_vector(1.0, 1e-3)
    with pytest.raises(ValueError, match="shape"):
        simulate(sys, np.zeros((3, t.size)), t)
    with pytest.raises(ValueError, match="evenly spaced"):
        simulate(sys, {}, np.array([0.0, 0.1, 0.3]))
    with pytest.raises(ValueError, match="NaN"):
        simulate(sys, {"road": np.full(t.size, np.nan)}, t)
    with pytest.raises(KeyError, match="unknown input 'roads'"):
        simulate(sys, {"roads": 0.0}, t)
    with pytest.raises(ValueError, match="method"):
        discretise(sys.A, sys.B, 1e-3, method="tustin")
    with pytest.raises(ValueError, match="differs in structure"):
        PlantBatch.from_systems([sys, plant(presets.get("study003").params)])
