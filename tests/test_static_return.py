"""After a road step every design family returns to zero travel with zero static force.

A road step is a permanent change of road height.  A suspension that regulates
deflections and velocities settles with the body a step higher, every spring back at
its static length and no actuator force; one that regulates absolute height holds a
static force for ever.  Each family is checked twice: the DC gain from the road (the
same step under every wheel) to travel and to force is zero, and a simulation of a
5 cm step, long enough for the slowest mode to decay by e^-20, ends there.
"""

import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.design import (
    GAINS_003,
    SasGains,
    hinf_state_feedback,
    lqr_design,
    pd_cascade,
    riccati_gamma,
    road_invariant_sensors,
    sas_design,
    skyhook_design,
)
from suspctl.design.rules import bryson_weights, peak_constraints
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.sim import simulate, time_vector

QC, P003, P000 = (presets.get(name).params for name in ("study002", "study003", "study000"))
STEP = 0.05  # m


def level_step_dc(loop) -> dict:
    """DC gain of every output for the same unit step under every road input."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (loop.A, loop.B, loop.C, loop.D))
    roads_ = [i for i, n in enumerate(loop.input_labels) if n.startswith("road")]
    G = D[:, roads_] - C @ np.linalg.solve(A, B[:, roads_])
    return dict(zip(loop.output_labels, G.sum(axis=1)))


def travels_and_forces(loop) -> list[str]:
    return [n for n in loop.output_labels
            if n == "travel" or (n.startswith("travel_") and not n.startswith("travel_vel"))
            or n == "force" or n.startswith("force_")]


def family(name, params):
    p = plant(params)
    if name == "passive":
        return p
    if name == "skyhook":
        return skyhook_design(p, 3000.0).closed_loop
    if name == "pd":
        modes = {"heave": (2e4, 4e3)}
        if hasattr(params, "pitch_inertia"):
            modes["pitch"] = (2e4, 4e3)
        return pd_cascade(car_model(params), modes, washout=2.0).closed_loop
    if name == "sas":
        gains = (GAINS_003["step40"]["both"] if params is P003 else
                 SasGains(attitude={"heave": (2e3, 4e3)}, ride={"": (0.0, 300.0)}))
        return sas_design(car_model(params), gains, "both", washout=2.0).closed_loop
    if name == "lqr":
        return lqr_design(p, bryson_weights(params, 0.08), force_weight=1 / 2500.0**2).closed_loop
    if name == "hinf" and params is P000:  # the comparison's full-car design
        return _full_car_hinf().closed_loop
    if name == "hinf":
        pv = plant(params, road="velocity")
        cons = peak_constraints(params, 0.08, 2500.0, 0.01, tyre=False)
        return hinf_state_feedback(pv, ["road_vel"], {"heave_acc": 1.0, "force": 1e-4},
                                   constraints=cons).closed_loop
    raise KeyError(name)


CASES = [(f, QC) for f in ("passive", "skyhook", "pd", "sas", "lqr", "hinf")] + \
        [(f, P003) for f in ("passive", "skyhook", "pd", "sas", "lqr")] + \
        [("lqr", P000), ("hinf", P000)]


@pytest.mark.parametrize("name,params", CASES,
                         ids=[f"{n}-{type(p).__name__}" for n, p in CASES])
def test_road_step_leaves_no_static_travel_or_force(name, params):
    loop = family(name, params)
    velocity_input = any(n.startswith("road_vel") for n in loop.input_labels)
    slowest = float(-np.linalg.eigvals(np.asarray(loop.A)).real.max())  # decay rate [1/s]
    t = time_vector(max(30.0, 0.5 + 20.0 / slowest), 2e-3)  # e^-20 of the slowest mode
    res = simulate(loop, roads.Step(STEP, at=0.5, domain="time") if not velocity_input
                   else roads.CubicStepBump(STEP, rise=0.05, fall=1e9, at=0.5),
                   t, delay=0.0)
    watched = travels_and_forces(loop)
    assert watched
    if not velocity_input:  # velocity input: a step is an impulse, DC gain is moot
        dc = level_step_dc(loop)
        for n in watched:
            scale = 1.0 if n.startswith("travel") else 1e3  # m per m, N per m
            assert abs(dc[n]) < 1e-9 * scale, (n, dc[n])
        assert dc["heave"] == pytest.approx(1.0, abs=1e-9)  # the body follows the road
    for n in watched:
        tol = 1e-6 if n.startswith("travel") else 1e-2  # 1 µm, 0.01 N at the end
        assert abs(res[n][-1]) < tol, (n, res[n][-1])


def test_absolute_attitude_springs_hold_the_hand_computed_static_force():
    # without a washout, a heave spring K on absolute height is load levelling:
    # z_s = k h / (k + K), travel = -K h / (k + K), F = -K k h / (k + K)
    K = 5e3
    loop = sas_design(car_model(QC), SasGains(attitude={"heave": (K, 0.0)}), "attitude").closed_loop
    dc = level_step_dc(loop)
    k = QC.spring_stiffness
    assert dc["travel"] == pytest.approx(-K / (k + K), rel=1e-9)
    assert dc["force"] == pytest.approx(-K * k / (k + K), rel=1e-9)
    washed = sas_design(car_model(QC), SasGains(attitude={"heave": (K, 0.0)}), "attitude",
                        washout=2.0).closed_loop
    assert abs(level_step_dc(washed)["force"]) < 1e-9


def test_lqr_on_deflections_is_the_velocity_form_design():
    weights = bryson_weights(QC, 0.08)
    pd = lqr_design(plant(QC), weights, force_weight=1 / 2500.0**2)
    pv = lqr_design(plant(QC, road="velocity"), weights, force_weight=1 / 2500.0**2)
    np.testing.assert_allclose(np.sort_complex(pd.poles()), np.sort_complex(pv.poles()),
                               rtol=1e-8)
    for f in (0.5, 1.2, 8.0, 14.0):  # road velocity -> body acc = jω (road -> body acc)
        s = 2j * np.pi * f
        gd = complex(np.squeeze(pd.closed_loop(s)[pd.closed_loop.output_labels.index("heave_acc")]))
        gv = complex(np.squeeze(pv.closed_loop(s)[pv.closed_loop.output_labels.index("heave_acc")]))
        assert gd == pytest.approx(gv * s, rel=1e-8)
    assert pd.info["coordinates"] == "deflection"
    assert set(pd.sensors) <= {"travel", "tyre_defl", "heave_vel", "wheel_vel"}


def test_lqr_absolute_coordinates_keep_the_old_static_force_and_refuse_height_weights():
    weights = bryson_weights(QC, 0.08)
    old = lqr_design(plant(QC), weights, force_weight=1 / 2500.0**2, coordinates="absolute")
    dc = level_step_dc(old.closed_loop)
    assert dc["heave"] * STEP == pytest.approx(0.0303, abs=5e-4)  # body ends 30 mm up
    assert dc["travel"] * STEP == pytest.approx(-0.0197, abs=5e-4)  # travel stays -20 mm
    assert abs(dc["force"]) * STEP > 100.0  # a static force for ever
    with pytest.raises(ValueError, match="absolute"):
        lqr_design(plant(QC), {**weights, "heave": 1.0})
    with pytest.raises(ValueError, match="coordinates"):
        lqr_design(plant(QC), weights, coordinates="modal")


def test_road_invariant_sensors_rebuild_the_deviation_from_the_road_equilibrium():
    p = plant(P000)  # full car: a one-wheel step warps the body, deflections stay
    sensors, M = road_invariant_sensors(p)
    A, B, C, D = (np.asarray(x) for x in (p.A, p.B, p.C, p.D))
    ri = [i for i, n in enumerate(p.input_labels) if n.startswith("road")]
    rows = [p.output_labels.index(s) for s in sensors]
    rng = np.random.default_rng(0)
    x, r = rng.normal(size=A.shape[0]), rng.normal(size=len(ri))
    y = C[rows] @ x + D[rows][:, ri] @ r
    x_tilde = x + np.linalg.solve(A, B[:, ri] @ r)
    np.testing.assert_allclose(M @ y, x_tilde, rtol=1e-8, atol=1e-10)


def _full_car_hinf(coordinates="deflection", energy=0.04):
    """The comparison's full-car design (energy of the road velocity, m²/s; of the road
    displacement, m²·s, on absolute coordinates)."""
    cons = peak_constraints(P000, 0.08, 2500.0, energy, tyre=False)
    return hinf_state_feedback(plant(P000), [f"road_{c}" for c in P000.corners],
                               {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
                                "force": 1e-3}, constraints=cons, coordinates=coordinates)


def _road_dc(loop) -> tuple[list[str], np.ndarray]:
    A, B, C, D = (np.asarray(x, dtype=float) for x in (loop.A, loop.B, loop.C, loop.D))
    ri = [i for i, n in enumerate(loop.input_labels) if n.startswith("road")]
    return list(loop.output_labels), D[:, ri] - C @ np.linalg.solve(A, B[:, ri])


def test_full_car_hinf_leaves_no_static_force_after_any_one_wheel_step():
    # a one-wheel step warps the car: the passive springs keep their static warp
    # deflection, but the actuators must not push against it
    d = _full_car_hinf()
    names, G = _road_dc(d.closed_loop)
    pnames, Gp = _road_dc(plant(P000))
    for c in ("fl", "fr", "rl", "rr"):
        assert np.abs(G[names.index(f"force_{c}")]).max() < 1e-9 * 1e3
        np.testing.assert_allclose(G[names.index(f"travel_{c}")],
                                   Gp[pnames.index(f"travel_{c}")], atol=1e-9)
    assert d.info["coordinates"] == "deflection"
    assert not {"heave", "pitch", "roll"} & set(d.sensors)  # no absolute heights fed back


def test_full_car_hinf_on_absolute_positions_holds_a_static_force():
    # the old law: a level 5 cm step leaves about 0.1 kN and 7 mm travel at a corner
    d = _full_car_hinf("absolute", energy=1e-4)
    dc = level_step_dc(d.closed_loop)
    assert abs(dc["force_fl"]) * STEP > 10.0
    assert abs(dc["travel_fl"]) * STEP > 1e-3


def test_hinf_on_deflections_is_the_velocity_form_design():
    perf = {"heave_acc": 1.0, "force": 1e-4}
    pd = hinf_state_feedback(plant(QC), ["road"], perf)
    pv = hinf_state_feedback(plant(QC, road="velocity"), ["road_vel"], perf)
    # the same problem: the same optimum (the optimal gain itself is not unique)
    assert pd.gamma_achieved == pytest.approx(pv.gamma_achieved, rel=1e-6)
    assert pd.gamma_achieved == pytest.approx(riccati_gamma(pv.generalised), rel=1e-3)
    assert abs(level_step_dc(pd.closed_loop)["force"]) < 1e-9 * 1e3
    with pytest.raises(ValueError, match="absolute"):
        hinf_state_feedback(plant(QC), ["road"], {**perf, "heave": 1.0})
    with pytest.raises(ValueError, match="coordinates"):
        hinf_state_feedback(plant(QC), ["road"], perf, coordinates="modal")
