"""A preview design fed by a discrete Kalman filter (suspctl.implement.preview_estimated):
properties that can fail, against a filter and a car written here."""

import control
import numpy as np
import pytest
from scipy.linalg import expm, solve_discrete_are

from suspctl.design.preview import preview_lqr_design
from suspctl.errors import InvalidNoiseError, UnknownNameError
from suspctl.implement import (
    DEFAULT_NOISE,
    RoadModel,
    disk_margins,
    estimated_preview_design,
    sensor_set,
)
from suspctl.model import car_model
from suspctl.roads import ISO8608, CosineBump
from suspctl.signals import base_of
from suspctl.sim import time_vector
from tests.cars import QC, suv

QW = {"heave_acc": 1.0, "travel": 1e3, "tyre_defl": 1e4}
FULL = ("fl", "fr", "rl", "rr")
FW = {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
      **{f"travel_{c}": 1e3 for c in FULL}, **{f"tyre_defl_{c}": 1e4 for c in FULL}}
SUV = car_model(suv(seat=False, tyre_damping=0.0))  # a user's full car, no preset
SPEED = SUV.params.wheelbase / 0.16  # 8 samples of 20 ms from the front to the rear


def _design(car: str, mode: str = "lookahead", preview: float = 0.2):
    if car == "quarter":
        return preview_lqr_design(car_model(QC), QW, 1e-6, 0.01, preview_time=preview)
    kw = {"preview_time": preview} if mode == "lookahead" else {}
    return preview_lqr_design(SUV, FW, 1e-6, 0.02, mode=mode, speed=SPEED, **kw)


def _road_kw(car):
    """Road options; the full car's right track is another road (the road warps, which
    its travel sensors see statically)."""
    if car == "quarter":
        return {"speed": 15.0}
    return {"speed": SPEED, "wheelbase": SUV.params.wheelbase,
            "right": ISO8608("C", seed=9, fade_in=0.5)}


def _sensor_rows(plant, names):
    """(C, D) of measured sensors typed here: a body accelerometer is the derivative of
    the body velocity at its corner (``heave_acc`` on the quarter car)."""
    A, B, C, D = (np.asarray(x, float) for x in (plant.A, plant.B, plant.C, plant.D))
    labels = list(plant.output_labels)
    rows_c, rows_d = [], []
    for s in names:
        if s in labels and base_of(s) != "body_acc":
            k = labels.index(s)
            rows_c.append(C[k])
            rows_d.append(D[k])
        elif s == "body_acc":
            k = labels.index("heave_acc")
            rows_c.append(C[k])
            rows_d.append(D[k])
        else:
            k = labels.index("body_vel_" + s.rsplit("_", 1)[1])
            rows_c.append(C[k] @ A)
            rows_d.append(C[k] @ B)
    return np.array(rows_c), np.array(rows_d)


def _by_hand(d, names, R, T, preview_error=0.1, road=None):
    """The preview LQR with a current-estimate Kalman filter written here: the car and
    the filter's model sampled by scipy's expm at ``dt`` (road linear between the
    samples), the filter's Riccati equation by scipy, sensors noise-free.  Forces (m, T)
    and the estimation error's norm at each sample."""
    plant, pm = d.plant, d.model
    road = RoadModel() if road is None else road
    dt = pm.dt
    A, B = np.asarray(plant.A, float), np.asarray(plant.B, float)
    ri = [plant.input_labels.index(r) for r in pm.roads]
    fi = [plant.input_labels.index(f) for f in pm.forces]
    n, m, nr = A.shape[0], len(fi), len(ri)
    G = np.linalg.solve(A, B[:, ri])
    # x̃' = A x̃ + B_f F + G ṙ, ṙ constant over each sample
    M = np.zeros((n + m + nr, n + m + nr))
    M[:n, :n], M[:n, n:n + m], M[:n, n + m:] = A, B[:, fi], G
    E = expm(M * dt)
    Ad, Bd, Gd = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    Cy, Dy = _sensor_rows(plant, names)
    Cm, Du, Dr = Cy, Dy[:, fi], Dy[:, ri]
    G0 = Dr - Cm @ G  # the sensors' static response to the road under the wheels
    q = road.intensity
    known = [c for c, r in enumerate(pm.roads) if pm.samples[r] > 0]
    var = np.array([(preview_error ** 2 if c in known else 1.0) * q / dt for c in range(nr)])
    Qd = Gd @ np.diag(var) @ Gd.T
    Rd = np.diag([DEFAULT_NOISE[base_of(s)] ** 2 / 2 for s in names]) / dt
    P = solve_discrete_are(Ad.T, Cm.T, Qd, Rd)
    Mk = P @ Cm.T @ np.linalg.inv(Cm @ P @ Cm.T + Rd)
    K = d.gains["K"]
    x = np.zeros(n)  # the car's x̃, from the static equilibrium on the road's start
    xp = np.zeros(n)
    h = np.zeros(m)
    F = np.zeros((m, T))
    err = np.zeros(T)
    for k in range(T):
        slopes = [(R[c, k + i + 1] - R[c, k + i]) / dt for c, i in pm.slots]
        y = Cm @ x + G0 @ R[:, k] + Du @ h
        xf = xp + Mk @ (y - Cm @ xp - G0 @ R[:, k] - Du @ h)
        err[k] = np.linalg.norm(xf - x)
        F[:, k] = -K @ np.concatenate([xf, slopes])
        v = (R[:, k + 1] - R[:, k]) / dt
        x = Ad @ x + Bd @ F[:, k] + Gd @ v
        v_known = np.zeros(nr)
        v_known[known] = v[known]
        xp = Ad @ xf + Bd @ F[:, k] + Gd @ v_known
        h = F[:, k]
    return F, err


CASES = [("quarter", "lookahead"), ("full", "lookahead"), ("full", "wheelbase")]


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
    if mode == "wheelbase":  # the front slopes are unknown: the estimate works for its keep
        assert err.max() > 1e-6
    else:  # every slope known, sensors noise-free, the model exact: the estimate is exact
        assert err.max() < 1e-9 * np.abs(R).max() / d.dt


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
    travel = [s for s in e.info["sensors"] if s["kind"] == "travel"]
    assert {s["noise_density"] for s in travel} == {1e-3}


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
    for bad in (-0.1, float("nan"), True, "0.1"):
        with pytest.raises(InvalidNoiseError, match="preview_error"):
            estimated_preview_design(d, ["travel"], preview_error=bad)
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
