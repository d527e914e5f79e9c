"""Constrained preview MPC (suspctl.design.preview.mpc): reduces to the preview LQR, holds its
limits, runs on the nonlinear car, records what it could not solve."""

import numpy as np
import pytest

from suspctl.design.preview import preview_lqr_design
from suspctl.design.preview.mpc import MpcLimits, PreviewMpc, preview_mpc
from suspctl.model import car_model
from suspctl.nonlinear import Limits, Stop
from suspctl.roads import CosineBump
from suspctl.sim import time_vector
from tests.cars import QC
from tests.test_preview import FW, QW, _own_full_car

BUMP = CosineBump(0.05, 2.0, at=5.0)


def test_with_no_limit_active_it_is_the_preview_lqr():
    qc = car_model(QC)
    t = time_vector(1.5, 0.01)
    mpc = preview_mpc(qc, QW, 1e-6, 0.01, 0.5, MpcLimits(force=1e6), preview_time=0.3,
                      eps=1e-10, max_iter=200_000)
    r = mpc.simulate(BUMP, t, speed=15.0)
    lq = mpc.design.simulate(BUMP, t, speed=15.0)
    scale = np.abs(lq["force"]).max()
    assert scale > 100.0
    assert np.abs(r["force"] - lq["force"]).max() <= 1e-6 * scale
    np.testing.assert_allclose(r["heave_acc"], lq["heave_acc"], atol=1e-6 * np.abs(lq["heave_acc"]).max())
    assert r.solve_times.shape == t.shape and np.all(r.solve_times > 0)
    assert not r.events


def test_full_car_wheelbase_mpc_without_active_limits_is_its_lqr():
    model = _own_full_car()
    L = model.params.wheelbase
    speed = L / 0.16
    t = time_vector(1.2, 0.02)
    mpc = preview_mpc(model, FW, 1e-6, 0.02, 0.5, MpcLimits(force=1e6), mode="wheelbase",
                      speed=speed, eps=1e-10, max_iter=200_000)
    kw = {"speed": speed, "wheelbase": L, "right": None}
    r = mpc.simulate(BUMP, t, **kw)
    lq = mpc.design.simulate(BUMP, t, **kw)
    for f in mpc.design.actuators:
        scale = np.abs(lq[f]).max()
        assert np.abs(r[f] - lq[f]).max() <= 1e-6 * max(scale, 1.0)


def test_hard_limits_hold_and_soft_travel_is_kept():
    qc = car_model(QC)
    t = time_vector(1.5, 0.01)
    free = preview_lqr_design(qc, QW, 1e-6, 0.01, preview_time=0.3).simulate(BUMP, t, speed=15.0)
    fmax, rate, travel = 0.6 * np.abs(free["force"]).max(), 2e5, 0.8 * np.abs(free["travel"]).max()
    lim = MpcLimits(force=fmax, force_rate=rate, travel=travel, tyre_load_ratio=0.9)
    mpc = preview_mpc(qc, QW, 1e-6, 0.01, 0.5, lim, preview_time=0.3)
    r = mpc.simulate(BUMP, t, speed=15.0)
    F = r["force"]
    assert np.abs(F).max() <= fmax * (1 + 1e-9)
    assert np.abs(F).max() >= 0.99 * fmax  # the limit is reached
    assert np.abs(np.diff(np.concatenate([[0.0], F]))).max() <= rate * 0.01 * (1 + 1e-3)
    assert np.abs(r["travel"]).max() <= travel * 1.01
    assert not r.events


def test_nonlinear_car_with_no_limit_is_the_linear_car_and_lift_off_is_seen():
    qc = car_model(QC)
    t = time_vector(1.2, 0.01)
    lim = MpcLimits(force=1500.0, force_rate=1e5, travel=0.04)
    mpc = preview_mpc(qc, QW, 1e-6, 0.01, 0.5, lim, preview_time=0.3)
    lin = mpc.simulate(BUMP, t, speed=15.0)
    off = mpc.simulate_nonlinear(QC, BUMP, t, Limits(), speed=15.0)
    np.testing.assert_allclose(off["heave_acc"], lin["heave_acc"], atol=1e-8)
    np.testing.assert_allclose(off["force"], lin["force"], atol=1e-6)
    big = CosineBump(0.12, 1.0, at=5.0)
    nl = mpc.simulate_nonlinear(QC, big, t, Limits(lift_off=True,
                                                   compression_stop=Stop(0.05, 2e5)),
                                speed=20.0)
    assert nl["tyre_force_total"].min() == 0.0  # the wheel left the road
    assert nl["contact"].min() == 0.0
    assert np.abs(nl["force"]).max() <= 1500.0 * (1 + 1e-9)


def test_bad_input_is_a_typed_error_or_a_recorded_event():
    qc = car_model(QC)
    with pytest.raises(ValueError, match="longer than the horizon"):
        preview_mpc(qc, QW, 1e-6, 0.01, 0.2, MpcLimits(force=1e3), preview_time=0.3)
    with pytest.raises(ValueError, match="cannot resolve"):
        preview_mpc(qc, QW, 1e-6, 0.05, 0.5, MpcLimits(force=1e3), preview_time=0.1)
    with pytest.raises(ValueError, match="allows lift-off"):
        MpcLimits(force=1e3, tyre_load_ratio=1.5)
    with pytest.raises(ValueError, match="finite and > 0"):
        MpcLimits(force=-1.0)
    d = preview_lqr_design(qc, QW, 1e-6, 0.01, preview_time=0.1)
    with pytest.raises(ValueError, match="needs the car's parameters"):
        PreviewMpc(d, 0.3, MpcLimits(force=1e3, tyre_load_ratio=0.5))
    for kw, err, match in ((dict(horizon="0.3"), TypeError, r"horizon = '0.3'.*\[s\]"),
                           (dict(horizon=np.inf), ValueError, "must be finite"),
                           (dict(eps=0.0), ValueError, "eps > 0"),
                           (dict(eps=None), TypeError, "eps = None"),
                           (dict(max_iter=2.5), ValueError, "whole number of OSQP"),
                           (dict(max_iter=0), ValueError, "whole number of OSQP")):
        args = {"horizon": 0.3, **kw}
        with pytest.raises(err, match=match):
            PreviewMpc(d, args.pop("horizon"), MpcLimits(force=1e3), **args)
    with pytest.raises(ValueError, match="holds the actuator limits"):
        preview_mpc(qc, QW, 1e-6, 0.01, 0.3, MpcLimits(force=1e3), preview_time=0.1) \
            .simulate_nonlinear(QC, BUMP, time_vector(0.5, 0.01), Limits(force_limit=1e3),
                                speed=15.0)
    # a solver stopped at its iteration limit: recorded, and a force within the limits
    lim = MpcLimits(force=800.0, force_rate=5e4, travel=0.03)
    mpc = PreviewMpc(d, 0.3, lim, max_iter=5, eps=1e-9)
    r = mpc.simulate(BUMP, time_vector(1.0, 0.01), speed=15.0)
    assert r.events
    assert all(e["status"] != "solved" and e["fallback"] for e in r.events)
    assert np.abs(r["force"]).max() <= 800.0 * (1 + 1e-9)
    assert np.abs(np.diff(np.concatenate([[0.0], r["force"]]))).max() <= 5e4 * 0.01 * (1 + 1e-6)
