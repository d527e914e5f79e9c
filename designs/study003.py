"""Study 003: pitch-plane half car, passive against the cascade SAS with input
decoupling -- 0.05 m step and 1 Hz sine at 40 and 100 km/h with wheelbase delay.

Reproduces the UTeM B.Eng. report "Active Suspension System using Stability
Augmentation System for Passenger Vehicle" (2017): passive responses (section 4.2)
and the three SAS variants (attitude, ride, attitude + ride) with the gain tables
4.1, 4.3, 4.5 and 4.7, through the input decoupling transformation of eq. (3.27).

Readings: the step is 0.05 m at t = 1 s under the front wheel and a wheelbase later
under the rear (appendix B); the sine is 0.05 sin(2π t) from t = 0 at the front (the
report says "height 0.05 m, frequency 1 Hz"), the rear delayed likewise.  The tables'
"peak" accelerations equal the first peaks of the report's passive figures, so first
peaks are compared; displacements are the first maximum of the body heave.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks

from suspctl import presets, roads
from suspctl.analysis import first_peak
from suspctl.design import GAINS_003, sas_design
from suspctl.plants import plant
from suspctl.report import Report, add_bode, add_model, add_parameters, add_responses
from suspctl.specs import PeakLimit, Scenario, Stable, evaluate_specs

STUDY = "003"
TESTS = {
    "step40": ("0.05 m step at 40 km/h", roads.Step(0.05, at=1.0, domain="time"), 40.0),
    "step100": ("0.05 m step at 100 km/h", roads.Step(0.05, at=1.0, domain="time"), 100.0),
    "sine40": ("0.05 m, 1 Hz sine at 40 km/h", roads.Sine(0.05, 1.0, domain="time"), 40.0),
    "sine100": ("0.05 m, 1 Hz sine at 100 km/h", roads.Sine(0.05, 1.0, domain="time"), 100.0),
}
# tables 4.2, 4.4, 4.6, 4.8: (acceleration first peak [m/s²], displacement peak [m])
PAPER = {
    "step40": {"passive": (2.274, 0.08844), "sas_ride": (2.24, 0.08698),
               "sas_attitude": (2.09, 0.05052), "sas_both": (2.055, 0.05006)},
    "step100": {"passive": (2.272, 0.09003), "sas_ride": (2.179, 0.08742),
                "sas_attitude": (2.098, 0.05064), "sas_both": (2.099, 0.05039)},
    "sine40": {"passive": (0.7437, 0.07393), "sas_ride": (0.584, 0.06373),
               "sas_attitude": (0.2495, 0.02478), "sas_both": (0.2489, 0.02477)},
    "sine100": {"passive": (0.8478, 0.07562), "sas_ride": (0.7774, 0.06718),
                "sas_attitude": (0.2681, 0.02523), "sas_both": (0.2648, 0.02522)},
}


def first_max(t, y):
    """First local maximum of y (the report's 'first peak' of displacement)."""
    k = find_peaks(y)[0]
    i = int(k[0]) if k.size else int(np.argmax(y))
    return float(y[i]), float(t[i])


def main(out_dir="reports", fast: bool = False):
    preset = presets.get("study003")
    car = preset.params
    p = plant(car)
    rep = Report(STUDY, "Pitch-plane half car: passive against SAS with input decoupling",
                 preset.source, summary=[
                     "A 4-DOF half car (1500 kg, 2160 kg·m², 3.1 m wheelbase) with one actuator "
                     "per axle. The outer (attitude) loop puts springs and skyhook dampers on "
                     "heave and pitch, the inner (ride) loop springs and dampers on each "
                     "suspension travel, and eq. (3.27) turns the modal force and torque into "
                     "front and rear forces."])
    add_parameters(rep, preset)
    rep.add_assumptions([
        "Step: 0.05 m at t = 1 s under the front wheel, a wheelbase (3.1 m) later under the rear.",
        "Sine: 0.05 sin(2π·1 Hz·t) from t = 0 under the front wheel, delayed for the rear.",
        "Simulations from rest over 10 s at 1 ms; SAS gains exactly as in tables 4.1-4.7.",
        "Compared 'peak' accelerations are first peaks (the tables' passive rows equal the "
        "first peaks quoted in section 4.2); displacements are first maxima.",
    ])
    t_end = 6.0 if fast else 10.0

    rep.section("Input decoupling transformation (eq. 3.27)")
    from suspctl.design import idt_pitch

    idt = idt_pitch(car.front_distance, car.rear_distance)
    rep.table(["", "heave force f_z", "pitch torque f_θ"],
              [(f"F_{c}", *row) for c, row in zip(idt.corners, idt.T)],
              caption="Corner forces per unit modal force [N/N] and torque [N/(N·m)]: "
                      "T = 1/(a+b) [[b, -1], [a, 1]] with a = 1.4 m, b = 1.7 m; G T = I "
                      "(tested).")

    designs_step40 = {v: sas_design(car, p, GAINS_003["step40"][v], v)
                      for v in ("ride", "attitude", "both")}
    an = add_model(rep, car, "passive half car",
                   closed_loops={"SAS both (table 4.1)": designs_step40["both"].closed_loop})
    rep.compare("modal.f_heave_hz", "heave natural frequency", "Hz", an.find("heave").frequency_hz)
    rep.compare("modal.f_pitch_hz", "pitch natural frequency", "Hz", an.find("pitch").frequency_hz)

    for test, (label, profile, kmh) in TESTS.items():
        rep.section(f"Test: {label}")
        sc = Scenario(label, profile, duration=t_end, speed=roads.kmh(kmh), wheelbase=car.wheelbase)
        runs = {"passive": sc.run(p)}
        designs = {}
        for variant in ("ride", "attitude", "both"):
            designs[variant] = sas_design(car, p, GAINS_003[test][variant], variant)
            runs[f"SAS {variant}"] = sc.run(designs[variant].closed_loop)
        t = runs["passive"].t
        rows = []
        for key, res in runs.items():
            name = "passive" if key == "passive" else "sas_" + key.split()[1]
            acc = abs(first_peak(t, res["heave_acc"])[0])
            disp = first_max(t, res["heave"])[0]
            pa, pd = PAPER[test][name]
            rows.append((key, acc, pa, disp, pd, float(np.abs(res["pitch"]).max()),
                         float(np.abs(res["heave"]).max())))
            acc_id = "first_peak_heave_acc" if name == "passive" else "peak_heave_acc"
            acc_label = ("first peak of body acceleration" if name == "passive" else
                         "peak (first peak, as the tables) of body acceleration")
            rep.compare(f"{name}.{test}.{acc_id}", f"{key}, {label}: {acc_label}", "m/s²", acc,
                        pa, "our first acceleration peak differs by {pct}"
                        + ("; the report's sine input is not fully specified (start, phase)"
                           if test.startswith("sine") else
                           "; the report's Simulink model is not available"))
            rep.compare(f"{name}.{test}.peak_heave", f"{key}, {label}: first maximum of body "
                        "heave", "m", disp, pd, "our first heave maximum differs by {pct}"
                        + ("; with a 1 Hz sine at the body's 1.0 Hz heave mode the response "
                           "builds up, so the first maximum depends on how the sine starts"
                           if test.startswith("sine") else ""))
        rep.table(["design", "first peak acc [m/s²]", "(paper)", "first max heave [m]",
                   "(paper)", "max |pitch| [rad]", "max |heave| [m]"], rows,
                  caption="Ours against tables 4.2/4.4/4.6/4.8. Max |heave| over the whole "
                          "run shows what a first-peak comparison hides for the sine (the "
                          "1 Hz input is at the heave resonance).")
        add_responses(rep, runs, ["road_front", "heave", "heave_acc", "pitch"],
                      f"Passive and the three SAS variants (gains of the table for {label}).")
        if test == "step40":
            passive = runs["passive"]
            step = sc
            rep.add_specs(evaluate_specs(designs["both"].closed_loop, [
                Stable(),
                PeakLimit("heave", float(np.abs(passive["heave"]).max()), step),
                PeakLimit("pitch", float(np.abs(passive["pitch"]).max()), step),
            ]))
            rep.text("Specs (below): the SAS (attitude + ride, table 4.1) must be stable and "
                     "lower the peak heave and pitch of the passive car on this test; the "
                     "limits are the passive car's own peaks.")
    rep.section("Frequency response")
    add_bode(rep, {"passive": p, "SAS both (table 4.1)": designs_step40["both"].closed_loop},
             "road_front", "heave_acc",
             "Front road displacement to body acceleration: the skyhook heave term flattens "
             "the 1 Hz heave resonance.")

    from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
    from suspctl.sim import time_vector

    label, profile, kmh = TESTS["step40"]
    add_nonlinear_section(rep, {"passive": None, **{f"sas_{v}": d for v, d in designs_step40.items()}},
                          car, profile, time_vector(t_end, 1e-3), limits=typical_limits(car),
                          speed=roads.kmh(kmh), wheelbase=car.wheelbase, road_label=label)
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
