"""The design protocol (issue 11, section 1): every entry point takes the car model
first, every result has controller, closed_loop, timings and close(plant), and close()
on a perturbed car is the same controller closed by hand on that car."""

import control
import numpy as np
import pytest
from cars import P003, P004, QC

from suspctl import roads
from suspctl.closedloop import with_state_outputs
from suspctl.design import (
    Bump,
    Design,
    DesignResult,
    LimitSet,
    Objective,
    PassiveResult,
    PidStudy,
    SasGains,
    SemiActiveSkyhook,
    TunedToLimits,
    clipped_skyhook,
    groundhook_design,
    idt_for,
    lqr_design,
    optimise_passive,
    pd_cascade,
    pid_sweep,
    sas_controller,
    sas_design,
    skyhook_design,
    tune_pd,
    tune_to_limits,
)
from suspctl.errors import InfeasibleDesignError, UnknownNameError
from suspctl.model import car_model
from suspctl.specs import Scenario

HEAVY = 1.5  # perturbed sprung mass factor


def _eig(A):
    return np.sort_complex(np.linalg.eigvals(np.asarray(A, dtype=float)))


def _by_hand_static(plant, controller):
    """Eigenvalues of x' = (A + B_u K C_s) x for a static controller K on sensors
    without feedthrough from the forces (checked)."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (plant.A, plant.B, plant.C, plant.D))
    si = [list(plant.output_labels).index(s) for s in controller.input_labels]
    ui = [list(plant.input_labels).index(a) for a in controller.output_labels]
    assert not np.any(D[np.ix_(si, ui)]), "by-hand formula needs no force feedthrough"
    K = np.asarray(controller.D, dtype=float)
    return _eig(A + B[:, ui] @ K @ C[si])


def _check_protocol(r):
    assert isinstance(r, Design)
    assert isinstance(r.timings, dict)
    assert np.isfinite(r.timings["wall_s"]) and r.timings["wall_s"] > 0
    assert r.controller is not None and r.closed_loop is not None
    assert callable(r.close)


# ------------------------------------------------------------- fields per family
def test_rule_and_closed_form_designs_follow_the_protocol():
    quarter = car_model(QC)
    pitch = car_model(P003)
    roll = car_model(P004)
    gains = SasGains(attitude={"heave": (1e3, 5e3), "pitch": (1e3, 5e3)},
                     ride={"front": (1e3, 500.0), "rear": (1e3, 500.0)})
    results = {
        "skyhook": skyhook_design(quarter, 2500.0),
        "groundhook": groundhook_design(quarter, 500.0),
        "lqr": lqr_design(quarter, {"heave_acc": 1.0, "travel": 1e4}, force_weight=1e-7),
        "lqr_absolute": lqr_design(quarter, {"heave_acc": 1.0, "travel": 1e4},
                                   force_weight=1e-7, coordinates="absolute"),
        "sas": sas_design(pitch, gains, "both"),
        "pd_cascade": pd_cascade(roll, {"roll": (2e4, 3e3)}),
    }
    for name, r in results.items():
        _check_protocol(r)
        assert isinstance(r, DesignResult), name
    for name in ("skyhook", "groundhook", "lqr", "lqr_absolute"):
        assert results[name].plant is quarter.plant, name  # the plant the caller passed
    assert results["sas"].plant is pitch.plant
    assert results["pd_cascade"].plant is roll.plant
    # the full-state design closes on the plant's state outputs, and its loop() breaks
    lqr_abs = results["lqr_absolute"]
    assert all(s.startswith("state_") or s in quarter.plant.state_labels
               for s in lqr_abs.sensors)
    assert lqr_abs.loop("force").ninputs == 1


def test_a_bare_plant_is_enough_where_no_geometry_is_needed():
    p = car_model(QC).plant
    a = skyhook_design(p, 2500.0)
    b = skyhook_design(car_model(QC), 2500.0)
    np.testing.assert_array_equal(a.closed_loop.A, b.closed_loop.A)
    assert a.plant is p


def test_searched_designs_and_studies_follow_the_protocol():
    roll = car_model(P004)
    idt = idt_for(roll)
    kw = dict(measurement="roll", actuators=idt.actuators,
              output_map=idt.T[:, idt.modes.index("roll")], response="roll",
              step_input="road_left", step_height=0.05, window=(0.0, 2.0))
    pd = tune_pd(roll, maxiter=4, popsize=5, seed=1, progress=False,
                 bounds=((1e3, 1e6), (1e3, 1e6)), settling_max=2.0, overshoot_max=50.0, **kw)
    _check_protocol(pd)
    assert "wall_s" not in pd.info and pd.timings["search_s"] <= pd.timings["wall_s"]

    study = pid_sweep(roll, "kp", np.logspace(3, 6, 5), base={"kd": 1e4}, **kw)
    assert isinstance(study, PidStudy)
    _check_protocol(study)
    best = study.best
    assert study.stable[best]
    assert study.rms[best] == np.min(study.rms[study.stable])
    # the study's controller is the PID at that value, closed by name on its plant
    assert study.controller.input_labels == ["roll"]
    np.testing.assert_allclose(_eig(study.closed_loop.A),
                               _eig(study.close(roll.plant).A))


def test_a_sweep_without_a_stable_loop_has_no_controller():
    from suspctl.errors import UnstableSystemError

    # a double integrator under kp = 0 stays marginally stable at best: not stable
    p = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]],
                   [[1.0, 0.0], [0.0, 1.0]], [[0.0, 0.0], [0.0, 0.0]],
                   inputs=["road", "force"], outputs=["travel", "travel_vel"], name="int")
    study = pid_sweep(p, "kp", [0.0], measurement="travel", actuators=["force"],
                      response="travel", step_input="road", window=(0.0, 1.0))
    assert not study.stable.any()
    with pytest.raises(UnstableSystemError, match="no kp"):
        study.best  # noqa: B018
    with pytest.raises(AttributeError, match="no kp"):  # the field does not exist
        study.controller  # noqa: B018
    assert not isinstance(study, Design)
    with pytest.raises(UnstableSystemError):
        study.close(p)


def test_tuned_to_limits_and_its_design_close_alike():
    quarter = car_model(QC)
    sc = Scenario("ISO C", roads.ISO8608("C", seed=1, fade_in=1.0), duration=3.0, speed=20.0)
    tuned = tune_to_limits(lambda s: skyhook_design(quarter, 1000.0 * s), LimitSet(0.08, 4000.0),
                           sc, QC.static_wheel_loads(), bounds=(0.5, 5.0), grid=3, refine=1)
    assert isinstance(tuned, TunedToLimits)
    _check_protocol(tuned)
    assert tuned.controller is tuned.design.controller
    heavy = quarter.replace(sprung_mass=HEAVY * QC.sprung_mass)
    np.testing.assert_array_equal(tuned.close(heavy.plant).A, tuned.design.close(heavy.plant).A)


def test_tune_to_limits_refuses_a_build_that_returns_a_bare_loop():
    quarter = car_model(QC)
    sc = Scenario("ISO C", roads.ISO8608("C", seed=1), duration=2.0, speed=20.0)
    with pytest.raises(TypeError, match="design result"):
        tune_to_limits(lambda s: skyhook_design(quarter, 1000.0 * s).closed_loop,
                       LimitSet(0.08, 4000.0), sc, QC.static_wheel_loads(),
                       bounds=(0.5, 5.0), grid=2, refine=0)


def test_the_passive_result_has_an_empty_controller_and_its_car_as_loop():
    quarter = car_model(QC)
    bump = Bump(roads.HalfSineBump(0.1, 1.0), t_end=2.0, speed=10.0)
    res = optimise_passive(quarter, {"damping": (500.0, 3000.0)},
                           [Objective("RC", "heave_acc", bump)], pop_size=8, generations=3,
                           seed=1, progress=False)
    assert isinstance(res, PassiveResult)
    _check_protocol(res)
    assert not hasattr(res, "wall_s")
    assert res.controller.ninputs == 0 and res.controller.noutputs == 0
    assert res.controller.nstates == 0
    chosen = res.params[res.chosen]
    np.testing.assert_array_equal(res.closed_loop.A, car_model(chosen).plant.A)
    # the chosen car is the design its objective value belongs to
    from suspctl.design import evaluate_objectives

    np.testing.assert_allclose(evaluate_objectives([chosen], [Objective("RC", "heave_acc", bump)])[0],
                               res.F[res.chosen], rtol=1e-9)
    # on a heavier car: the design's damping, the perturbed body mass
    heavy = quarter.replace(sprung_mass=HEAVY * QC.sprung_mass)
    by_hand = heavy.replace(damping=chosen.damping).plant
    np.testing.assert_array_equal(res.close(heavy).A, by_hand.A)
    assert not np.allclose(res.close(heavy).A, res.closed_loop.A)
    with pytest.raises(TypeError, match="car_model"):
        res.close(heavy.plant)  # parameters cannot be put on a bare plant


def test_the_semi_active_skyhook_recloses_on_a_perturbed_car():
    quarter = car_model(QC)
    semi = clipped_skyhook(quarter, 2500.0, 300.0, 3000.0)
    assert isinstance(semi, SemiActiveSkyhook)
    _check_protocol(semi)
    assert semi.closed_loop is semi  # nonlinear: the loop is the object itself
    np.testing.assert_allclose(semi.controller(np.array([1.0]), np.array([1.0])), [2500.0])
    heavy = quarter.replace(sprung_mass=HEAVY * QC.sprung_mass)
    other = semi.close(heavy)
    direct = clipped_skyhook(heavy, 2500.0, 300.0, 3000.0)
    np.testing.assert_array_equal(other.plant.A, direct.plant.A)
    assert not np.allclose(other.plant.A, semi.plant.A)


# ---------------------------------------------------- close() on a perturbed car
@pytest.mark.parametrize("build", [
    lambda m: skyhook_design(m, 2500.0),
    lambda m: groundhook_design(m, 800.0),
    lambda m: lqr_design(m, {"heave_acc": 1.0, "travel": 1e4}, force_weight=1e-7),
], ids=["skyhook", "groundhook", "lqr"])
def test_close_on_a_perturbed_car_is_the_controller_closed_by_hand(build):
    quarter = car_model(QC)
    d = build(quarter)
    heavy = quarter.replace(sprung_mass=HEAVY * QC.sprung_mass)
    loop = d.close(heavy.plant)
    by_hand = _by_hand_static(heavy.plant, d.controller)
    np.testing.assert_allclose(_eig(loop.A), by_hand, rtol=1e-9, atol=1e-9)
    # a heavier body moves the poles; the design's own loop keeps the nominal ones
    assert not np.allclose(_eig(loop.A), _eig(d.closed_loop.A), rtol=1e-3)
    np.testing.assert_allclose(_eig(d.closed_loop.A),
                               _by_hand_static(quarter.plant, d.controller), rtol=1e-9,
                               atol=1e-9)
    np.testing.assert_array_equal(d.close(heavy).A, loop.A)  # a CarModel gives its plant


def test_close_of_a_full_state_lqr_on_a_perturbed_car_is_a_minus_bk():
    quarter = car_model(QC)
    d = lqr_design(quarter, {"heave_acc": 1.0, "travel": 1e4}, force_weight=1e-7,
                   coordinates="absolute")
    heavy = quarter.replace(sprung_mass=HEAVY * QC.sprung_mass)
    p = heavy.plant
    fi = [list(p.input_labels).index("force")]
    K = d.gains["K"]
    by_hand = _eig(np.asarray(p.A) - np.asarray(p.B)[:, fi] @ K)
    np.testing.assert_allclose(_eig(d.close(p).A), by_hand, rtol=1e-9, atol=1e-9)
    assert _by_hand_static(with_state_outputs(p), d.controller).shape == by_hand.shape


def test_close_of_a_multi_corner_sas_on_a_perturbed_car_is_closed_by_hand():
    pitch = car_model(P003)
    d = sas_design(pitch, presets_gains(), "both")
    heavy = pitch.replace(sprung_mass=HEAVY * P003.sprung_mass)
    loop = d.close(heavy.plant)
    np.testing.assert_allclose(_eig(loop.A), _by_hand_static(heavy.plant, d.controller),
                               rtol=1e-9, atol=1e-9)
    assert not np.allclose(_eig(loop.A), _eig(d.closed_loop.A), rtol=1e-3)


def presets_gains():
    from suspctl.design import GAINS_003

    return GAINS_003["step40"]["both"]


# ------------------------------------------------------------------ typed errors
@pytest.mark.parametrize("fn", [
    lambda a: sas_design(a, presets_gains(), "both"),
    lambda a: sas_controller(a, presets_gains(), "both"),
    lambda a: pd_cascade(a, {"pitch": (1e3, 1e2)}),
    lambda a: idt_for(a),
    lambda a: clipped_skyhook(a, 1000.0, 100.0, 2000.0),
], ids=["sas_design", "sas_controller", "pd_cascade", "idt_for", "clipped_skyhook"])
def test_designs_that_need_geometry_refuse_bare_params_or_a_plant(fn):
    with pytest.raises(TypeError, match=r"car_model\(params\)"):
        fn(P003)
    with pytest.raises(TypeError, match=r"bare plant.*car_model\(params\)"):
        fn(car_model(P003).plant)


def test_optimise_passive_refuses_bare_params():
    bump = Bump(roads.HalfSineBump(0.1, 1.0), t_end=2.0, speed=10.0)
    with pytest.raises(TypeError, match=r"car_model\(params\)"):
        optimise_passive(QC, {"damping": (500.0, 3000.0)}, [Objective("RC", "heave_acc", bump)],
                         progress=False)


def test_lqr_without_a_stabilising_solution_is_an_infeasible_design():
    # an unstable mode the force cannot reach: no stabilising Riccati solution
    p = control.ss([[1.0, 0.0], [0.0, -1.0]], [[0.0], [1.0]], [[1.0, 1.0]], [[0.0]],
                   inputs=["force"], outputs=["travel"], name="uncontrollable")
    with pytest.raises(InfeasibleDesignError, match="no stabilising solution"):
        lqr_design(p, {"travel": 1.0})


def test_a_nonlinear_scenario_is_refused_on_the_linear_loop():
    # tune_to_limits and LimitSet.check go through simulate_scenario's road cache; a
    # scenario with travel limits must not quietly run on the linear closed loop.
    from suspctl.design import NonlinearRoad, simulate_scenario
    from suspctl.nonlinear import Limits

    d = skyhook_design(car_model(QC), 2000.0)
    bump = roads.HalfSineBump(0.05, 1.0)
    linear = Scenario("bump", bump, duration=1.0, speed=10.0)
    assert simulate_scenario(d, linear)["heave"].shape == (1001,)
    with pytest.raises(ValueError, match="nonlinear"):
        simulate_scenario(d, NonlinearRoad(bump, 1.0, Limits(lift_off=True), speed=10.0))


def test_a_coefficient_dict_must_name_exactly_the_actuators():
    pitch = car_model(P003)
    ok = skyhook_design(pitch, {"force_front": 2000.0, "force_rear": 1800.0})
    assert ok.gains == {"c_sky_force_front": 2000.0, "c_sky_force_rear": 1800.0}
    with pytest.raises(UnknownNameError, match="force_rear"):   # one missing
        skyhook_design(pitch, {"force_front": 2000.0})
    with pytest.raises(UnknownNameError, match="force_rare"):   # one misspelt
        skyhook_design(pitch, {"force_front": 2000.0, "force_rear": 1.0, "force_rare": 1.0})


@pytest.mark.parametrize("coordinates", ["absolute", "deflection"])
def test_hinf_keeps_the_plant_the_caller_passed(coordinates):
    from suspctl.design import hinf_state_feedback

    model = car_model(QC, road="velocity")
    d = hinf_state_feedback(model, ["road_vel"], {"heave_acc": 1.0, "force": 1e-4},
                            coordinates=coordinates)
    assert d.plant is model.plant
    assert "compile_s" not in d.timings or np.isfinite(d.timings["compile_s"])
    np.testing.assert_allclose(np.sort_complex(d.close(model.plant).poles()),
                               np.sort_complex(d.closed_loop.poles()), rtol=1e-9)
