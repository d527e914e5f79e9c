import control
import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.analysis.comfort import weighting
from suspctl.analysis.norms import hinf_norm, sigma_max
from suspctl.design import (
    PeakConstraint,
    PoleRegion,
    hinf_output_feedback,
    hinf_state_feedback,
    hinfsyn_check,
    invariant_point_bound,
    riccati_gamma,
)
from suspctl.errors import InfeasibleDesignError
from suspctl.plants import plant
from suspctl.sim import time_vector

SUN = presets.get("sun2011_quarter_car").params
Q002 = presets.get("study002").params  # no tyre damping: the invariant point is exact
BUMP = roads.CosineBump(0.1, 5.0, at=1.0)
V = roads.kmh(45)
TYRE = SUN.static_wheel_loads()[""] / SUN.tyre_stiffness  # tyre deflection at which the load is lost


def _design(params=SUN, wu=1e-3, **kw):
    return hinf_state_feedback(plant(params, "velocity"), ["road_vel"],
                               {"heave_acc": 1.0, "force": wu}, **kw)


def test_hinf_norm_matches_a_dense_sweep_and_slycot():
    sys = plant(SUN, "velocity")
    sub = control.ss(sys.A, np.asarray(sys.B)[:, :1], np.asarray(sys.C), np.asarray(sys.D)[:, :1])
    g, _w = hinf_norm(sub)
    dense = sigma_max(sub, np.logspace(-1, 3, 20000)).max()
    assert g >= dense * (1 - 1e-12) and g == pytest.approx(dense, rel=1e-4)
    pytest.importorskip("slycot")
    from suspctl.analysis.norms import hinf_norm_slycot

    assert g == pytest.approx(hinf_norm_slycot(sub), rel=1e-9)


def test_gamma_falls_as_the_control_penalty_falls():
    gammas = [_design(wu=wu).gamma_achieved for wu in (1e-2, 1e-3, 1e-4)]
    assert gammas[0] > gammas[1] > gammas[2]


@pytest.mark.parametrize("name", ["sun2011_quarter_car", "study002", "study003", "study004"])
def test_state_feedback_gamma_matches_riccati_and_is_verified(name):
    params = presets.get(name).params
    p = plant(params, "velocity")
    roads_in = [n for n in p.input_labels if n.startswith("road_vel")]
    perf = {"heave_acc": 1.0, "force": 1e-3}
    if "pitch_acc" in p.output_labels:
        perf["pitch_acc"] = 1.0
    if "roll_acc" in p.output_labels:
        perf["roll_acc"] = 1.0
    d = hinf_state_feedback(p, roads_in, perf)
    assert d.info["solver_status"] == "optimal"
    assert d.gamma_achieved == pytest.approx(d.gamma_lmi, rel=1e-3)
    assert riccati_gamma(d.generalised) == pytest.approx(d.gamma_lmi, rel=0.005)
    assert np.linalg.eigvals(d.closed_loop.A).real.max() < 0


def test_full_car_with_road_velocity_inputs_handles_the_warp_integrator():
    car = presets.get("study001").params
    p = plant(car, "velocity")
    roads_in = [f"road_vel_{c}" for c in ("fl", "fr", "rl", "rr")]
    d = hinf_state_feedback(p, roads_in, {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
                                          "force": 1e-3})
    assert d.info["solver_status"] == "optimal"
    assert any("warp" in n for n in d.info["notes"])
    assert riccati_gamma(d.generalised) == pytest.approx(d.gamma_lmi, rel=0.005)
    lam = np.linalg.eigvals(d.closed_loop.A)
    marginal = lam[lam.real > -1e-9]
    assert marginal.size == 1 and abs(marginal[0]) < 1e-8  # the uncontrollable road warp
    # ... and asking for per-corner travel (which sees it) is a clear error
    with pytest.raises(InfeasibleDesignError, match="warp"):
        hinf_state_feedback(p, roads_in, {"heave_acc": 1.0, "travel_fl": 1.0, "force": 1e-3})


def test_scaling_does_not_change_the_achieved_norm():
    a = _design(scale=True)
    b = _design(scale=False)
    assert a.gamma_achieved == pytest.approx(b.gamma_achieved, rel=1e-4)
    assert a.info["conditioning_scaled"] < a.info["conditioning_raw"]


def test_no_controller_beats_the_invariant_point():
    bound = invariant_point_bound(Q002)["bound"]
    for wu in (1e-3, 1e-5, 1e-7):
        d = _design(Q002, wu=wu)
        assert d.gamma_achieved >= bound * (1 - 1e-9)
    # the tightest design gets close to it: the limit is real, not a loose estimate
    assert d.gamma_achieved < 1.1 * bound


def test_constrained_design_meets_its_limits_on_a_bump_where_the_unconstrained_fails():
    energy = 0.02  # design energy bound of the road velocity [m^2/s]
    cons = [PeakConstraint("travel", 0.08, energy), PeakConstraint("tyre_defl", TYRE, energy),
            PeakConstraint("force", 2500.0, energy)]
    t = time_vector(4.0, 1e-3)
    free = _design(wu=1e-4).simulate(BUMP, t, speed=V)
    held = _design(wu=1e-4, constraints=cons)
    res = held.simulate(BUMP, t, speed=V)
    peaks = {"travel": np.abs(res["travel"]).max(), "tyre": np.abs(res["tyre_defl"]).max(),
             "force": np.abs(res["force"]).max()}
    assert peaks["travel"] <= 0.08 and peaks["tyre"] < TYRE and peaks["force"] <= 2500.0
    violated = [np.abs(free["travel"]).max() > 0.08, np.abs(free["tyre_defl"]).max() >= TYRE,
                np.abs(free["force"]).max() > 2500.0]
    assert any(violated)
    assert held.gamma_achieved <= held.gamma_lmi * (1 + 1e-3)


def test_infeasible_constraints_raise_naming_them():
    with pytest.raises(InfeasibleDesignError, match="travel"):
        _design(constraints=[PeakConstraint("travel", 1e-4, 0.02),
                             PeakConstraint("force", 2500.0, 0.02)])


def test_pole_region_is_respected():
    d = _design(pole_region=PoleRegion(decay=3.0, damping=0.3))
    lam = np.linalg.eigvals(d.closed_loop.A)
    assert lam.real.max() <= -3.0 + 1e-6
    zeta = -lam.real / np.abs(lam)
    assert zeta.min() >= 0.3 - 1e-6


def test_output_feedback_with_transfer_function_weights_is_verified():
    s = control.tf("s")
    actuator = 1e-3 * (s / (2 * np.pi * 5) + 1) / (s / (2 * np.pi * 50) + 1)
    d = hinf_output_feedback(plant(SUN, "velocity"), ["road_vel"],
                             {"heave_acc": weighting("Wk"), "force": actuator},
                             measurements=["travel", "heave_acc"],
                             sensor_noise={"travel": 1e-3, "heave_acc": 1e-2})
    assert d.gamma_achieved == pytest.approx(d.gamma_lmi, rel=1e-3)
    assert np.linalg.eigvals(d.closed_loop.A).real.max() < 0
    assert d.controller.input_labels == ["travel", "heave_acc"]
    assert d.info["controller_order"] == d.generalised.n


def test_hinfsyn_cross_check_reports_its_achieved_norm():
    pytest.importorskip("slycot")
    d = _design(wu=1e-2)
    check = hinfsyn_check(d.generalised)
    # hinfsyn's own controller can never beat the state-feedback optimum
    assert check["gamma_achieved"] >= d.gamma_achieved * (1 - 1e-6)
    assert np.isfinite(check["gamma_reported"])


# ------------------------------------------------ constrained bound (mu = gamma^2 form)
def _comparison_quarter_constraints(travel=0.08, energy=0.01):
    return [PeakConstraint("travel", travel, energy),
            PeakConstraint("tyre_defl", Q002.static_wheel_loads()[""] / Q002.tyre_stiffness, energy),
            PeakConstraint("force", 2500.0, energy)]


def _q002(**kw):
    return hinf_state_feedback(plant(Q002, "velocity"), ["road_vel"],
                               {"heave_acc": 1.0, "force": 1e-4}, **kw)


def test_constrained_quarter_car_bound_is_tight_and_every_limit_is_met():
    free = _q002()
    d = _q002(constraints=_comparison_quarter_constraints())
    assert d.gamma_achieved <= d.gamma_lmi * (1 + 1e-3)
    assert d.gamma_lmi <= 1.01 * d.gamma_achieved  # was 70.8 against 8.416 (gamma form)
    assert d.gamma_achieved >= free.gamma_achieved * (1 - 1e-6)  # never beats the optimum
    assert set(d.peaks) == {"travel", "tyre_defl", "force"}
    for pk in d.peaks.values():
        assert 0 < pk["worst_case"] <= pk["limit"] * (1 + 1e-6)


@pytest.mark.parametrize("coordinates,energy", [("deflection", 0.04), ("absolute", 1e-4)])
def test_constrained_full_car_bound_is_within_one_percent_of_achieved(coordinates, energy):
    # the comparison's design: on deflection coordinates (the default) the road enters as
    # its velocity (energy in m^2/s); on absolute positions as its height (m^2 s)
    car = presets.get("study000").params
    corners = ("fl", "fr", "rl", "rr")
    cons = [PeakConstraint(f"travel_{c}", 0.08, energy) for c in corners]
    cons.append(PeakConstraint("force", 2500.0, energy))
    d = hinf_state_feedback(plant(car), [f"road_{c}" for c in corners],
                            {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0, "force": 1e-3},
                            constraints=cons, coordinates=coordinates)
    assert d.info["coordinates"] == coordinates
    assert d.gamma_achieved <= d.gamma_lmi * (1 + 1e-3)
    assert d.gamma_lmi <= 1.01 * d.gamma_achieved  # was 81 488 against 508.3 (absolute)
    if coordinates == "deflection":  # the velocity-form problem, whose optimum is known
        free = hinf_state_feedback(plant(car, "velocity"), [f"road_vel_{c}" for c in corners],
                                   {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
                                    "force": 1e-3})
        assert d.gamma_achieved >= free.gamma_achieved * (1 - 1e-6)
    assert len(d.peaks) == 8
    assert all(pk["worst_case"] <= pk["limit"] * (1 + 1e-6) for pk in d.peaks.values())


def test_worst_case_peak_is_reached_by_the_worst_disturbance():
    """Second route for sqrt(E c W c'): drive the loop with the input that maximises
    s(T) for energy E, w(t) = sqrt(E / c W_T c') B1' exp(A'(T - t)) c', and simulate."""
    import scipy.linalg

    E = 0.01
    d = _q002(constraints=_comparison_quarter_constraints(travel=0.03, energy=E))
    assert d.peaks["travel"]["worst_case"] == pytest.approx(0.03, rel=0.2)  # active
    gp, K = d.generalised, d.K_reduced
    Acl = gp.A + gp.B2 @ K
    p = plant(Q002, "velocity")
    c = np.asarray(p.C)[p.output_labels.index("travel")]
    T, dt = 8.0, 1e-3
    t = np.arange(0.0, T + dt / 2, dt)
    W_T = scipy.linalg.solve_continuous_lyapunov(Acl, -gp.B1 @ gp.B1.T)
    W_T -= scipy.linalg.expm(Acl * T) @ W_T @ scipy.linalg.expm(Acl * T).T
    step = scipy.linalg.expm(Acl.T * dt)  # e^{A'(T - t)} c, from t = T backwards
    ET = np.empty((t.size, c.size))
    ET[-1] = c
    for k in range(t.size - 2, -1, -1):
        ET[k] = step @ ET[k + 1]
    w = np.sqrt(E / (c @ W_T @ c)) * (ET @ gp.B1).ravel()
    energy = np.sum((w[1:]**2 + w[:-1]**2) / 2) * dt
    assert energy == pytest.approx(E, rel=1e-3)
    resp = control.forced_response(control.ss(Acl, gp.B1, c[None, :], 0), t, w)
    peak = np.abs(resp.outputs).max()
    assert peak == pytest.approx(d.peaks["travel"]["worst_case"], rel=2e-3)


# --------------------------------------------- output feedback on the weighted benchmark
def _state_feedback_part(gp):
    from suspctl.design.hinf.generalised import GeneralisedPlant

    return GeneralisedPlant(gp.A, gp.B1, gp.B2, gp.C1, gp.D11, gp.D12, gp.states,
                            gp.disturbances, gp.controls, gp.performance, n_plant=gp.n_plant)


@pytest.mark.parametrize("beta", [0.01, 0.99])
def test_output_feedback_solves_the_weighted_benchmark_near_the_optimum(beta):
    from suspctl.design import riccati_gamma_output, weighted_quarter_car

    problem = weighted_quarter_car(Q002, beta)
    gp = problem.generalised()
    assert gp.n == 9 and gp.C2.shape[0] == 2
    optimum = riccati_gamma_output(gp, rtol=1e-7)  # two-Riccati bisection (DGKF)
    lower = riccati_gamma(_state_feedback_part(gp))  # full information: a lower bound
    assert lower < optimum
    d = hinf_output_feedback(**problem.kwargs())  # the default path (refused before)
    assert d.gamma_achieved <= d.gamma_lmi * (1 + 1e-3)
    assert d.gamma_achieved >= optimum * (1 - 1e-6)  # nothing beats the optimum
    assert d.gamma_achieved <= optimum * 1.005
    assert np.linalg.eigvals(d.closed_loop.A).real.max() < 0
    assert d.controller.input_labels == ["travel", "heave_acc"]


def test_two_riccati_optimum_agrees_with_slicot():
    """SLICOT's sb10ad (Glover-Doyle formulas) finds a controller just above the
    bisection's optimum and none just below it."""
    slycot = pytest.importorskip("slycot")
    from suspctl.design import riccati_gamma_output, weighted_quarter_car

    gp = weighted_quarter_car(Q002, 0.5).generalised()
    opt = riccati_gamma_output(gp, rtol=1e-7)
    B = np.hstack([gp.B1, gp.B2])
    C = np.vstack([gp.C1, gp.C2])
    D = np.block([[gp.D11, gp.D12], [gp.D21, gp.D22]])
    args = (gp.n, B.shape[1], C.shape[0], 1, 2)
    out = slycot.sb10ad(*args, opt * 1.002, gp.A, B, C, D, job=4)
    cl = control.ss(*out[5:9])
    assert hinf_norm(cl)[0] <= opt * 1.002
    from slycot.exceptions import SlycotArithmeticError

    with pytest.raises(SlycotArithmeticError):  # no controller below the optimum
        slycot.sb10ad(*args, opt * 0.998, gp.A, B, C, D, job=4)


def test_slicot_at_a_stated_level_achieves_it():
    pytest.importorskip("slycot")
    d = _design(Q002, wu=1e-3)
    check = hinfsyn_check(d.generalised, gamma=1.001 * d.gamma_lmi)
    assert d.gamma_achieved * (1 - 1e-6) <= check["gamma_achieved"] <= 1.001 * d.gamma_lmi


# ------------------------------------------------------------------ the design protocol
def test_a_car_model_gives_the_design_of_its_plant():
    from suspctl.model import car_model

    perf = {"heave_acc": 1.0, "force": 1e-3}
    by_model = hinf_state_feedback(car_model(Q002, road="velocity"), ["road_vel"], perf)
    by_plant = hinf_state_feedback(plant(Q002, "velocity"), ["road_vel"], perf)
    assert by_model.gamma_lmi == by_plant.gamma_lmi
    assert np.array_equal(by_model.gains["K"], by_plant.gains["K"])


def test_close_on_a_heavier_car_has_the_poles_of_a_plus_b_k():
    """The same gain on another car, by hand: u = K y with y = C x (static sensors)."""
    import dataclasses

    d = _design(Q002)
    heavy = plant(dataclasses.replace(Q002, sprung_mass=1.3 * Q002.sprung_mass), "velocity")
    loop = d.close(heavy)
    C = np.asarray(heavy.C)[[heavy.output_labels.index(s) for s in d.sensors]]
    B = np.asarray(heavy.B)[:, [heavy.input_labels.index(a) for a in d.actuators]]
    by_hand = np.sort_complex(np.linalg.eigvals(np.asarray(heavy.A) + B @ d.gains["K"] @ C))
    assert np.allclose(np.sort_complex(np.linalg.eigvals(np.asarray(loop.A))), by_hand,
                       rtol=1e-9)
    own = np.sort_complex(np.linalg.eigvals(np.asarray(d.close(plant(Q002, "velocity")).A)))
    assert np.allclose(own, np.sort_complex(d.poles()), rtol=1e-9)
    assert not np.allclose(own, by_hand, rtol=1e-3)  # the heavier car is another loop


def test_timings_sum_to_no_more_than_the_whole_design():
    t = _design(Q002).timings
    assert set(t) == {"build_s", "compile_s", "solve_s", "verify_s", "wall_s"}
    assert 0 < t["build_s"] + t["solve_s"] + t["verify_s"] <= t["wall_s"]


def test_an_unstable_loop_raises_unstable_system_error(monkeypatch):
    """A gain that destabilises the plant (the LMI's, reversed and tripled, as a sign
    error in the controller would give) is refused with the typed error, not SolverError."""
    import suspctl.design.hinf.state_feedback as hinf_module
    from suspctl.errors import SolverError, UnstableSystemError

    real = hinf_module.static_controller
    monkeypatch.setattr(hinf_module, "static_controller",
                        lambda gain, *a: real(-3 * np.asarray(gain), *a))
    with pytest.raises(UnstableSystemError, match="unstable") as err:
        _design(Q002)
    assert not isinstance(err.value, SolverError)


# ----------------------------------------------- the central Riccati controller
def _comparison_channel(comfort):
    from suspctl.design import rules
    from suspctl.model import car_model

    qc = presets.get("study002").params
    w = {k: float(np.sqrt(v)) for k, v in
         rules.bryson_weights(car_model(qc), 0.08, comfort=comfort).items()}
    w["force"] = 1 / 2500.0
    return qc, w


@pytest.mark.parametrize("comfort", [0.01, 0.1, 1.0])
def test_the_riccati_design_is_determined_by_its_problem(comfort):
    # a 1e-11 relative change of the plant (round-off) moves the minimum-gamma LMI's gain
    # by ~1e-3 (a flat optimum); the central controller moves by round-off only
    import control as ct

    from suspctl.design.hinf.checks import invariant_point_bound

    qc, w = _comparison_channel(comfort)
    pv = plant(qc, road="velocity")
    gains = []
    for eps in (0.0, 1e-11, -1e-11):
        p = ct.ss(pv.A * (1 + eps), pv.B, pv.C, pv.D, inputs=pv.input_labels,
                  outputs=pv.output_labels, states=pv.state_labels)
        h = hinf_state_feedback(p, ["road_vel"], w, method="riccati", gamma_margin=0.05)
        gains.append(h.gains["K"].ravel())
    gains = np.array(gains)
    assert (np.ptp(gains, axis=0) / np.abs(gains).max(axis=0)).max() < 1e-7
    g_opt = h.info["gamma_optimal"]
    assert h.gamma_lmi == pytest.approx(1.05 * g_opt, rel=1e-12)
    assert g_opt <= h.gamma_achieved * (1 + 1e-6) <= h.gamma_lmi * (1 + 1e-6)
    # the optimum agrees with the independent Riccati bisection, and sits above the
    # channel's invariant-point floor (the acceleration term alone at wheel hop)
    assert g_opt == pytest.approx(riccati_gamma(h.generalised, rtol=1e-7), rel=1e-5)
    assert g_opt > invariant_point_bound(qc, weight=np.sqrt(comfort))["bound"] * (1 + 1e-3)


def test_the_riccati_method_refuses_what_it_cannot_impose():
    qc, w = _comparison_channel(0.1)
    with pytest.raises(ValueError, match="riccati"):
        hinf_state_feedback(plant(qc, road="velocity"), ["road_vel"], w, method="riccati",
                            constraints=[PeakConstraint("travel", 0.08, 0.01)])
    with pytest.raises(ValueError, match="gamma_margin"):
        hinf_state_feedback(plant(qc, road="velocity"), ["road_vel"], w, method="riccati",
                            gamma_margin=0.0)
