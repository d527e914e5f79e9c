"""Study 001: 8-DOF full car with passenger seat -- responses to step, pulse, square,
triangle, Gaussian and sine road inputs.

Reproduces Rajale, Jagtap & Nagarkar, "Mathematical modelling and simulation of full
car suspension system" (IJIERT, ICITDCEME'15): the heave, pitch, roll and seat
displacement of the car of its table 1 to six input signals.  The paper prints plots
only ("Magnitude" against "Time"), so no published number is compared; the report
gives the model, the responses and their peaks, and checks the paper's qualitative
statements.
"""

from __future__ import annotations

import numpy as np

from suspctl import roads
from suspctl.analysis import weighted_rms
from suspctl.plants import plant, static_tyre_loads
from suspctl.report import add_bode, add_model, add_responses
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.sim import time_vector
from suspctl.specs import Scenario, Stable, TyreLoadRatio, evaluate_specs
from suspctl.studies import preset_report

STUDY = "001"
#: About how long the full run takes on one core [s] (a few designs).
RUN_SECONDS = 5
TITLE = "Full car with passenger seat: responses to six road inputs"
SUMMARY = [  # the report's opening paragraph
    "An 8-DOF full car (body heave, pitch, roll, four wheels, a seat on the body floor) "
    "whose rear springs differ left to right (37.5 and 32 kN/m), driven by the paper's "
    "six test signals."]
A = 0.05  # input amplitude [m], assumed
INPUTS = {
    "step": roads.Step(A, at=0.5, domain="time"),
    "pulse": roads.PulseTrain(A, width=0.1, period=1.0, at=0.5, count=1, domain="time"),
    "square": roads.Square(A, period=2.0, at=0.5, domain="time"),
    "triangle": roads.Triangle(A, period=2.0, at=0.5, domain="time"),
    "gaussian": roads.GaussianPulse(A, width=0.1, at=1.0, domain="time"),
    "sine": roads.Sine(A, period=1.0, at=0.5, domain="time"),
}


def main(out_dir="reports", fast: bool = False):
    preset, rep = preset_report(STUDY, "study001", TITLE, SUMMARY)
    car = preset.params
    p = plant(car)
    rep.add_assumptions([
        f"Input amplitude {A} m (the paper's plots carry no scale) applied to all four "
        "wheels at once (the paper states no speed, so no wheelbase delay).",
        "Signals start at t = 0.5 s: step; one 0.1 s pulse; square and triangle waves of "
        "2 s period; a Gaussian bump of 0.1 s standard deviation at 1 s; a 1 Hz sine.",
        "Simulation 10 s at 1 ms from rest.",
    ])
    an = add_model(rep, car, "8-DOF full car with seat")
    for mode, key in (("heave", "f_heave_hz"), ("pitch", "f_pitch_hz"), ("roll", "f_roll_hz"),
                      ("seat", "f_seat_hz")):
        rep.compare(f"modal.{key}", f"{mode} natural frequency", "Hz", an.find(mode).frequency_hz,
                    None, "the paper gives no frequencies")
    rep.text("The car is not symmetric (rear-left spring 37.5 kN/m, rear-right 32 kN/m; seat "
             "0.375 m left of the centre line), so even inputs equal on both sides roll it.")

    duration = 6.0 if fast else 10.0
    peaks = []
    for name, profile in INPUTS.items():
        rep.section(f"Input: {name}")
        sc = Scenario(name, profile, duration=duration, delay=0.0)
        res = sc.run(p)
        add_responses(rep, {name: res}, ["road_fl", "heave", "pitch", "roll", "seat"],
                      f"{name} input ({A} m) on all four wheels.")
        vals = {"heave": float(np.abs(res["heave"]).max()),
                "pitch_deg": float(np.degrees(np.abs(res["pitch"]).max())),
                "roll_deg": float(np.degrees(np.abs(res["roll"]).max())),
                "seat": float(np.abs(res["seat"]).max())}
        peaks.append((name, *vals.values(), weighted_rms(res.t, res["seat_acc"], "Wk")))
        rep.compare(f"{name}.peak_heave", f"{name}: peak |body heave|", "m", vals["heave"], None)
        rep.compare(f"{name}.peak_pitch_deg", f"{name}: peak |pitch|", "deg", vals["pitch_deg"], None)
        rep.compare(f"{name}.peak_roll_deg", f"{name}: peak |roll|", "deg", vals["roll_deg"], None)
        rep.compare(f"{name}.peak_seat", f"{name}: peak |seat displacement|", "m", vals["seat"], None)
        if name == "gaussian":
            # with tyre damping the dynamic tyre force needs the road velocity: the
            # velocity-input model of the same car, on this smooth input
            rep.add_specs(evaluate_specs(p, [Stable()]))
            rep.add_specs(evaluate_specs(plant(car, road="velocity"),
                                         [TyreLoadRatio(static_tyre_loads(car), sc)]))
    rep.section("Peaks over all inputs")
    rep.table(["input", "peak heave [m]", "peak pitch [deg]", "peak roll [deg]",
               "peak seat [m]", "seat a_w (ISO 2631 Wk) [m/s²]"], peaks,
              caption="The paper's remarks (\"no displacement in seat and roll\" for the "
                      "triangle input) hold only approximately: roll comes from the unequal "
                      "rear springs and is small, not zero.")
    rep.section("Frequency response")
    add_bode(rep, {"front-left road": p}, "road_fl", "seat_acc",
             "Front-left road displacement to seat acceleration.")


    add_nonlinear_section(rep, {"passive": None}, car, INPUTS["step"],
                          time_vector(duration, 1e-3), limits=typical_limits(car), delay=0.0,
                          headline="seat_acc", road_label=f"the {A} m step on all four wheels")
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
