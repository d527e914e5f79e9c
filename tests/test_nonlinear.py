"""The nonlinear car: linear limit, agreement with solve_ivp, physics, bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.design import clipped_skyhook, lqr_design, pd_cascade, skyhook_design
from suspctl.design.result import finish, static_controller
from suspctl.errors import SimulationDivergedError, UnknownNameError
from suspctl.model import car_model
from suspctl.nonlinear import (
    Limits,
    Stop,
    reference_simulate,
    simulate,
    simulate_batch,
    static_tyre_loads,
)
from suspctl.plants import mechanics, plant
from suspctl.sim import simulate as linear_simulate
from suspctl.sim import time_vector

QC = presets.get("study002").params
BUMP = roads.HalfSineBump(0.1, 1.0, at=0.2)
SPEED = roads.kmh(36)


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


def _same_as_linear(lin, res):
    """Every linear output to 1e-9 of its peak (a signal that is zero by symmetry, e.g.
    roll on identical tracks, to 1e-9 of a thousandth of the largest signal: rounding)."""
    floor = 1e-3 * max(np.abs(lin[n]).max() for n in lin.output_names)
    for name in lin.output_names:
        assert name in res.output_names, name
        err = np.abs(res[name] - lin[name]).max()
        assert err <= 1e-9 * max(np.abs(lin[name]).max(), floor), name


# ------------------------------------------------------------ linear limit
@pytest.mark.parametrize("name", ["study002", "study003", "study004", "study000_absorber"])
def test_limits_off_reproduce_the_linear_simulation(name):
    car = presets.get(name).params
    t = time_vector(1.0, 1e-3)
    kw = {"wheelbase": car.wheelbase} if hasattr(car, "wheelbase") else {}
    lin = linear_simulate(plant(car), BUMP, t, speed=SPEED, **kw)
    res = simulate(car, BUMP, t, limits=Limits(), speed=SPEED, **kw)
    _same_as_linear(lin, res)
    assert np.all(res["contact" + ("" if name == "study002" else f"_{res.corners[0]}")] == 1)


def test_limits_that_are_never_reached_change_nothing():
    t = time_vector(1.0, 1e-3)
    lin = linear_simulate(plant(QC), roads.HalfSineBump(0.01, 1.0), t, speed=SPEED)
    lim = Limits(lift_off=True, compression_stop=Stop(0.05, 2e5), rebound_stop=Stop(0.05, 2e5))
    res = simulate(QC, roads.HalfSineBump(0.01, 1.0), t, limits=lim, speed=SPEED)
    _same_as_linear(lin, res)


def _designs():
    p = plant(QC)
    lqr = lqr_design(p, {"heave_acc": 1.0, "travel": 1 / 0.08**2, "tyre_defl": 1 / 0.01**2},
                     force_weight=1 / 2500**2)
    roll = presets.get("study004").params
    pd = pd_cascade(car_model(roll), {"roll": (2e4, 3e3)})
    full = presets.get("study000_absorber").params
    sky = skyhook_design(plant(full), 1500.0)
    pv = plant(QC, road="velocity")
    lqr_v = lqr_design(pv, {"heave_acc": 1.0, "travel": 1 / 0.08**2}, force_weight=1 / 2500**2)
    return [(QC, lqr), (roll, pd), (full, sky), (QC, lqr_v)]


@pytest.mark.parametrize("k", range(4))
def test_closed_loops_with_limits_off_reproduce_the_linear_closed_loop(k):
    car, design = _designs()[k]
    t = time_vector(1.0, 1e-3)
    kw = {"wheelbase": car.wheelbase} if hasattr(car, "wheelbase") else {}
    road = roads.CosineBump(0.05, 1.0, at=0.2) if k == 3 else BUMP
    if k == 1:
        kw["right"] = None  # one-sided bump: the roll loop acts
    lin = design.simulate(road, t, speed=SPEED, **kw)
    res = simulate(car, road, t, limits=Limits(), design=design, speed=SPEED, **kw)
    _same_as_linear(lin, res)


# ------------------------------------------------------ against solve_ivp
def _agree(res, ref, names, peak_tol=5e-3):
    for name in names:
        a, b = np.abs(res[name]).max(), np.abs(ref[name]).max()
        assert abs(a - b) <= peak_tol * b, (name, a, b)
    for key, times in ref.events.items():
        if key in res.margins:
            mine = res.switching_times(key)
            assert mine.size == times.size, (key, mine, times)
            assert np.abs(mine - times).max() < 1e-3, (key, mine, times)


def test_lift_off_and_stops_agree_with_solve_ivp():
    t = time_vector(0.8, 1e-3)
    lim = Limits(lift_off=True, compression_stop=Stop(0.05, 10 * QC.spring_stiffness),
                 rebound_stop=Stop(0.08, 10 * QC.spring_stiffness, 300.0))
    res = simulate(QC, BUMP, t, limits=lim, speed=SPEED)
    ref = reference_simulate(QC, BUMP, t, limits=lim, speed=SPEED)
    assert ref.events["lift_off"].size >= 2 and ref.events["compression_stop"].size >= 2
    _agree(res, ref, ["heave_acc", "travel", "tyre_force_total", "wheel_acc", "stop_force"])
    assert abs(res.airborne_s() - ref.airborne_s()) < 1e-3


def test_saturated_lagging_rate_limited_lqr_agrees_with_solve_ivp():
    car, design = _designs()[0]
    t = time_vector(0.6, 1e-3)
    lim = Limits(lift_off=True, compression_stop=Stop(0.05, 2e5, 500.0), force_limit=800.0,
                 bandwidth_hz=10.0, force_rate_limit=2e4)
    res = simulate(car, BUMP, t, limits=lim, design=design, speed=SPEED)
    ref = reference_simulate(car, BUMP, t, limits=lim, design=design, speed=SPEED)
    _agree(res, ref, ["heave_acc", "travel", "tyre_force_total", "force"])
    assert np.abs(res["force"]).max() <= 800.0 * (1 + 1e-9)
    assert 0 < res.saturated_fraction() < 1


def test_full_car_with_seat_and_damped_tyres_agrees_with_solve_ivp():
    car = presets.get("study000").params  # full car with seat, damped tyres
    t = time_vector(0.6, 1e-3)
    lim = Limits(lift_off=True, compression_stop=Stop(0.04, 2e5))
    kw = {"speed": SPEED, "wheelbase": car.wheelbase, "right": None}
    res = simulate(car, BUMP, t, limits=lim, **kw)
    ref = reference_simulate(car, BUMP, t, limits=lim, **kw)
    _agree(res, ref, ["heave_acc", "seat_acc", "travel_fl", "tyre_force_total_fl"])


def test_clipped_skyhook_is_the_semi_active_skyhook():
    car0 = dataclasses.replace(QC, damping=0.0)
    t = time_vector(1.0, 1e-3)
    ref = clipped_skyhook(car_model(QC), 2500.0, 300.0, 3000.0).simulate(BUMP, t, speed=SPEED)
    res = simulate(car0, BUMP, t, limits=Limits(damper_bounds=(300.0, 3000.0)),
                   design=skyhook_design(plant(car0), 2500.0), speed=SPEED)
    for name in ("heave_acc", "travel", "force"):
        assert abs(np.abs(res[name]).max() - np.abs(ref[name]).max()) < 5e-3 * np.abs(ref[name]).max()
    # a damper only dissipates
    assert np.all(res["force"] * res["travel_vel"] <= 1e-9)


# ------------------------------------------------------------- physics
def test_static_tyre_loads_are_the_weights_they_carry():
    assert static_tyre_loads(mechanics(QC)).ravel()[0] == pytest.approx(QC.static_wheel_loads()[""], rel=1e-12)
    pitch = presets.get("study003").params
    loads = static_tyre_loads(mechanics(pitch)).ravel()
    expect = pitch.static_wheel_loads()
    assert loads == pytest.approx([expect["front"], expect["rear"]], rel=1e-12)
    full = presets.get("study000_absorber").params
    total = 9.81 * (full.sprung_mass + full.seat.mass + full.absorber.mass
                    + sum(c.unsprung_mass for c in full.corners.values()))
    assert static_tyre_loads(mechanics(full)).sum() == pytest.approx(total, rel=1e-12)


def test_a_wheel_in_the_air_carries_no_load():
    t = time_vector(1.0, 1e-3)
    res = simulate(QC, BUMP, t, limits=Limits(lift_off=True), speed=SPEED)
    total, contact = res["tyre_force_total"], res["contact"]
    assert total.min() >= 0.0
    assert np.all(total[contact == 0] == 0.0) and np.all(total[contact == 1] > 0)
    assert res["tyre_force"] == pytest.approx(total - QC.static_wheel_loads()[""], abs=1e-9)
    assert res.airborne_s() > 0.01
    # the linear tyre pulls the wheel down through the same interval
    lin = linear_simulate(plant(QC), BUMP, t, speed=SPEED)
    assert (QC.static_wheel_loads()[""] + lin["tyre_force"]).min() < 0


def test_a_stop_limits_the_travel():
    t = time_vector(1.0, 1e-3)
    lin = linear_simulate(plant(QC), BUMP, t, speed=SPEED)
    stiff = simulate(QC, BUMP, t, limits=Limits(compression_stop=Stop(0.03, 1e6)), speed=SPEED)
    soft = simulate(QC, BUMP, t, limits=Limits(compression_stop=Stop(0.03, 1e5)), speed=SPEED)
    assert lin["travel"].min() < -0.06
    # the stiffer the stop, the less it is penetrated
    assert lin["travel"].min() < soft["travel"].min() < stiff["travel"].min() < -0.03
    assert stiff.stop_contacts() >= 1 and stiff["stop_force"].max() > 0


def test_a_batch_is_its_members():
    cars = [QC, dataclasses.replace(QC, damping=2000.0)]
    t = time_vector(0.5, 1e-3)
    lim = Limits(lift_off=True, compression_stop=Stop(0.05, 2e5))
    b = simulate_batch(cars, BUMP, t, limits=lim, speed=SPEED)
    for i, car in enumerate(cars):
        one = simulate(car, BUMP, t, limits=lim, speed=SPEED)
        assert b["heave_acc"][i] == pytest.approx(one["heave_acc"], rel=1e-9, abs=1e-9)  # iteration stops at 1e-9


# ------------------------------------------------------------ bad input
@pytest.mark.parametrize("make, words", [
    (lambda: Stop(-0.01, 1e5), "clearance"),
    (lambda: Stop(0.05, 0.0), "stiffness"),
    (lambda: Limits(damper_bounds=(3000.0, 300.0)), "c_min"),
    (lambda: Limits(bandwidth_hz=0.0), "bandwidth_hz"),
    (lambda: Limits(force_limit=-1.0), "force_limit"),
    (lambda: Limits(force_rate_limit=1e4), "bandwidth_hz"),
    (lambda: Limits(compression_stop=0.05), "Stop"),
    (lambda: Limits(lift_off=1), "lift_off"),
])
def test_bad_limits_raise_named_errors(make, words):
    with pytest.raises(ValueError, match=words):
        make()


def test_bad_runs_raise_named_errors():
    t = time_vector(0.2, 1e-3)
    with pytest.raises(ValueError, match="corners"):
        simulate(QC, BUMP, t, limits=Limits(force_limit={"fl": 1000.0}),
                 design=skyhook_design(plant(QC), 1000.0), speed=SPEED)
    with pytest.raises(ValueError, match="not finite"):
        simulate(QC, {"road": np.full(t.size, np.nan)}, t, limits=Limits())
    with pytest.raises(ValueError, match="increasing"):
        simulate(QC, BUMP, t[::-1], limits=Limits(), speed=SPEED)
    other = dataclasses.replace(QC, spring_stiffness=20000.0)
    with pytest.raises(ValueError, match="different car"):
        simulate(other, BUMP, t, limits=Limits(), design=skyhook_design(plant(QC), 1e3),
                 speed=SPEED)
    roll = presets.get("study004").params
    with pytest.raises((UnknownNameError, ValueError), match="sensor|states"):
        simulate(QC, BUMP, t, limits=Limits(), design=pd_cascade(car_model(roll),
                                                                   {"roll": (1e4, 1e3)}),
                 speed=SPEED)


def test_a_diverging_simulation_names_the_time_and_the_state():
    p = plant(QC)
    # negative damping across the strut: unstable
    ctrl = static_controller([[5000.0]], ["travel_vel"], ["force"], "bad")
    bad = finish("bad", p, ctrl, {}, check_stable=False)
    t = time_vector(20.0, 1e-3)
    with pytest.raises(SimulationDivergedError, match=r"t = [0-9.]+ s: state '\w+'"):
        simulate(QC, BUMP, t, limits=Limits(lift_off=True), design=bad, speed=SPEED)


# ------------------------------------------------------- GA objectives
def test_ga_objective_on_the_nonlinear_car_is_the_nonlinear_simulation_of_its_design():
    from suspctl.design import (
        NonlinearRoad,
        Objective,
        TimeRoad,
        evaluate_objectives,
        optimise_passive,
    )

    lim = Limits(lift_off=True, compression_stop=Stop(0.05, 10 * QC.spring_stiffness))
    road = NonlinearRoad(BUMP, duration=1.0, limits=lim, speed=SPEED)
    objs = [Objective("peak acc", "heave_acc", road, metric="peak"),
            Objective("peak tyre", "tyre_force_total", road, metric="peak")]
    ga = optimise_passive(car_model(QC), {"damping": (500.0, 3000.0), "spring_stiffness": (8000.0, 20000.0)},
                          objs, pop_size=8, generations=3, seed=1, progress=False)
    t = time_vector(1.0, 1e-3)
    for _x, f, params in zip(ga.X, ga.F, ga.params):
        res = simulate(params, BUMP, t, limits=lim, speed=SPEED)
        assert f[0] == pytest.approx(np.abs(res["heave_acc"]).max(), rel=1e-9)
        assert f[1] == pytest.approx(np.abs(res["tyre_force_total"]).max(), rel=1e-9)
    # with the limits off the nonlinear objective is the linear one
    off = NonlinearRoad(BUMP, duration=1.0, limits=Limits(), speed=SPEED)
    lin = TimeRoad(BUMP, duration=1.0, speed=SPEED)
    a = evaluate_objectives([QC], [Objective("a", "heave_acc", off, metric="peak")])
    b = evaluate_objectives([QC], [Objective("a", "heave_acc", lin, metric="peak")])
    assert a[0, 0] == pytest.approx(b[0, 0], rel=1e-9)


# ------------------------------------------------------------- reports
def test_every_report_has_its_beyond_the_linear_model_section(fast_reports):
    import json

    for folder in sorted(p for p in fast_reports.iterdir() if (p / "results.json").exists()):
        if folder.name == "preview":  # its nonlinear verdict is a column of every table
            continue                  # (<car>.<road>.<design>.nonlinear.linear_holds)
        html = (folder / "index.html").read_text(encoding="utf-8")
        assert "Beyond the linear model" in html, folder.name
        ids = {f["id"]: f["ours"] for f in json.loads((folder / "results.json").read_text())["figures"]}
        designs = {i[: -len(".nonlinear.linear_holds")] for i in ids if i.endswith(".nonlinear.linear_holds")}
        assert designs, folder.name
        for d in designs:
            for key in ("airborne_s", "stop_contacts", "saturated_fraction", "peak_heave_acc"):
                assert f"{d}.nonlinear.{key}" in ids, (folder.name, d, key)
            assert ids[f"{d}.nonlinear.linear_holds"] in (0, 1)
        assert any(d.startswith("passive") for d in designs), folder.name


def test_the_section_says_when_the_linear_figures_hold_and_when_not():
    from suspctl.report import Report
    from suspctl.report.nonlinear_section import add_nonlinear_section

    rep = Report("x", "x", "x")
    t = time_vector(1.5, 1e-3)
    out = add_nonlinear_section(rep, {"gentle": None}, QC, roads.HalfSineBump(0.01, 1.0), t,
                                limits=Limits(lift_off=True, compression_stop=Stop(0.05, 2e5)),
                                speed=SPEED)
    assert out["gentle"]["linear_holds"] == 1 and out["gentle"]["verdict"] == "the linear figures hold"
    out = add_nonlinear_section(Report("y", "y", "y"), {"harsh": None}, QC, BUMP, t,
                                limits=Limits(lift_off=True, compression_stop=Stop(0.05, 2e5)),
                                speed=SPEED)
    harsh = out["harsh"]
    assert harsh["linear_holds"] == 0 and harsh["airborne_s"] > 0 and harsh["stop_contacts"] >= 1
    assert "lift-off" in harsh["verdict"] and "stops" in harsh["verdict"]


def test_a_linear_peak_travel_past_the_stops_says_the_car_cannot_reach_it(fast_reports):
    """The preview study's stress roads drive the linear cars past the nonlinear car's
    stops: each such figure carries the note (and none within the stops does)."""
    import json

    from conftest import DESIGNS

    from suspctl.report.runner import load_study
    from suspctl.studies import find_studies, select_studies

    study = select_studies(find_studies(DESIGNS), ["preview"])[0]
    stop = load_study(study).STOP_CLEARANCE
    figs = json.loads((fast_reports / "preview" / "results.json").read_text())["figures"]
    travel = [f for f in figs if f["id"].endswith(".peak_travel")]
    past = [f for f in travel if f["ours"] > stop]
    assert past and len(past) < len(travel)  # both kinds are there to check
    for f in travel:
        assert ("past the 60 mm stops" in f["note"]) == (f["ours"] > stop), f
