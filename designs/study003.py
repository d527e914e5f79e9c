"""Study 003: pitch-plane half car, passive against the cascade SAS with input
decoupling -- 0.05 m step and 1 Hz sine at 40 and 100 km/h with wheelbase delay.

Reproduces the UTeM B.Eng. report "Active Suspension System using Stability
Augmentation System for Passenger Vehicle" (2017): passive responses (section 4.2)
and the three SAS variants (attitude, ride, attitude + ride) with the gain tables
4.1, 4.3, 4.5 and 4.7, through the input decoupling transformation of eq. (3.27).

Readings: the step is 0.05 m at t = 1 s under the front wheel and a wheelbase later
under the rear (appendix B).  The sine ("height 0.05 m, frequency 1 Hz") is
0.05 sin(2π t) faded in by a raised-cosine window over its first second, so the road
starts without a velocity jump (a plain sine from t = 0 hits every damper with a
0.31 m/s velocity step; its first "peak" is that start-up transient, 0.07 s in, the
same at both speeds and before the rear wheel even reaches the sine); the rear sees
it a wheelbase later.  A sine figure is read once both axles ride the full-amplitude
sine: the first peak after ``ramp + wheelbase/speed``, next to the exact steady-state
amplitude from the frequency response.  The tables' "peak" accelerations equal the
first peaks of the report's passive figures, so first peaks are compared;
displacements are the first maximum of the body heave.  No reading of the sine test
reproduces the report's four passive numbers (the script scans 144 literal readings,
36 roads times 4 ways to read the peaks, and says which comes closest).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks

from suspctl import roads
from suspctl.analysis import first_peak, steady_sine_amplitude
from suspctl.design import GAINS_003, sas_design
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.report import add_bode, add_model, add_responses
from suspctl.report.implementation_section import add_implementation_section
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.sim import simulate, time_vector
from suspctl.specs import PeakLimit, Scenario, Stable, evaluate_specs
from suspctl.studies import preset_report

STUDY = "003"
#: About how long the full run takes on one core [s] (sine sweeps of a half car).
RUN_SECONDS = 15
TITLE = "Pitch-plane half car: passive against SAS with input decoupling"
SUMMARY = [  # the report's opening paragraph
    "A 4-DOF half car (1500 kg, 2160 kg·m², 3.1 m wheelbase) with one actuator per axle. "
    "The outer (attitude) loop puts springs and skyhook dampers on heave and pitch, the "
    "inner (ride) loop springs and dampers on each suspension travel, and eq. (3.27) "
    "turns the modal force and torque into front and rear forces."]
SINE_RAMP = 1.0  # s, raised-cosine fade-in of the sine (no velocity jump at the start)
TESTS = {
    "step40": ("0.05 m step at 40 km/h", roads.Step(0.05, at=1.0, domain="time"), 40.0),
    "step100": ("0.05 m step at 100 km/h", roads.Step(0.05, at=1.0, domain="time"), 100.0),
    "sine40": ("0.05 m, 1 Hz sine at 40 km/h",
               roads.Sine(0.05, 1.0, domain="time", ramp_in=SINE_RAMP), 40.0),
    "sine100": ("0.05 m, 1 Hz sine at 100 km/h",
                roads.Sine(0.05, 1.0, domain="time", ramp_in=SINE_RAMP), 100.0),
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


def after(t, y, t_on):
    """The part of a signal from ``t_on`` on (both axles on the full sine)."""
    keep = t >= t_on
    return t[keep], y[keep]


def literal_sine_readings(p, t, delays):
    """The passive car under literal readings of "0.05 m, 1 Hz sine": road shape,
    rad/s for Hz, rear delayed / in phase / flat, first peak or maximum.  Returns
    ``[(worst relative error against the four passive numbers, reading, values)]``
    sorted, best first."""
    a = 0.05
    shapes = {"0.05 sin(ωt)": lambda s, w: a * np.sin(w * s),
              "0.05 cos(ωt)": lambda s, w: a * np.cos(w * s),
              "0.05 (1 - cos ωt)": lambda s, w: a * (1 - np.cos(w * s)),
              "0.025 (1 - cos ωt)": lambda s, w: 0.5 * a * (1 - np.cos(w * s)),
              "0.05 + 0.05 sin(ωt)": lambda s, w: a + a * np.sin(w * s),
              "0.05 sin(ωt), 1-cycle ramp": lambda s, w: a * np.sin(w * s) * np.where(
                  s < 2 * np.pi / w, 0.5 * (1 - np.cos(w * s / 2)), 1.0)}
    paper = [PAPER["sine40"]["passive"][0], PAPER["sine40"]["passive"][1],
             PAPER["sine100"]["passive"][0], PAPER["sine100"]["passive"][1]]
    rows = []
    for wname, w in (("1 Hz", 2 * np.pi), ("1 rad/s", 1.0)):
        for sname, shape in shapes.items():
            def road(s, shape=shape, w=w):
                return np.where(s >= 0, shape(np.maximum(s, 0.0), w), 0.0)
            for rear in ("delayed", "in phase", "flat"):
                runs = {}
                for test, d in delays.items():
                    u = {"road_front": road(t),
                         "road_rear": {"delayed": road(t - d), "in phase": road(t),
                                       "flat": 0 * t}[rear]}
                    runs[test] = simulate(p, u, t)
                for acc_rule in ("first peak", "maximum"):
                    for disp_rule in ("first maximum", "maximum"):
                        vals = []
                        for test in ("sine40", "sine100"):
                            r = runs[test]
                            acc = (abs(first_peak(t, r["heave_acc"])[0])
                                   if acc_rule == "first peak"
                                   else float(np.abs(r["heave_acc"]).max()))
                            disp = (first_max(t, r["heave"])[0] if disp_rule == "first maximum"
                                    else float(r["heave"].max()))
                            vals += [acc, disp]
                        worst = max(abs(v - q) / q for v, q in zip(vals, paper))
                        rows.append((worst, f"{sname} at {wname}, rear {rear}, acceleration "
                                            f"{acc_rule}, displacement {disp_rule}", vals))
    rows.sort(key=lambda r: r[0])
    return rows


def unreachable_note(car, profile, t, steady, speed, design) -> str:
    """The note of a steady sine figure whose travel the car does not have: the
    steady travel it needs against the typical stops, and its nonlinear counterpart
    (the same run on the car with its stops and tyre lift-off); "" when it fits."""
    from suspctl import nonlinear

    lim = typical_limits(car)
    clearance = min(lim.compression_stop.clearance, lim.rebound_stop.clearance)
    need = max(steady["travel_front"], steady["travel_rear"])
    if need <= clearance:
        return ""
    res = nonlinear.simulate(car, profile, t, limits=lim, design=design, speed=speed,
                             wheelbase=car.wheelbase)
    last = res.t >= res.t[-1] - profile.period
    acc = float(np.abs(res["heave_acc"][last]).max())
    return (f"a linear figure the car cannot reach: it needs ±{need:.3g} m of steady travel, "
            f"{need / clearance:.1f} times the {1e3 * clearance:.0f} mm stop clearance of the "
            f"nonlinear check; on the nonlinear car (stops, lift-off) the same sine gives a "
            f"peak |body acceleration| of {acc:.3g} m/s² over its last period "
            f"(t = {res.t[-1] - profile.period:.1f}-{res.t[-1]:.1f} s)")


def main(out_dir="reports", fast: bool = False):
    preset, rep = preset_report(STUDY, "study003", TITLE, SUMMARY)
    car = preset.params
    p = plant(car)
    rep.add_assumptions([
        "Step: 0.05 m at t = 1 s under the front wheel, a wheelbase (3.1 m) later under the rear.",
        f"Sine: 0.05 sin(2π·1 Hz·t) from t = 0 under the front wheel, faded in by "
        f"(1 - cos(π t/{SINE_RAMP:g} s))/2 over the first {SINE_RAMP:g} s (height, velocity "
        "and acceleration of the road continuous at the start), delayed for the rear. The "
        "report does not say how its sine starts; a plain sine from rest starts with a "
        "0.31 m/s road-velocity jump through the dampers, whose transient would be the "
        "'first peak' (0.6246 m/s² at 0.071 s at both speeds: a figure that cannot depend "
        "on speed).",
        "Sine figures: 'first peak' is the first local maximum of |body acceleration| (and "
        "the first maximum of heave) after both axles ride the full-amplitude sine, "
        f"t >= {SINE_RAMP:g} s + wheelbase/speed; the steady-state amplitude beside it is "
        "exact, |G_front(jω) + G_rear(jω) e^(-jωτ)| · 0.05 m from the frequency response.",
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

    designs_step40 = {v: sas_design(car_model(car), GAINS_003["step40"][v], v)
                      for v in ("ride", "attitude", "both")}
    an = add_model(rep, car, "passive half car",
                   closed_loops={"SAS both (table 4.1)": designs_step40["both"].closed_loop})
    rep.compare("modal.f_heave_hz", "heave natural frequency", "Hz", an.find("heave").frequency_hz)
    rep.compare("modal.f_pitch_hz", "pitch natural frequency", "Hz", an.find("pitch").frequency_hz)

    steady_passive: dict = {}
    for test, (label, profile, kmh) in TESTS.items():
        rep.section(f"Test: {label}")
        sc = Scenario(label, profile, duration=t_end, speed=roads.kmh(kmh), wheelbase=car.wheelbase)
        runs = {"passive": sc.run(p)}
        designs = {}
        for variant in ("ride", "attitude", "both"):
            designs[variant] = sas_design(car_model(car), GAINS_003[test][variant], variant)
            runs[f"SAS {variant}"] = sc.run(designs[variant].closed_loop)
        t = runs["passive"].t
        sine = test.startswith("sine")
        delay = roads.rear_delay(car.wheelbase, roads.kmh(kmh))
        t_on = profile.steady_start + delay if sine else t[0]
        rows = []
        for key, res in runs.items():
            name = "passive" if key == "passive" else "sas_" + key.split()[1]
            acc = abs(first_peak(*after(t, res["heave_acc"], t_on))[0])
            disp = first_max(*after(t, res["heave"], t_on))[0]
            pa, pd = PAPER[test][name]
            loop = p if key == "passive" else designs[key.split()[1]].closed_loop
            steady = ({o: steady_sine_amplitude(loop, o, 1.0 / profile.period, profile.amplitude_m,
                                                {"road_rear": delay})
                       for o in ("heave_acc", "heave", "travel_front", "travel_rear")}
                      if sine else {})
            reach = unreachable_note(car, profile, t, steady, speed=roads.kmh(kmh),
                                     design=None if key == "passive"
                                     else designs[key.split()[1]]) if sine else ""
            rows.append((key, acc, pa, disp, pd, steady.get("heave_acc", float("nan")),
                         steady.get("heave", float("nan")), float(np.abs(res["pitch"]).max()),
                         float(np.abs(res["heave"]).max())))
            acc_id = "first_peak_heave_acc" if name == "passive" else "peak_heave_acc"
            acc_label = ("first peak of body acceleration" if name == "passive" else
                         "peak (first peak, as the tables) of body acceleration")
            if sine:
                acc_label += f" once both axles ride the sine (t >= {t_on:.3f} s)"
            rep.compare(f"{name}.{test}.{acc_id}", f"{key}, {label}: {acc_label}", "m/s²", acc,
                        pa, "our first acceleration peak differs by {pct}"
                        + ("; the report does not say how its sine starts, and no literal "
                           "reading reproduces its four passive numbers (see the sine section)"
                           if sine else "; the report's Simulink model is not available"))
            rep.compare(f"{name}.{test}.peak_heave", f"{key}, {label}: first maximum of body "
                        "heave" + (f" for t >= {t_on:.3f} s" if sine else ""), "m", disp, pd,
                        "our first heave maximum differs by {pct}"
                        + ("; with a 1 Hz sine at the body's 1.0 Hz heave mode the response "
                           "builds up, so the first maximum depends on how the sine starts"
                           if sine else ""))
            if sine:
                steady_passive.setdefault(test, {})[name] = steady
                rep.compare(f"{name}.{test}.steady_heave_acc_amplitude",
                            f"{key}, {label}: steady-state body acceleration amplitude "
                            "(frequency response, both axles)", "m/s²", steady["heave_acc"],
                            None, reach)
                rep.compare(f"{name}.{test}.steady_heave_amplitude",
                            f"{key}, {label}: steady-state heave amplitude (frequency "
                            "response, both axles)", "m", steady["heave"], None, reach)
        rep.table(["design", "first peak acc [m/s²]", "(paper)", "first max heave [m]",
                   "(paper)", "steady acc amplitude [m/s²]", "steady heave amplitude [m]",
                   "max |pitch| [rad]", "max |heave| [m]"], rows,
                  caption=("Ours against tables 4.2/4.4/4.6/4.8: first peaks after both "
                           f"axles ride the full sine (t >= {t_on:.3f} s here), and the exact "
                           "steady-state amplitudes, which depend on speed through the "
                           "wheelbase delay (see the notes of the figures for the travel "
                           "they need). Max |heave| over the whole run shows what a "
                           "first-peak comparison hides (the 1 Hz input is at the heave "
                           "resonance).") if sine else
                          ("Ours against tables 4.2/4.4/4.6/4.8: first peak of body "
                           "acceleration and first maximum of heave after the step (no "
                           "steady sine amplitudes for a step)."))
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
    rep.section("Sine test: literal readings of the report")
    t_lit = time_vector(t_end, 1e-3)
    delays = {k: roads.rear_delay(car.wheelbase, roads.kmh(TESTS[k][2]))
              for k in ("sine40", "sine100")}
    readings = literal_sine_readings(p, t_lit, delays)
    best = readings[0]
    rep.text(
        "An independent audit tried 90 literal readings of the report's sine test (start, "
        "phase, units of the frequency, rear delay, which peak) and none matches all four "
        "passive numbers (0.7437 m/s², 0.07393 m at 40 km/h; 0.8478 m/s², 0.07562 m at "
        f"100 km/h) within 13 %. Our own scan of {len(readings)} readings agrees: the "
        f"closest is '{best[1]}', whose worst error is {100 * best[0]:.1f} % "
        f"(ours {', '.join(f'{v:.4g}' for v in best[2])}). A reading whose two speeds "
        "give identical numbers (rear in phase or flat) cannot be the report's, whose "
        "numbers differ by speed. We therefore publish the ramped sine above and do not "
        "fit a reading to the printed numbers.")
    heave_mode = an.find("heave")
    s40, s100 = steady_passive["sine40"]["passive"], steady_passive["sine100"]["passive"]
    rep.text(
        f"Why no reading fits: 1 Hz sits on the body's heave mode ({heave_mode.frequency_hz:.2f} "
        f"Hz, ζ = {heave_mode.damping_ratio:.2f}). Once established, the passive car's "
        f"steady amplitudes are {s40['heave_acc']:.3g} m/s² and {s40['heave']:.3g} m at "
        f"40 km/h, {s100['heave_acc']:.3g} m/s² and {s100['heave']:.3g} m at 100 km/h "
        f"({s40['heave_acc'] / PAPER['sine40']['passive'][0]:.0f} and "
        f"{s100['heave_acc'] / PAPER['sine100']['passive'][0]:.0f} times the report's "
        "accelerations). The report's figures can only be readings of the first fraction "
        "of a second of a build-up, and such a reading depends on how the sine starts -- "
        "which the report does not say. The steady amplitudes are the figures of the sine "
        "test that depend on the car and the speed only.")
    rep.table(["reading", "worst error [%]", "acc 40", "heave 40", "acc 100", "heave 100"],
              [(r[1], 100 * r[0], *r[2]) for r in readings[:6]],
              caption="The six literal readings closest to the report's passive sine "
                      "figures (worst relative error over the four numbers).")
    rep.compare("sine.literal_readings", "literal readings of the sine test scanned", "-",
                float(len(readings)))
    rep.compare("sine.closest_reading_worst_error_pct", "worst error of the closest literal "
                "reading over the four passive sine numbers", "%", 100 * best[0])
    rep.section("Frequency response")
    add_bode(rep, {"passive": p, "SAS both (table 4.1)": designs_step40["both"].closed_loop},
             "road_front", "heave_acc",
             "Front road displacement to body acceleration: the skyhook heave term flattens "
             "the 1 Hz heave resonance.")


    label, profile, kmh = TESTS["step40"]
    add_nonlinear_section(rep, {"passive": None, **{f"sas_{v}": d for v, d in designs_step40.items()}},
                          car, profile, time_vector(t_end, 1e-3), limits=typical_limits(car),
                          speed=roads.kmh(kmh), wheelbase=car.wheelbase, road_label=label)
    add_implementation_section(rep, {f"sas_{v}": d for v, d in designs_step40.items()},
                               profile, t_end, record=False, per_decade=3 if fast else 12,
                               speed=roads.kmh(kmh), wheelbase=car.wheelbase,
                               heading=f"From design to the car: the SAS designs on {label}, "
                                       "measured, sampled and their margins")
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
