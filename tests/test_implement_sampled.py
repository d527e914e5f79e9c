"""Sampled controllers with computation delay (suspctl.implement.sampled): the exact
discrete loop against an independent hybrid integration (solve_ivp between samples),
the multirate simulation against the discrete loop, convergence to the ideal design,
the stability limit's bracket, the velocity-form full car, and bad input."""

import numpy as np
import pytest
from cars import QC
from scipy.integrate import solve_ivp

from suspctl import presets
from suspctl.design import lqr_design, rules, skyhook_design
from suspctl.errors import SampleTimeError
from suspctl.implement import estimated_design, sensor_set
from suspctl.implement.rates import ideal_metrics, sampled_metrics, stability_limit
from suspctl.implement.sampled import (
    road_table,
    sampled_design,
    sensor_plant,
    simulate_discrete,
)
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.roads import ISO8608
from suspctl.sim import time_vector

ROAD = ISO8608("C", seed=7, fade_in=1.0)


def _lqr(params=QC):
    model = car_model(params)
    return lqr_design(model.plant, rules.bryson_weights(model, 0.08, comfort=1.0),
                      force_weight=1 / 2500.0**2)


def _hybrid(design, dt, delay, t_end, road_fn):
    """The sampled loop by solve_ivp between samples: the car continuous (road linear
    between samples, force held), the controller a discrete recursion."""
    sp = sensor_plant(design.plant, design.controller.input_labels)
    A, B, C, D = (np.asarray(x) for x in (sp.A, sp.B, sp.C, sp.D))
    ins = list(sp.input_labels)
    ri = [i for i, n in enumerate(ins) if n.startswith("road")]
    fi = [ins.index(a) for a in design.controller.output_labels]
    yi = [sp.output_labels.index(s) for s in design.controller.input_labels]
    sd = sampled_design(design, dt, delay, check_stable=False)
    Ak, Bk, Ck, Dk = (np.asarray(x) for x in (sd.controller.A, sd.controller.B,
                                              sd.controller.C, sd.controller.D))
    x, xk, u = np.zeros(A.shape[0]), np.zeros(Ak.shape[0]), np.zeros(len(fi))
    out = []
    steps = round(t_end / dt)
    for k in range(steps + 1):
        tk = k * dt
        r0 = road_fn(tk)
        ys = C[yi] @ x + D[yi][:, ri] @ r0 + D[yi][:, fi] @ u  # force held until now
        u = Ck @ xk + Dk @ ys
        xk = Ak @ xk + Bk @ ys
        out.append(np.concatenate([C @ x + D[:, ri] @ r0 + D[:, fi] @ u, u]))
        r1 = road_fn(tk + dt)

        def f(t, z, tk=tk, r0=r0, r1=r1, u=u):
            r = r0 + (r1 - r0) * (t - tk) / dt
            return A @ z + B[:, ri] @ r + B[:, fi] @ u

        x = solve_ivp(f, (tk, tk + dt), x, rtol=1e-11, atol=1e-14, method="DOP853").y[:, -1]
    return np.array(out).T, sp


@pytest.mark.parametrize("which,delay", [("lqr", 0), ("lqr", 1), ("estimated", 1)])
def test_discrete_loop_equals_a_hybrid_integration(which, delay):
    d = _lqr()
    if which == "estimated":  # accelerometer feedthrough and a dynamic controller
        d = estimated_design(d, sensor_set(d.plant, "accelerometers"))
    dt, t_end = 5e-3, 0.3
    t = time_vector(t_end, dt)

    def road_fn(tt):
        return np.array([0.02 * np.sin(2 * np.pi * 3.0 * tt) + 0.01 * tt])

    want, sp = _hybrid(d, dt, delay, t_end, road_fn)
    sd = sampled_design(d, dt, delay, check_stable=False)
    got = simulate_discrete(sd.closed_loop, {"road": road_fn(t)[0]}, t)
    names = list(sp.output_labels) + list(d.controller.output_labels)
    for name in ("heave_acc", "travel", "tyre_force", "force"):
        w = want[names.index(name)]
        assert np.max(np.abs(got[name] - w)) <= 1e-7 * np.max(np.abs(w)), name
    # a wrong delay is seen
    other = simulate_discrete(sampled_design(d, dt, delay + 1, check_stable=False).closed_loop,
                              {"road": road_fn(t)[0]}, t)
    assert np.max(np.abs(other["heave_acc"] - got["heave_acc"])) > 1e-3 * np.max(
        np.abs(got["heave_acc"]))


def test_multirate_simulation_equals_the_discrete_loop_at_one_step_per_sample():
    from suspctl.design import Design

    d = _lqr()
    sd = sampled_design(d, 2e-3, 1)
    assert isinstance(sd, Design)
    heavy = car_model(QC).replace(sprung_mass=1.3 * QC.sprung_mass)
    assert sd.close(heavy).dt == sd.dt
    table = road_table(ROAD, 2.0, speed=20.0)
    res = sd.simulate(table, 2.0, h_max=2e-3)  # m = 1
    ref = simulate_discrete(sd.closed_loop, table(sd.closed_loop, res.t), res.t)
    for name in ("heave_acc", "travel", "force"):
        assert np.allclose(res[name], ref[name], rtol=1e-9, atol=1e-12 * np.abs(ref[name]).max())


def test_fast_sampling_gives_back_the_ideal_figures_and_slow_sampling_loses():
    d = _lqr()
    table = road_table(ROAD, 4.0, speed=20.0)
    ideal = ideal_metrics(d, table, 4.0)
    fast = sampled_metrics(sampled_design(d, 1e-4, 0), table, 4.0)
    slow = sampled_metrics(sampled_design(d, 5e-3, 1), table, 4.0)
    assert abs(fast["rms_heave_acc"] / ideal["rms_heave_acc"] - 1) < 0.01
    assert slow["rms_heave_acc"] > 1.2 * ideal["rms_heave_acc"]


def test_stability_limit_brackets_the_change_and_delay_shortens_it():
    e = estimated_design(_lqr(), sensor_set(_lqr().plant, "all"))
    lim0 = stability_limit(e, 0)
    lim1 = stability_limit(e, 1)
    assert np.isfinite(lim1) and lim1 < lim0
    assert sampled_design(e, 0.99 * lim1, 1).is_stable()
    assert not sampled_design(e, 1.01 * lim1, 1, check_stable=False).is_stable()
    with pytest.raises(SampleTimeError, match="stability limit"):
        sampled_design(e, 1.05 * lim1, 1)


def test_a_band_of_instability_is_found_not_jumped():
    """The static quarter-car LQR with one sample of delay is unstable only for
    sample times around 0.36-0.57 s; a doubling search from 10 µs (0.33, 0.66 s)
    would jump over that band."""
    d = _lqr()
    lim = stability_limit(d, 1)
    assert 0.2 < lim < 0.6
    assert not sampled_design(d, lim * 1.001, 1, check_stable=False).is_stable()


def test_velocity_form_full_car_keeps_its_warp_at_z_1():
    pv = plant(presets.get("study000").params, road="velocity")
    sk = skyhook_design(pv, 2000.0)
    sd = sampled_design(sk, 1e-3, 1)
    lam = np.linalg.eigvals(np.asarray(sd.closed_loop.A))
    assert np.sum(np.abs(lam - 1) < 1e-9) == 1
    assert sd.is_stable()


def test_anti_aliasing_adds_a_filter_that_vanishes_at_a_high_cutoff():
    d = _lqr()
    table = road_table(ROAD, 2.0, speed=20.0)
    plain = sampled_metrics(sampled_design(d, 1e-3, 0), table, 2.0)
    wide = sampled_design(d, 1e-3, 0, anti_alias_hz=1e5)
    narrow = sampled_design(d, 1e-3, 0, anti_alias_hz=100.0, check_stable=False)
    assert wide.closed_loop.nstates == sampled_design(d, 1e-3, 0).closed_loop.nstates + 4
    assert abs(sampled_metrics(wide, table, 2.0)["rms_heave_acc"]
               / plain["rms_heave_acc"] - 1) < 0.01
    if narrow.is_stable():
        assert sampled_metrics(narrow, table, 2.0)["rms_heave_acc"] != pytest.approx(
            plain["rms_heave_acc"], rel=1e-3)


@pytest.mark.parametrize("dt,delay", [(0.0, 0), (-1e-3, 0), (float("nan"), 0), ("fast", 0),
                                      (1e-3, -1), (1e-3, 1.5), (1e-3, True)])
def test_bad_sample_time_or_delay(dt, delay):
    with pytest.raises(SampleTimeError):
        sampled_design(_lqr(), dt, delay)


def test_discrete_kalman_filter_keeps_the_full_car_stable_where_the_discretised_one_fails():
    """The continuous filter discretised at 1 kHz destabilises the full car's LQR on
    body accelerometers and travel; the filter designed at the rate (dlqe) does not,
    and at a fast rate it gives the continuous estimated design's figures back."""
    from suspctl.implement.sampled_estimated import sampled_estimated_design

    full = presets.get("study000").params
    d = _lqr(full)
    s = sensor_set(d.plant, "body_acc+travel")
    e = estimated_design(d, s)
    assert not sampled_design(e, 1e-3, 1, check_stable=False).is_stable()
    assert sampled_estimated_design(d, s, 1e-3, 1).is_stable()
    q = _lqr()
    sq = sensor_set(q.plant, "all")
    table = road_table(ROAD, 3.0, speed=20.0)
    cont = ideal_metrics(estimated_design(q, sq), table, 3.0)["rms_heave_acc"]
    fast = sampled_metrics(sampled_estimated_design(q, sq, 2e-4, 0), table, 3.0)
    assert abs(fast["rms_heave_acc"] / cont - 1) < 0.01
    with pytest.raises(SampleTimeError, match="0 or 1"):
        sampled_estimated_design(q, sq, 1e-3, 2)


def test_rate_grid_is_the_stated_log_grid_and_refuses_bad_input():
    from suspctl.implement import rate_grid

    g = rate_grid(3)
    assert g[0] == pytest.approx(1e4) and g[-1] == pytest.approx(1.0) and g.size == 13
    assert np.allclose(g[:-1] / g[1:], 10 ** (1 / 3))
    assert rate_grid(12).size == 49
    for bad in ({"per_decade": 0}, {"per_decade": 2.5}, {"fastest_hz": 1.0, "slowest_hz": 2.0},
                {"fastest_hz": float("nan")}):
        with pytest.raises(SampleTimeError):
            rate_grid(**bad)


def test_slowest_rate_on_grid_is_within_and_its_next_slower_rate_is_not():
    """The grid search's answer holds at its rate and at every faster one; the next
    slower rate leaves the band or is unstable; a tighter band can only be faster; a
    band no rate meets is a SampleTimeError."""
    from suspctl.implement import rate_grid, slowest_rate_on_grid
    from suspctl.implement.sampled import METRICS

    d = _lqr()
    table = road_table(ROAD, 3.0, speed=20.0)
    ref = ideal_metrics(d, table, 3.0)
    grid = rate_grid(3, fastest_hz=1e4, slowest_hz=10.0)
    r = slowest_rate_on_grid(d, table, 3.0, 0.05, delay=1, rates=grid, reference=ref)
    i = int(np.argmin(np.abs(grid - r["rate_hz"])))
    assert grid[i] == r["rate_hz"] and r["next_rate_hz"] == grid[i + 1]

    def dev(rate):
        sd = sampled_design(d, 1 / rate, 1, check_stable=False)
        if not sd.is_stable():
            return np.inf
        m = sampled_metrics(sd, table, 3.0)
        return max(abs(m[k] / ref[k] - 1) for k in METRICS if ref[k] > 0)

    assert all(dev(g) <= 0.05 for g in grid[:i + 1])
    assert dev(grid[i + 1]) > 0.05
    assert r["next_outcome"] == ("unstable" if np.isinf(dev(grid[i + 1])) else "outside")
    tight = slowest_rate_on_grid(d, table, 3.0, 0.02, delay=1, rates=grid, reference=ref)
    assert tight["rate_hz"] >= r["rate_hz"]
    with pytest.raises(SampleTimeError, match="fastest rate of the grid"):
        slowest_rate_on_grid(d, table, 3.0, 1e-9, delay=1, rates=grid, reference=ref)
    with pytest.raises(SampleTimeError, match="descending"):
        slowest_rate_on_grid(d, table, 3.0, 0.05, rates=grid[::-1], reference=ref)


def test_the_rate_band_is_one_sided_a_better_figure_is_within():
    """Every figure is an RMS (larger is worse): a sampled loop that does better than the
    ideal on some figure keeps its figures; one more than 5 % worse on any does not."""
    from suspctl.implement.rates import _within_band
    from suspctl.implement.sampled import METRICS

    ref = {k: 1.0 for k in METRICS}
    assert _within_band({k: 0.5 for k in METRICS}, ref, 0.05)
    assert _within_band({**ref, METRICS[0]: 1.049}, ref, 0.05)
    assert not _within_band({**{k: 0.5 for k in METRICS}, METRICS[-1]: 1.051}, ref, 0.05)
    assert _within_band({**ref, "rms_force": 7.0}, {**ref, "rms_force": 0.0}, 0.05)
