"""The robustness study's random-road RMS with the rear wheels' delay exact, at every
speed the study uses, against an exact-delay route computed here.

The route integrates the output spectrum of the closed loop (``design.close`` on the
sample's own plant) over frequency with the rear road multiplied by
``exp(-j ω L / v)``: no rational approximation of the delay, no Lyapunov equation.  The
analysis (:func:`suspctl.robustness.randomroad.road_variances`, a lagged covariance
``expm(F τ) P``) must agree at 10, 15, 20, 25 and 30 m/s, on the study's half car and on
a half car that is no preset; the 4th-order Padé delay the study used before must not
(it was 6 % low at 10 m/s, 25 % under LQR), so the route can fail.
"""

from __future__ import annotations

import dataclasses
import importlib.util

import numpy as np
import pytest
from conftest import DESIGNS
from robust_routes import exact_delay_rms

from suspctl import presets
from suspctl.design import hinf_state_feedback, lqr_design, rules
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.robustness import Analysis, RoadFilter, evaluate, passive_design

_spec = importlib.util.spec_from_file_location("rob_study", DESIGNS / "robustness.py")
STUDY = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(STUDY)

#: ISO 8608 class C, Gd(n0) at n0 = 0.1 cycles/m [m³], and its band's cut-on [cycles/m]
#: the exact route's grid here: finer than the robustness routes' (a 0.6 % Padé gap)
FINE = (30001, 3001)
SPEEDS = np.linspace(*STUDY.SPEED_RANGE, 5)  # 10, 15, 20, 25, 30 m/s


def _cars():
    study = presets.get("study003").params
    # no preset: heavier, longer, stiffer front tyres, heavier rear wheels
    other = dataclasses.replace(
        study, sprung_mass=1900.0, pitch_inertia=3300.0, front_distance=1.25,
        rear_distance=1.95,
        front=dataclasses.replace(study.front, tyre_stiffness=230e3),
        rear=dataclasses.replace(study.rear, unsprung_mass=72.0, damping=1500.0))
    return {"study003": study, "custom": other}


def _designs(params):
    """Passive, LQR and H-infinity by the study's rules (the tuned PD is not needed)."""
    p = plant(params)
    lqr = lqr_design(p, rules.bryson_weights(car_model(params), STUDY.STROKE, comfort=1.0),
                     force_weight=1 / STUDY.FORCE**2)
    pv = plant(params, road="velocity")
    dist, perf, cons = STUDY.hinf_channel(params, pv)
    return {"passive": passive_design(p), "lqr": lqr,
            "hinf_nominal": hinf_state_feedback(pv, dist, perf, constraints=cons)}


@pytest.fixture(scope="module")
def cases():
    out = {}
    for label, params in _cars().items():
        car = STUDY.uncertain_car("half", params)
        out[label] = (params, car, _designs(params))
    return out


def _at_speed(car, v):
    row = car.nominal_row()
    row[car.names.index("speed")] = v
    return row[None]


@pytest.mark.parametrize("label", ["study003", "custom"])
def test_rms_with_the_exact_delay_at_every_speed_of_the_study(cases, label):
    params, car, designs = cases[label]
    loads = params.static_wheel_loads()
    outs = ["heave_acc", "pitch_acc", "travel_front", "travel_rear", "tyre_force_front",
            "tyre_force_rear"]
    worst = 0.0
    for fam, design in designs.items():
        form = "velocity" if fam.startswith("hinf") else "displacement"
        loop = design.close(plant(params, road=form))
        for v in SPEEDS:
            m = evaluate(design, car, _at_speed(car, v), Analysis(groups=("rms",)))
            ref = exact_delay_rms(loop, outs, v, params.wheelbase, points=FINE)
            pairs = {
                "rms_heave_acc": ref["heave_acc"], "rms_pitch_acc": ref["pitch_acc"],
                "rms_heave_acc_wk": ref["wk"],
                "rms_travel": max(ref["travel_front"], ref["travel_rear"]),
                "rms_tyre_load_ratio": max(ref["tyre_force_front"] / loads["front"],
                                           ref["tyre_force_rear"] / loads["rear"])}
            for metric, second in pairs.items():
                err = m[metric][0] / second - 1
                worst = max(worst, abs(err))
                assert abs(err) < 5e-4, (label, fam, v, metric, m[metric][0], second)
    print(f"{label}: largest difference from the exact-delay route {worst:.2e}")


def test_the_route_sees_a_padé_delay(cases):
    """The 4th-order Padé delay (the study's old road) is caught at 10 m/s."""
    params, car, designs = cases["study003"]
    loop = designs["lqr"].close(plant(params))
    ref = exact_delay_rms(loop, ["heave_acc"], SPEEDS[0], params.wheelbase, points=FINE)["heave_acc"]
    pade = evaluate(designs["lqr"], car, _at_speed(car, SPEEDS[0]),
                    Analysis(groups=("rms",), road_filter=RoadFilter(pade_order=4)))
    assert abs(pade["rms_heave_acc"][0] / ref - 1) > 0.05


def test_road_filter_orders_are_checked():
    assert RoadFilter().pade_order is None
    with pytest.raises(ValueError, match="positive order"):
        RoadFilter(pade_order=0)
