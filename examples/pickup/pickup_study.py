"""Pickup truck quarter car: passive, LQR and H-infinity on a bump, a step and a rough road.

A design script of one's own, for a car that is not a suspctl preset: the car comes
from ``pickup.toml`` next to this file.  Run it with

    suspctl report --designs examples/pickup --out reports

It holds no physics: it only composes suspctl's plants, designs, analysis and report
sections (the contract: a module docstring whose first paragraph is the title, a
``STUDY`` id and ``main(out_dir, fast=False)`` writing ``<out_dir>/<STUDY>/``).
"""

from __future__ import annotations

from pathlib import Path

from suspctl import roads, specs
from suspctl.analysis import (
    frequency_response,
    iso8608_rms,
    loop_margins,
    rms,
    weighted_rms,
)
from suspctl.closedloop import displacement_form
from suspctl.design import hinf_state_feedback, lqr_design
from suspctl.design.rules import peak_constraints
from suspctl.plants import quarter_car, static_tyre_loads
from suspctl.plotting import plot_frequency_responses
from suspctl.report import add_bode, add_model, add_responses
from suspctl.sim import simulate, time_vector
from suspctl.studies import preset_report

STUDY = "pickup"
CAR_FILE = Path(__file__).with_name("pickup.toml")
STROKE = 0.10      # suspension stroke to the bump stops [m]
FORCE = 4000.0     # actuator force limit [N]
SPEED = 10.0       # bump and step speed [m/s] (36 km/h)
ROUGH_SPEED = roads.kmh(72)  # ISO 8608 class C road speed [m/s]


def designs(car):
    """The passive car and two active designs on the same limits."""
    plant = quarter_car(car)
    plant_v = quarter_car(car, road="velocity")
    lqr = lqr_design(plant_v, {"heave_acc": 1.0, "travel": (1 / STROKE) ** 2,
                             "tyre_defl": 1e4}, force_weight=1 / FORCE**2)
    # peak limits (travel, tyre deflection, force) guaranteed for road-velocity energy up
    # to a 35 mm bump's (the LMI bound is conservative); the specs then test the 50 mm bump
    energy = roads.CosineBump(0.035, 2.0).velocity_energy(SPEED)
    hinf = hinf_state_feedback(plant_v, ["road_vel"], {"heave_acc": 1.0, "force": 1e-4},
                               constraints=peak_constraints(car, STROKE, FORCE, energy))
    return plant, plant_v, {"LQR": lqr, "H∞": hinf}


def main(out_dir, fast: bool = False) -> Path:
    preset, rep = preset_report(
        STUDY, CAR_FILE, "Pickup truck quarter car: passive, LQR and H-infinity",
        ["A car of one's own, from a TOML file: its modes, a bump, a step and a rough road, "
         "an LQR and a constrained H-infinity design with the same limits (stroke "
         f"{STROKE} m, force {FORCE:g} N), and ISO 2631 comfort."])
    car = preset.params
    plant, plant_v, active = designs(car)
    add_model(rep, car, "pickup quarter car", closed_loops=active)

    rep.section("Bump and step")
    t = time_vector(3.0 if fast else 4.0, 1e-3)
    bump = roads.CosineBump(0.05, 2.0)
    step = roads.Step(0.03, at=0.5, domain="time")
    runs = {"passive": simulate(plant, bump, t, speed=SPEED)}
    steps = {"passive": simulate(plant, step, t)}
    for label, d in active.items():
        runs[label] = d.simulate(bump, t, speed=SPEED)
        steps[label] = d.simulate(step, t)  # velocity-form loops: the step still works
    add_responses(rep, runs, ["heave_acc", "travel", "tyre_force", "force"],
                  f"50 mm x 2 m cosine bump at {SPEED:g} m/s.")
    add_responses(rep, steps, ["heave", "travel"], "30 mm step at t = 0.5 s.")
    for label, res in runs.items():
        key = "hinf" if label == "H∞" else label.lower()
        rep.record(f"bump.{key}.peak_travel", f"{label}: peak |travel| on the bump", "m",
                   abs(res["travel"]).max())
        rep.record(f"bump.{key}.comfort_aw", f"{label}: ISO 2631 Wk-weighted RMS body "
                   f"acceleration on the bump, 0-{t[-1]:g} s", "m/s²",
                   weighted_rms(t, res["heave_acc"]))

    rep.section("Rough road (ISO 8608 class C)")
    t_rough = time_vector(20.0 if fast else 60.0, 2e-3)
    road = roads.ISO8608("C", seed=7)
    loops = {"passive": plant_v, **{k: d.closed_loop for k, d in active.items()}}
    for label, system in loops.items():
        key = "hinf" if label == "H∞" else label.lower()
        exact = iso8608_rms(system, "C", ROUGH_SPEED, outputs=["heave_acc"])["heave_acc"]
        res = simulate(system, road, t_rough, speed=ROUGH_SPEED)
        simulated = rms(t_rough, res["heave_acc"], window=(2.0, t_rough[-1]))
        rep.record(f"rough.{key}.rms_heave_acc", f"{label}: RMS body acceleration, "
                   "closed form (Lyapunov)", "m/s²", exact)
        rep.record(f"rough.{key}.rms_heave_acc_sim", f"{label}: RMS body acceleration, "
                   f"simulated {t_rough[-1]:g} s (seed 7)", "m/s²", simulated,
                   note=f"a second route to the closed form: {100 * (simulated / exact - 1):+.1f} % "
                        "(a finite random record)")
        rep.record(f"rough.{key}.comfort_aw", f"{label}: ISO 2631 Wk-weighted RMS body "
                   "acceleration (simulated)", "m/s²", weighted_rms(t_rough, res["heave_acc"],
                                                                   window=(2.0, t_rough[-1])))

    rep.section("Frequency responses")
    bode = {"passive": plant, **{k: displacement_form(d.closed_loop) for k, d in active.items()}}
    add_bode(rep, bode, "road", "heave_acc", "Road displacement to body acceleration (the "
             "velocity-form closed loops rewritten exactly for a displacement input).")
    lqr_loop = active["LQR"].loop("force")
    margins = loop_margins(lqr_loop)
    curve = frequency_response(lqr_loop, "inject", "loop")
    rep.figure(plot_frequency_responses({"LQR loop at the actuator": curve},
                                        margins={"LQR loop at the actuator": margins},
                                        title="LQR loop transfer broken at the force"),
               "Loop transfer L(jω) with its gain and phase margins marked.")
    l0 = float(abs(1.0 - margins["gain_margin"] ** -1)) if margins["phase_crossover_hz"] == 0 else None
    rep.record("lqr.gain_margin_db", "LQR gain margin at the actuator", "dB",
               margins["gain_margin_db"],
               note="" if l0 is None else
               f"the phase crossover is at 0 Hz: the LQR's static force cancels "
               f"{100 * (1 - l0):.0f} % of the static stiffness, and a "
               f"{100 * (margins['gain_margin'] - 1):.0f} % larger loop gain would put a "
               "closed-loop pole at the origin")
    rep.record("lqr.gain_crossover_hz", "LQR loop gain crossover", "Hz",
               margins["gain_crossover_hz"])

    bump_test = specs.Scenario("bump", bump, duration=float(t[-1]), speed=SPEED)  # as the plots
    checks = [specs.Stable(), specs.PeakTravel(STROKE, bump_test),
              specs.ForceLimit(FORCE, bump_test),
              specs.TyreLoadRatio(static_tyre_loads(car), bump_test),
              specs.ComfortLimit(1.0, bump_test)]
    for label, d in active.items():
        rep.add_specs(specs.evaluate_specs(d, checks, prefix="hinf" if label == "H∞" else "lqr"))
    return rep.write(out_dir)


if __name__ == "__main__":
    print(main("reports"))
