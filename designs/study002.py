"""Study 002: 2-DOF quarter car -- modal analysis, half-sine bump, GA Pareto front.

Reproduces Komal's M.Tech. thesis (Delhi Technological University): the modal
analysis of section 3.3, the bump response of the initial design (section 5.3), the
optimised cases I-III (section 5.4), and the multi-objective GA of ride comfort (RMS
body acceleration) against the thesis' relative displacement over m2, k1, c1 with
m1 = 10 m2 and k2 = 12 k1 (appendix code).

Readings of the thesis (each tried, the one kept named in the report):

* bump: the appendix code says ``l = 0.3`` (bump width) but evaluates
  ``A sin(π v t / 1)`` for ``t <= 1/v``; the 1 m bump reproduces the initial-design
  figures, the 0.3 m bump does not (table in the report);
* RMS window: the thesis simulates 5 s, but its printed RMS values match ours over
  0-2 s for the initial design and all three cases; both are reported;
* relative displacement: the code's ``z1 - z3`` (body minus road, "ride height"),
  section 3.4.1's wheel minus road, and eq. (3.33)'s wheel minus body give three
  fronts; the code's reading is the main one.
"""

from __future__ import annotations

import numpy as np

from suspctl import presets, roads
from suspctl.analysis import first_peak, rms, settling_time
from suspctl.design import evaluate_objectives, study002_ga
from suspctl.plants import plant, static_tyre_loads
from suspctl.plotting import plot_pareto
from suspctl.report import add_bode, add_model, add_responses
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.sim import simulate, time_vector
from suspctl.specs import PeakTravel, Scenario, Stable, TyreLoadRatio, evaluate_specs
from suspctl.studies import preset_report

STUDY = "002"
#: About how long the full run takes on one core [s] (the full GA).
RUN_SECONDS = 18
TITLE = "Quarter car: modal analysis, bump response and GA Pareto front"
SUMMARY = [  # the report's opening paragraph
    "A 2-DOF quarter car (sprung m1 = 210 kg, unsprung m2 = 21 kg) over a 0.1 m "
    "half-sine bump at 10 km/h; its passive parameters m2, k1, c1 optimised by NSGA-II "
    "for ride comfort against the thesis' relative displacement, with m1 = 10 m2 and "
    "k2 = 12 k1."]
SEED = 2017
SPEED = presets.THESIS_BUMP_002["speed"]  # 10 km/h, appendix code
HEIGHT = presets.THESIS_BUMP_002["height"]  # m
VARIABLES, _ = presets.ga_space(STUDY)  # m2, k1, c1 (m1 and k2 tied to them)
READINGS = {
    "body minus road (code: z1 - z3)": {"travel": 1.0, "tyre_defl": 1.0},
    "wheel minus road (section 3.4.1)": {"tyre_defl": 1.0},
    "wheel minus body (eq. 3.33)": {"travel": -1.0},
}
# thesis section 5.3 (initial design) and 5.4 (cases); None where not printed
THESIS = {
    "study002": dict(first_peak=6.894, first_peak_t=0.041, rms=2.569, vel=0.6148, heave=0.1189,
                     travel=0.0889, wheel_acc=40.96, wheel=0.1065, settling=4.313),
    "study002_case1": dict(first_peak=5.496, rms=2.05, vel=0.5382, heave=0.115, travel=0.09428,
                           wheel_acc=35.57),
    "study002_case2": dict(first_peak=5.496, rms=2.056, vel=5.382, heave=0.115,
                           travel=0.09428, wheel_acc=36.42),
    "study002_case3": dict(first_peak=5.221, rms=1.873, vel=0.5107, heave=0.1066,
                           travel=0.09047, wheel_acc=32.12),
}


def bump_metrics(params, length: float, t) -> dict:
    """The thesis' time-domain figures of one design on one bump reading."""
    res = simulate(plant(params), roads.HalfSineBump(HEIGHT, length), t, speed=SPEED)
    fp, fpt = first_peak(t, res["heave_acc"])
    k = int(np.argmax(res["heave_vel"]))
    return {"res": res, "first_peak": abs(fp), "first_peak_t": fpt,
            "peak": float(np.abs(res["heave_acc"]).max()),
            "peak_t": float(t[np.argmax(np.abs(res["heave_acc"]))]),
            "rms": rms(t, res["heave_acc"], (0.0, 2.0)), "rms5": rms(t, res["heave_acc"]),
            "vel": float(res["heave_vel"][k]), "vel_t": float(t[k]),
            "heave": float(res["heave"].max()), "travel": float(np.abs(res["travel"]).max()),
            "wheel_acc": float(np.abs(res["wheel_acc"]).max()),
            "wheel": float(res["wheel"].max()),
            "settling": settling_time(t, res["heave_acc"], band=0.01)}


def main(out_dir="reports", fast: bool = False):
    initial, rep = preset_report(STUDY, "study002", TITLE, SUMMARY, seed=SEED)
    car = initial.params
    rep.add_assumptions([
        f"GA bounds (the thesis gives none): m2 in {VARIABLES['unsprung_mass']} kg, "
        f"k1 in {VARIABLES['spring_stiffness']} N/m, c1 in {VARIABLES['damping']} N·s/m; "
        "its cases I-III sit at m2 ≈ 35 kg, suggesting that upper bound.",
        "Bump: 0.1 m half-sine, 1 m long, at 50/18 m/s (10 km/h), from rest.",
        "RMS of body acceleration over 0-2 s (the window that reproduces the thesis' RMS "
        "values); the 0-5 s value is also given.",
    ])

    # ---------------------------------------------------------------- model
    an = add_model(rep, car, "initial design")
    body, wheel = an.find("heave"), an.find("wheel hop")
    k1m2 = np.sqrt(car.spring_stiffness / car.unsprung_mass)
    rep.text("Eq. (3.11) of the thesis, ω = 0.303 √(k1/m2) and 3.60 √(k1/m2), evaluated at the "
             "initial design, is compared below with the undamped frequencies of our model. "
             "Eq. (3.17)'s proportional-damping ratios ζ = (c1/k1) ω/2 give "
             f"{car.damping / car.spring_stiffness * 0.303 * k1m2 / 2:.3f} and "
             f"{car.damping / car.spring_stiffness * 3.60 * k1m2 / 2:.2f} -- the second is "
             "over-critical and not physical: the damper acts across the suspension only, so "
             "damping is not proportional to K; our ζ come from the state matrix.")
    und = an.undamped_partner(body), an.undamped_partner(wheel)
    rep.compare("modal.f_body_hz", "body (heave) natural frequency, undamped", "Hz",
                und[0].frequency_hz, 0.303 * k1m2 / (2 * np.pi))
    rep.compare("modal.f_wheel_hz", "wheel-hop natural frequency, undamped", "Hz",
                und[1].frequency_hz, 3.60 * k1m2 / (2 * np.pi))
    rep.compare("modal.zeta_body", "body-mode damping ratio", "-", body.damping_ratio, None,
                "eq. 3.17 assumes proportional damping (C = βK), which this damper is not")
    rep.compare("modal.zeta_wheel", "wheel-hop damping ratio", "-", wheel.damping_ratio, None,
                "eq. 3.17 assumes proportional damping (C = βK), which this damper is not")

    # ------------------------------------------------------- bump readings
    t = time_vector(5.0, 1e-4 if not fast else 5e-4)
    rep.section("Test: the thesis' bump, two readings of its code")
    rows = []
    readings = {}
    for length in (0.3, 1.0):
        m = bump_metrics(car, length, t)
        readings[length] = m
        rows.append((f"{length:g} m", m["first_peak"], m["first_peak_t"], m["vel"], m["heave"],
                     m["travel"], m["wheel_acc"], m["wheel"]))
    th = THESIS["study002"]
    rows.append(("thesis (5.3)", th["first_peak"], th["first_peak_t"], th["vel"], th["heave"],
                 th["travel"], th["wheel_acc"], th["wheel"]))
    rep.table(["bump length", "first peak acc [m/s²]", "at [s]", "max body vel [m/s]",
               "max body disp [m]", "max travel [m]", "max wheel acc [m/s²]",
               "max wheel disp [m]"], rows,
              caption="The 1 m bump (the code's sin(π v t / 1), t ≤ 1/v) reproduces the "
                      "thesis' initial design; the 0.3 m bump (its l = 0.3) triples the "
                      "acceleration. The 1 m reading is used throughout.")
    m = readings[1.0]
    add_responses(rep, {"initial design": m["res"]}, ["road", "heave", "heave_acc", "travel",
                                                      "wheel_acc"],
                  "Initial design on the 1 m, 0.1 m half-sine bump at 10 km/h.")
    rep.compare("bump.first_peak_heave_acc", "first peak of body acceleration", "m/s²",
                m["first_peak"], th["first_peak"],
                "our exact linear model peaks {pct} from the thesis at about the same "
                f"instant ({m['first_peak_t']:.3f} s against {th['first_peak_t']} s); the "
                "thesis' Simulink solver settings are unknown")
    rep.compare("bump.peak_heave_acc", "peak body acceleration", "m/s²", m["peak"],
                th["first_peak"], "the thesis calls its first peak the largest value; in our "
                f"model a later peak, at {m['peak_t']:.3f} s as the wheel comes off the "
                "bump, is larger: {pct}")
    rep.compare("bump.rms_heave_acc", "RMS body acceleration, 0-2 s", "m/s²", m["rms"], th["rms"])
    rep.compare("bump.rms_heave_acc_5s", "RMS body acceleration, 0-5 s", "m/s²", m["rms5"],
                th["rms"], "over the thesis' stated 5 s window the RMS differs by {pct}; its "
                "printed values match our 0-2 s window for all four designs")
    rep.compare("bump.peak_travel", "peak suspension travel", "m", m["travel"], th["travel"])
    rep.compare("bump.peak_heave_vel", "maximum body velocity", "m/s", m["vel"], th["vel"])
    rep.compare("bump.peak_heave", "maximum body displacement", "m", m["heave"], th["heave"],
                "our body displacement peak differs by {pct}")
    rep.compare("bump.peak_wheel_acc", "peak wheel acceleration", "m/s²", m["wheel_acc"],
                th["wheel_acc"], "our wheel acceleration peak differs by {pct}; both tyres are "
                "linear springs, so the difference lies in the thesis' Simulink set-up, "
                "which it does not give")
    rep.compare("bump.peak_wheel", "maximum wheel displacement", "m", m["wheel"], th["wheel"])
    rep.compare("bump.settling_heave_acc_s", "time after which |body acc| < 0.01 m/s²", "s",
                m["settling"], th["settling"], "the thesis' 'settling' of 4.313 s is read off "
                "its plot at 'the 10^-2 order'; with an exact 0.01 m/s² band ours is shorter")

    # ---------------------------------------------------------------- cases
    rep.section("Optimised cases I-III of the thesis, evaluated with our model")
    cases = {}
    case_rows = []
    for name in ("study002", "study002_case1", "study002_case2", "study002_case3"):
        cm = bump_metrics(presets.get(name).params, 1.0, t)
        cases[name] = cm
        th = THESIS[name]
        case_rows.append((name.replace("study002_", "").replace("study002", "initial"),
                          cm["first_peak"], th.get("first_peak"), cm["rms"], th.get("rms"),
                          cm["travel"], th.get("travel"), cm["wheel_acc"], th.get("wheel_acc")))
    c1p, c2p = presets.get("study002_case1").params, presets.get("study002_case2").params
    rep.table(["design", "first peak acc (ours)", "(thesis)", "RMS acc 0-2 s (ours)",
               "(thesis)", "peak travel (ours)", "(thesis)", "peak wheel acc (ours)",
               "(thesis)"], case_rows,
              caption=f"The thesis prints the same first peak for case I (k1 = "
                      f"{c1p.spring_stiffness:.0f} N/m) and case II (k1 = "
                      f"{c2p.spring_stiffness:.0f} N/m); our model gives "
                      f"{cases['study002_case1']['first_peak']:.3f} and "
                      f"{cases['study002_case2']['first_peak']:.3f} m/s².  Its case-II "
                      "velocity '5.382 m/s' reads as a slip for 0.5382.")
    c3, th3 = cases["study002_case3"], THESIS["study002_case3"]
    rep.compare("case3.first_peak_heave_acc", "case III: first peak of body acceleration",
                "m/s²", c3["first_peak"], th3["first_peak"],
                "as for the initial design, our first peak differs by {pct}")
    rep.compare("case3.rms_heave_acc", "case III: RMS body acceleration, 0-2 s", "m/s²",
                c3["rms"], th3["rms"])
    rep.compare("case3.peak_travel", "case III: peak suspension travel", "m", c3["travel"],
                th3["travel"])
    c1, th1 = cases["study002_case1"], THESIS["study002_case1"]
    rep.compare("case1.first_peak_heave_acc", "case I: first peak of body acceleration", "m/s²",
                c1["first_peak"], th1["first_peak"],
                "our first peak differs by {pct}, the same offset as for the initial design")
    rep.compare("case1.rms_heave_acc", "case I: RMS body acceleration, 0-2 s", "m/s²",
                c1["rms"], th1["rms"])
    add_responses(rep, {"initial": cases["study002"]["res"], "case III": c3["res"]},
                  ["heave", "heave_acc", "travel"], "Initial design against the thesis' case III.")

    # ---------------------------------------------------------------- GA
    rep.section("GA: ride comfort against relative displacement (NSGA-II)")
    pop, gens = (30, 12) if fast else (100, 100)
    fronts = {}
    for k, (label, combo) in enumerate(READINGS.items()):
        if fast and k > 0:
            break
        fronts[label] = study002_ga(combo).optimise(
            pop_size=pop, generations=gens, seed=SEED, progress=False)
    main_label = next(iter(READINGS))
    ga = fronts[main_label]
    knee = ga.knee()
    kp = ga.params[knee]
    # the thesis' designs on the same axes
    shown = {"initial": "study002", "case I": "study002_case1", "case III": "study002_case3"}
    values = evaluate_objectives([presets.get(n).params for n in shown.values()],
                                 study002_ga(READINGS[main_label]).objectives)
    others = {label: tuple(v) for label, v in zip(shown, values)}
    rep.figure(plot_pareto(ga.F, "RMS body acceleration, 0-2 s [m/s²]",
                           "RMS body minus road, 0-2 s [m]", knee=ga.F[knee], others=others,
                           title="Pareto front (code's reading) with the knee"),
               f"{len(ga.F)} Pareto designs from {ga.evaluations} evaluations in {ga.timings['wall_s']:.2f} s "
               f"(seed {SEED}). The knee -- farthest from the chord joining the extremes in "
               "normalised objectives -- is where one unit of comfort costs most road-"
               "following; the thesis' designs are shown on the same axes.")
    rep.table(["reading of the relative displacement", "front size", "knee m2 [kg]",
               "knee k1 [N/m]", "knee c1 [N·s/m]", "knee RC [m/s²]", "knee RH [m]"],
              [(label, len(r.F), *r.X[r.knee()], *r.F[r.knee()]) for label, r in fronts.items()],
              caption="Knee designs of each reading; "
                      + ", ".join(f"{label}: m2 {'at' if np.isclose(r.X[r.knee()][0], VARIABLES['unsprung_mass'][1], rtol=1e-2) else 'inside'} its upper bound"
                                  for label, r in fronts.items()) + ".")
    rep.text(f"Knee design: m2 = {kp.unsprung_mass:.2f} kg, m1 = {kp.sprung_mass:.1f} kg, "
             f"k1 = {kp.spring_stiffness:.0f} N/m, k2 = {kp.tyre_stiffness:.0f} N/m, "
             f"c1 = {kp.damping:.0f} N·s/m.")
    rep.compare("ga.knee.rms_heave_acc", "GA knee: RMS body acceleration, 0-2 s", "m/s²",
                ga.F[knee, 0], None, "the thesis prints no Pareto values; its final case III "
                f"gives {others['case III'][0]:.3f} m/s² on our axes")
    rep.compare("ga.knee.rh", "GA knee: RMS body minus road, 0-2 s", "m", ga.F[knee, 1], None)
    for field, label, units in (("unsprung_mass", "unsprung mass m2", "kg"),
                                ("spring_stiffness", "spring stiffness k1", "N/m"),
                                ("damping", "damping c1", "N·s/m")):
        rep.compare(f"ga.knee.{field}", f"GA knee: {label}", units, getattr(kp, field), None,
                    bounds=VARIABLES[field])
    rep.compare("ga.front_size", "Pareto front size", "-", len(ga.F), None)
    rep.compare("ga.evaluations", "GA evaluations", "-", ga.evaluations, None)
    rep.compare("ga.wall_s", "GA wall time (this machine)", "s", ga.timings["wall_s"], None)
    knee_res = simulate(plant(kp), roads.HalfSineBump(HEIGHT, 1.0), t, speed=SPEED)
    add_responses(rep, {"initial": m["res"], "GA knee": knee_res},
                  ["heave", "heave_acc", "travel", "tyre_force"],
                  "Initial design against the GA knee on the bump.")
    add_bode(rep, {"initial": plant(car), "GA knee": plant(kp)}, "road", "heave_acc",
             "Road displacement to body acceleration; both curves pass through the same "
             "value at the wheel-hop frequency of each car (the invariant point).")

    # ---------------------------------------------------------------- specs
    sc = Scenario("thesis bump (0.1 m, 1 m, 10 km/h)", roads.HalfSineBump(HEIGHT, 1.0),
                  duration=5.0, speed=SPEED)
    rows = evaluate_specs(plant(kp), [Stable(), PeakTravel(0.1, sc),
                                      TyreLoadRatio(static_tyre_loads(kp), sc)])
    rep.add_specs(rows)

    # ------------------------------------------------ beyond the linear model

    add_nonlinear_section(rep, {"passive": car, "ga_knee": kp}, car,
                          roads.HalfSineBump(HEIGHT, 1.0), t, limits=typical_limits(car),
                          speed=SPEED, road_label="the thesis bump (0.1 m, 1 m, 10 km/h)")
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
