"""A preview design fed by a discrete Kalman filter (suspctl.implement.preview_estimated):
properties that can fail, against a filter and a car written here."""

import control
import numpy as np
import pytest

from suspctl.design.preview import preview_lqr_design
from suspctl.errors import InvalidNoiseError, UnknownNameError
from suspctl.implement import (
    disk_margins,
    estimated_preview_design,
    sensor_set,
)
from suspctl.model import car_model
from suspctl.roads import ISO8608, CosineBump
from suspctl.sim import time_vector
from tests.cars import QC, suv
from tests.implementation_checks import preview_estimate_step, preview_filter_by_hand

QW = {"heave_acc": 1.0, "travel": 1e3, "tyre_defl": 1e4}
FULL = ("fl", "fr", "rl", "rr")
FW = {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
      **{f"travel_{c}": 1e3 for c in FULL}, **{f"tyre_defl_{c}": 1e4 for c in FULL}}
SUV = car_model(suv(seat=False, tyre_damping=0.0))  # a user's full car, no preset
SPEED = SUV.params.wheelbase / 0.16  # 8 samples of 20 ms from the front to the rear


def _design(car: str, mode: str = "lookahead", preview: float = 0.2):
    """A preview LQR (``preview`` 0: the discrete LQR, no road known)."""
    if car == "quarter":
        return preview_lqr_design(car_model(QC), QW, 1e-6, 0.01, preview_time=preview)
    if mode == "lqr":
        mode, preview = "lookahead", 0.0
    kw = {"preview_time": preview} if mode == "lookahead" else {}
    return preview_lqr_design(SUV, FW, 1e-6, 0.02, mode=mode, speed=SPEED, **kw)


def _road_kw(car):
    """Road options; the full car's right track is another road (the road warps, which
    its travel sensors see statically)."""
    if car == "quarter":
        return {"speed": 15.0}
    return {"speed": SPEED, "wheelbase": SUV.params.wheelbase,
            "right": ISO8608("C", seed=9, fade_in=0.5)}


def _by_hand(d, names, R, T):
    """The preview LQR with the current-estimate Kalman filter written in the tests
    (:func:`preview_filter_by_hand`: its own model, expm and Riccati solve) on a car
    stepped by the same expm (road linear between the samples), sensors noise-free.
    Forces (m, T) and the estimation error's norm at each sample."""
    pm = d.model
    f = preview_filter_by_hand(d, names)
    n, m = pm.n, len(pm.forces)
    K = d.gains["K"]
    x = np.zeros(n)  # the car's x̃, from the static equilibrium on the road's start
    xp, h = np.zeros(n + f["road_states"]), np.zeros(m)
    F, err = np.zeros((m, T)), np.zeros(T)
    for k in range(T):
        slopes = [(R[c, k + i + 1] - R[c, k + i]) / pm.dt for c, i in pm.slots]
        v = (R[:, k + 1] - R[:, k]) / pm.dt
        y = f["Cm"] @ (x - f["G"] @ R[:, k]) + f["Dr"] @ R[:, k] + f["Du"] @ h
        xf, predict = preview_estimate_step(f, xp, y, R[:, k], h, v)
        err[k] = np.linalg.norm(xf[:n] - x)
        F[:, k] = -K @ np.concatenate([xf[:n], slopes])
        x = f["Ad"][:n, :n] @ x + f["Bd"][:n] @ F[:, k] + f["Gam"][:n] @ v
        xp, h = predict(F[:, k]), F[:, k]
    return F, err


CASES = [("quarter", "lookahead"), ("full", "lookahead"), ("full", "wheelbase"),
         ("full", "lqr")]


@pytest.mark.parametrize("car,mode", CASES, ids=[f"{c}-{m}" for c, m in CASES])
@pytest.mark.parametrize("kinds", ["body_acc+travel", "travel"])
def test_the_estimated_controller_is_a_kalman_filter_in_front_of_the_gains(car, mode, kinds):
    """suspctl's controller on the continuous car (the road's samples linear between
    them) gives the forces of the filter and car written here, at every sample."""
    d = _design(car, mode)
    names = sensor_set(d.plant, kinds) if kinds != "travel" else [
        s for s in sensor_set(d.plant, "body_acc+travel") if s.startswith("travel")]
    e = estimated_preview_design(d, names)
    t = time_vector(3.0, d.dt)
    road = ISO8608("C", seed=4, fade_in=0.5)
    R = d.road_samples(road, t, **_road_kw(car))
    samples = {r: R[j, :t.size] for j, r in enumerate(d.model.roads)}
    res = e.simulate(samples, t)
    F, err = _by_hand(d, names, d.road_samples(samples, t), t.size)  # held level beyond
    # (wheelbase: in the last D samples the rear's record beyond t, held level here, is
    # not the front's, which the controller's delay line previews)
    upto = t.size - (max(d.model.samples.values()) if mode == "wheelbase" else 0)
    for j, f in enumerate(e.actuators):
        np.testing.assert_allclose(res[f][:upto], F[j, :upto], rtol=0,
                                   atol=1e-7 * np.abs(F).max())
    assert np.abs(F).max() > 50.0
    if mode == "lookahead":  # every slope known, sensors noise-free, the model exact:
        assert err.max() < 1e-9 * np.abs(R).max() / d.dt  # the estimate is exact
    else:  # some slopes are unknown: the estimate works for its keep
        assert err.max() > 1e-6


@pytest.mark.parametrize("car,mode", CASES, ids=[f"{c}-{m}" for c, m in CASES])
def test_an_exact_estimate_costs_nothing_and_a_real_car_a_little(car, mode):
    """Every slope known and the car's road linear between the samples: the estimated
    design is the ideal one.  On the road itself (integrated at dt/10) the estimate is
    no longer exact, and the comfort stays within 10 % of the ideal's."""
    d = _design(car, mode)
    e = estimated_preview_design(d, sensor_set(d.plant, "body_acc+travel"))
    t = time_vector(3.0, d.dt)
    road = CosineBump(0.04, 1.5, at=1.0)
    kw = _road_kw(car)
    R = d.road_samples(road, t, **kw)
    samples = {r: R[j, :t.size] for j, r in enumerate(d.model.roads)}
    ideal, est = d.simulate(samples, t, substeps=1), e.simulate(samples, t)
    gap = np.abs(est["heave_acc"] - ideal["heave_acc"]).max()
    if mode == "lookahead":
        assert gap < 1e-9 * np.abs(ideal["heave_acc"]).max()
    else:
        assert gap > 1e-6
    ideal, est = (x.simulate(road, t, substeps=10, **kw) for x in (d, e))
    rms = [float(np.sqrt(np.mean(np.asarray(r["heave_acc"]) ** 2))) for r in (ideal, est)]
    assert rms[1] != rms[0]
    assert abs(rms[1] / rms[0] - 1) < 0.1


def test_the_controller_reads_the_sensors_and_the_road_channels():
    d = _design("full", "wheelbase")
    names = sensor_set(d.plant, "body_acc+travel")
    e = estimated_preview_design(d, names, noise={"travel": 1e-3})
    assert list(e.controller.input_labels) == list(names) + list(d.channels)
    assert list(e.controller.output_labels) == list(d.actuators)
    assert e.controller.dt == d.dt
    assert e.channels == d.channels
    est = e.info["estimator"]
    assert est["unknown_slopes"] == [r for r in d.model.roads if d.model.samples[r] == 0]
    assert est["unknown_slopes"] and est["known_slopes"]
    assert est["spectral_radius"] < 1
    assert est["known_heights"] == list(d.model.roads) and est["road_states"] == 0
    travel = [s for s in e.info["sensors"] if s["kind"] == "travel"]
    assert {s["noise_density"] for s in travel} == {1e-3}


@pytest.mark.parametrize("kinds,states", [("body_acc+travel", 1), ("body_acc", 0)])
def test_without_preview_the_warp_the_travel_sees_is_estimated(kinds, states):
    """An LQR knows no road: the warp, which the full car's travel sees statically, is
    one random-walk state of the filter (none when no travel sensor sees it)."""
    d = _design("full", "lqr")
    names = [s for s in sensor_set(d.plant, "body_acc+travel")
             if kinds != "body_acc" or s.startswith("body_acc")]
    e = estimated_preview_design(d, names)
    est = e.info["estimator"]
    assert est["known_heights"] == [] and est["known_slopes"] == []
    assert est["road_states"] == states
    assert sum(s.startswith("est_road_static") for s in e.controller.state_labels) == states
    assert est["spectral_radius"] < 1


def test_noisier_sensors_trust_the_model_more():
    """The current-estimate gain on a sensor shrinks as its noise grows."""
    d = _design("quarter")
    names = ["body_acc", "travel"]
    gains = [np.abs(estimated_preview_design(d, names, noise={"travel": v}).gains["M"][:, 1]).max()
             for v in (1e-5, 1e-4, 1e-3)]
    assert gains[0] > gains[1] > gains[2] > 0


def test_the_estimated_loop_has_disk_margins_that_need_the_filter():
    """The filter's dynamics change the loop: its all-loop disk margin differs from the
    ideal design's, and the loop at the plant input is stable."""
    d = _design("quarter")
    e = estimated_preview_design(d, ["body_acc", "travel"])
    me, mi = disk_margins(e), disk_margins(d)
    assert np.isfinite(me.all_loops["gain_margin_db"]) and me.all_loops["gain_margin_db"] > 0
    assert abs(me.all_loops["gain_margin_db"] - mi.all_loops["gain_margin_db"]) > 1e-3


def test_bad_input_is_refused_with_the_cause():
    d = _design("quarter")
    with pytest.raises(UnknownNameError, match="tyre_defl"):
        estimated_preview_design(d, ["tyre_defl"])
    with pytest.raises(UnknownNameError, match="empty"):
        estimated_preview_design(d, [])
    for bad in (-0.1, 0.0, float("nan"), True, "0.1"):
        with pytest.raises(InvalidNoiseError, match="preview_error"):
            estimated_preview_design(d, ["travel"], preview_error=bad)
    assert estimated_preview_design(d, ["travel"], preview_error=np.float32(0.2)).info[
        "estimator"]["preview_error"] == pytest.approx(0.2)
    with pytest.raises(InvalidNoiseError, match="travel"):
        estimated_preview_design(d, ["travel"], noise={"travel": -1.0})
    with pytest.raises(TypeError, match="RoadModel"):
        estimated_preview_design(d, ["travel"], road_model="C")
    cont = control.ss(-1.0, 1.0, 1.0, 0.0)
    with pytest.raises(TypeError, match="estimated_design"):
        estimated_preview_design(cont, ["travel"])


@pytest.mark.parametrize("car,mode", CASES, ids=[f"{c}-{m}" for c, m in CASES])
def test_the_register_maps_are_the_ideal_controllers_road_record(car, mode):
    """register_maps, which the estimated controller is built on, rebuilds the ideal
    controller: its delay lines and its force ``-K_x M y_s - K_v v``."""
    from suspctl.design.preview.model import register_maps

    d = _design(car, mode)
    maps = register_maps(d.model)
    c = d.controller
    nh, ns = maps.shift.shape[0], len(d.sensors)
    assert maps.channels == d.channels
    assert list(maps.states) == list(c.state_labels)
    B = np.asarray(c.B)
    np.testing.assert_array_equal(np.asarray(c.A), maps.shift[:, :nh])
    np.testing.assert_array_equal(B[:, ns:], maps.shift[:, nh:])
    assert not np.any(B[:, :ns])
    K, n = d.gains["K"], d.model.n
    road_force = -K[:, n:] @ maps.slopes
    np.testing.assert_allclose(np.asarray(c.C), road_force[:, :nh], atol=1e-12)
    np.testing.assert_allclose(np.asarray(c.D)[:, ns:], road_force[:, nh:], atol=1e-12)
    # the heights under the wheels: a level road at height 1 everywhere reads 1
    assert np.allclose(maps.heights @ np.ones(maps.heights.shape[1]), 1.0)
    assert np.allclose(maps.slopes @ np.ones(maps.slopes.shape[1]), 0.0)
