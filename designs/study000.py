"""Study 000: full car with seat and a GA-tuned vibration absorber against body roll
-- 80 km/h over 200 m of random road.

Reproduces "Roll vibration control for a full vehicle model using vibration absorber":
the absorber's mass, stiffness and damping found by a genetic algorithm within the
paper's bounds (1-10 kg, 5-100 N/m, 2-80 N·s/m) against body roll angle and roll
acceleration, and table 2's comparison with and without the absorber.  The report
also says what the physics allows: where the absorber's tuning frequency sits against
the roll mode, its mass ratio, and how much roll inertia its lever arm can reach.
"""

from __future__ import annotations

import numpy as np

from suspctl import presets, roads
from suspctl.analysis import rms
from suspctl.design import Objective, TimeRoad, optimise_passive
from suspctl.design.rules import absorber_reach
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.plotting import plot_pareto
from suspctl.report import add_model, add_parameters, add_responses
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.specs import Scenario, Stable, evaluate_specs
from suspctl.studies import preset_report

STUDY = "000"
#: About how long the full run takes on one core [s] (a few designs).
RUN_SECONDS = 6
TITLE = "Full car with seat: a vibration absorber against body roll"
SUMMARY = [  # the report's opening paragraph
    "An 8-DOF full car (840 kg body) with a seat, to which a small vertical "
    "mass-spring-damper is added; its parameters are searched by NSGA-II for low body "
    "roll angle and roll acceleration on a random road."]
SEED = 80
SPEED = roads.kmh(80)
LENGTH = 200.0  # m
ROAD_CLASS = "C"
BOUNDS, _ = presets.ga_space(STUDY)  # the paper's absorber mass, stiffness, damping
# table 2 (values read as peaks): passive, with absorber
PAPER = {"passive": {"heave_acc": 8.0, "pitch_acc": 6.0, "roll_acc": 1.0, "seat_acc": 1.5,
                     "roll_deg": 2.3},
         "absorber": {"heave_acc": 8.0, "pitch_acc": 6.0, "roll_acc": 0.2, "seat_acc": 1.3,
                      "roll_deg": 0.2866}}


def main(out_dir="reports", fast: bool = False):
    passive_preset, rep = preset_report(STUDY, "study000", TITLE, SUMMARY, seed=SEED)
    paper_preset = presets.get("study000_absorber")
    car = passive_preset.params
    add_parameters(rep, paper_preset, heading="Parameters: the paper's GA absorber")
    duration = LENGTH / SPEED
    left = roads.ISO8608(ROAD_CLASS, seed=SEED, fade_in=5.0)
    right = roads.ISO8608(ROAD_CLASS, seed=SEED + 1, fade_in=5.0)
    rep.add_seed(SEED, "left-track ISO 8608 road").add_seed(SEED + 1, "right-track ISO 8608 road")
    rep.add_assumptions([
        f"Road: ISO 8608 class {ROAD_CLASS} (the paper shows its road only as a plot), "
        f"{LENGTH:g} m at {80} km/h ({duration:.2f} s), independent left and right tracks "
        f"(seeds {SEED}, {SEED + 1}), rear wheels delayed by the wheelbase, 5 m fade-in.",
        "Table 2's figures are read as peak values of the plotted histories.",
        "GA objectives: peak |roll angle| and RMS roll acceleration over the run.",
    ])
    an = add_model(rep, car, "passive full car with seat")
    roll_mode = an.find("roll")
    rep.compare("modal.f_roll_hz", "roll natural frequency (passive)", "Hz", roll_mode.frequency_hz,
                None, "the paper gives no frequencies")

    # --------------------------------------------------------------- GA
    rep.section("GA: absorber mass, stiffness and damping (NSGA-II)")
    dt_ga = 2e-3 if not fast else 4e-3
    road_ga = TimeRoad(left, duration=duration, dt=dt_ga, speed=SPEED, wheelbase=car.wheelbase,
                       right=right)
    template = paper_preset.params  # absorber present; its position is the preset's
    pop, gens = (8, 3) if fast else (40, 25)
    ga = optimise_passive(car_model(template), BOUNDS,
                          [Objective("peak roll [deg]", "roll", road_ga, metric="peak",
                                     scale=np.degrees(1.0)),
                           Objective("RMS roll acc [rad/s²]", "roll_acc", road_ga)],
                          pop_size=pop, generations=gens, seed=SEED, progress=False)
    knee = ga.knee()
    best = ga.params[knee]
    ab = best.absorber
    from suspctl.design import evaluate_objectives

    objs = [Objective("peak roll", "roll", road_ga, metric="peak", scale=np.degrees(1.0)),
            Objective("RMS roll acc", "roll_acc", road_ga)]
    ref = [evaluate_objectives([c], objs)[0] for c in (car, paper_preset.params)]
    # the plot in deg/s², as the report's time plots (the GA's objective is in rad/s²)
    to_deg = np.array([1.0, np.degrees(1.0)])
    rep.figure(plot_pareto(ga.F * to_deg, "peak |roll| [deg]", "RMS roll acceleration [deg/s²]",
                           knee=ga.F[knee] * to_deg,
                           others={"no absorber": tuple(np.asarray(ref[0]) * to_deg),
                                   "paper's absorber": tuple(np.asarray(ref[1]) * to_deg)},
                           title="Absorber designs on the roll objectives"),
               f"{len(ga.F)} Pareto designs from {ga.evaluations} simulated runs "
               f"({ga.timings['wall_s']:.1f} s, seed {SEED}); the spread of the whole front is "
               f"{100 * (ga.F[:, 0].max() / ga.F[:, 0].min() - 1):.2f} % in roll angle and "
               f"{100 * (ga.F[:, 1].max() / ga.F[:, 1].min() - 1):.2f} % in roll acceleration.")
    rep.compare("absorber.mass", "GA absorber mass (knee)", "kg", ab.mass, 8.0,
                "the objectives barely depend on the absorber (see physics below), so the GA's "
                "choice is arbitrary within the bounds: {pct}")
    rep.compare("absorber.stiffness", "GA absorber stiffness (knee)", "N/m", ab.stiffness, 30.0,
                "as for the mass, any value in the bounds gives nearly the same roll: {pct}")
    rep.compare("absorber.damping", "GA absorber damping (knee)", "N·s/m", ab.damping, 10.0,
                "as for the mass, any value in the bounds gives nearly the same roll: {pct}")

    # ------------------------------------------------------- physics
    rep.section("What the physics allows")
    m_body, i_roll = car.sprung_mass, car.roll_inertia
    reach, paper = absorber_reach(template, BOUNDS), paper_preset.params.absorber
    rows = []
    for label, a in (("GA knee", ab), ("paper's GA", paper_preset.params.absorber)):
        rows.append((label, a.mass, a.stiffness, a.damping, a.tuning_frequency_hz,
                     a.tuning_frequency_hz / roll_mode.frequency_hz, a.mass / m_body,
                     a.mass * a.y**2 / i_roll))
    rep.table(["absorber", "m [kg]", "k [N/m]", "c [N·s/m]", "√(k/m)/2π [Hz]",
               "/ roll frequency", "mass ratio m/m_body", "roll inertia ratio m·y²/I_x"], rows,
              caption=f"Roll mode of the car at {roll_mode.frequency_hz:.3f} Hz (ζ = "
                      f"{roll_mode.damping_ratio:.2f}).")
    rep.text(
        "A tuned absorber helps only near the mode it is tuned to and in proportion to its "
        f"effective mass ratio. With k <= {reach.stiffness_max:g} N/m and m >= "
        f"{reach.mass_min:g} kg the tuning frequency cannot "
        f"exceed {reach.max_tuning_frequency_hz:.2f} Hz, and the paper's {paper.mass:g} kg, "
        f"{paper.stiffness:g} N/m sits at {paper.tuning_frequency_hz:.2f} Hz, below the roll "
        "mode. "
        f"Mounted {reach.lever_arm:g} m from the centre line (the lever arm of the paper's "
        "eq. 10; its Fig. 2 puts it at the centre of mass, where it could not act on roll at "
        f"all), even a {reach.mass_max:g} kg absorber has {reach.max_roll_inertia_ratio:.1e} "
        "of the body's roll inertia, so a roll "
        "reduction from 0.04 to 0.005 rad (table 2) is out of reach of such a device; the "
        "runs below measure what it does change.")

    # ------------------------------------------------ comparison runs
    rep.section("Passive against absorber: 80 km/h, 200 m")
    sc = Scenario(f"ISO 8608 class {ROAD_CLASS}, {LENGTH:g} m at 80 km/h", left,
                  duration=duration, dt=1e-3, speed=SPEED, wheelbase=car.wheelbase, right=right)
    runs = {"passive": sc.run(plant(car)), "GA absorber": sc.run(plant(best)),
            "paper's absorber": sc.run(plant(paper_preset.params))}
    add_responses(rep, runs, ["roll", "roll_acc", "heave_acc", "seat_acc"],
                  "Roll angle, roll acceleration, body and seat acceleration.")
    rows = []
    for key, label in (("passive", "passive"), ("absorber", "GA absorber")):
        res = runs[label]
        t = res.t
        vals = {"heave_acc": res["heave_acc"], "pitch_acc": res["pitch_acc"],
                "roll_acc": res["roll_acc"], "seat_acc": res["seat_acc"]}
        for name, y in vals.items():
            rep.compare(f"{key}.rms_{name}", f"{label}: RMS {name.replace('_', ' ')}",
                        "rad/s²" if name in ("pitch_acc", "roll_acc") else "m/s²",
                        rms(t, y), None, "table 2 gives peaks, not RMS")
            pk = float(np.abs(y).max())
            rep.compare(f"{key}.peak_{name}", f"{label}: peak |{name.replace('_', ' ')}|",
                        "rad/s²" if name in ("pitch_acc", "roll_acc") else "m/s²", pk,
                        PAPER[key][name],
                        f"the paper's road is not given (we assume class {ROAD_CLASS}); peaks "
                        "scale with the road roughness: {pct}")
        roll_pk = float(np.degrees(np.abs(res["roll"]).max()))
        rep.compare(f"{key}.peak_roll_deg", f"{label}: peak |roll angle|", "deg", roll_pk,
                    PAPER[key]["roll_deg"],
                    "the road differs (assumed class C), and no absorber within the bounds "
                    "can reduce roll eightfold (see physics): {pct}")
        rows.append((label, rms(t, res["roll"]) * 180 / np.pi, roll_pk,
                     np.degrees(rms(t, res["roll_acc"])), rms(t, res["seat_acc"])))
    res = runs["paper's absorber"]
    rows.append(("paper's absorber", rms(res.t, res["roll"]) * 180 / np.pi,
                 float(np.degrees(np.abs(res["roll"]).max())),
                 np.degrees(rms(res.t, res["roll_acc"])), rms(res.t, res["seat_acc"])))
    rep.table(["car", "RMS roll [deg]", "peak roll [deg]", "RMS roll acc [deg/s²]",
               "RMS seat acc [m/s²]"], rows)
    change = {label: 100 * (row[1] / rows[0][1] - 1) for label, *_ in rows[1:]
              for row in rows if row[0] == label}
    rep.text("RMS roll angle against the passive car: " + "; ".join(
        f"{label} {pct:+.3f} %" for label, pct in change.items()) + ".")
    rep.add_specs(evaluate_specs(plant(best), [Stable()]))


    add_nonlinear_section(rep, {"passive": car, "ga_absorber": best,
                                "paper_absorber": paper_preset.params}, car, left,
                          runs["passive"].t, limits=typical_limits(car), speed=SPEED,
                          wheelbase=car.wheelbase, right=right, headline="roll",
                          road_label=sc.name)
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
