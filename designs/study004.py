"""Study 004: roll-plane half car of a rear beam axle -- PD tuned by minimum-RMS indicial
response, cascade SAS with input decoupling, left-wheel bump, Bode plot.

Reproduces "A comparative analysis between the vehicles' passive and active
suspensions" (2011): the parametric studies of figs. 10-12, the PD tuning of section
III (Kp ≈ 1.6e5, Kd ≈ 2e5, overshoot <= 5 %, settling < 2 s), the RMS roll, pitch and
roll rate of table 1 over the ADAMS STEP bump under the left wheel, and the -18 dB
resonance of fig. 20.

Which loop the gains act on: the outer attitude loop.  The PD regulates the body
roll angle (measured, with a filtered derivative) to zero and commands a roll torque,
which the input decoupling transformation turns into equal and opposite left/right
forces; the same PD acts on pitch about the front pivot.  The "indicial response" is
the roll angle after a 0.1 m step under the left wheel.  004 gives no inner-loop
gains, so the inner (ride) loop is left out.
"""

from __future__ import annotations

import numpy as np

from suspctl import presets, roads
from suspctl.analysis import peak_gain, rms
from suspctl.design import idt_for, pd_cascade, pid_controller, pid_sweep, tune_pd
from suspctl.closedloop import close_loop
from suspctl.plants import plant
from suspctl.plotting import plot_gain_studies
from suspctl.report import Report, add_bode, add_model, add_parameters, add_responses
from suspctl.specs import (Overshoot, RmsLimit, Scenario, SettlingTime, Stable, evaluate_specs)

STUDY = "004"
SEED = 4
PAPER = {"passive": {"roll": 0.9394, "pitch": 0.2578, "roll_rate": 7.6409},
         "active": {"roll": 0.0578, "pitch": 0.0273, "roll_rate": 0.4878}}
WINDOW = (0.0, 3.0)
TAU = 0.005  # derivative filter [s]


def main(out_dir="reports", fast: bool = False):
    preset = presets.get("study004")
    car = preset.params
    p = plant(car)
    T = car.strut_track
    rep = Report(STUDY, "Roll-plane half car: PD by minimum-RMS step response, cascade SAS",
                 preset.source, seed=SEED, summary=[
                     "The rear axle of a compact car as a roll-plane half car whose body "
                     "pivots about a front spherical joint: body heave at the axle (= pitch "
                     "× 2.6 m) and roll, beam-axle heave and roll, with an actuator beside "
                     "each strut."])
    add_parameters(rep, preset)
    rep.add_assumptions([
        f"PD derivative filter time constant τ = {TAU} s (004's lead-lag constants are not "
        "given).",
        "The PD acts on the outer loop (roll, and pitch about the pivot), through the IDT; "
        "no inner ride loop (004 gives no gains for it).",
        f"RMS values over {WINDOW[0]}-{WINDOW[1]} s (004 does not state its window); other "
        "windows are tabulated.",
        "Bode plot of fig. 20 read as left road displacement -> body roll angle [rad/m] of "
        "the active car (004 does not name the channel).",
    ])
    add_model(rep, car, "passive roll-plane half car")
    idt = idt_for(car)
    rep.section("Input decoupling transformation (left/right)")
    rep.table(["", *[f"{m} command" for m in idt.modes]],
              [(f"F_{c}", *row) for c, row in zip(idt.corners, idt.T)],
              caption="Corner forces per unit pitch torque about the pivot and roll torque "
                      "[N/(N·m)].")

    # ------------------------------------------------ parametric studies
    rep.section("Parametric studies (figs. 10-12)")
    kw = dict(measurement="roll", actuators=idt.actuators,
              output_map=idt.T[:, idt.modes.index("roll")], response="roll",
              step_input="road_left", step_height=0.1, window=WINDOW, tau=TAU)
    values = np.logspace(0, 6, 13 if fast else 25)
    studies = {g: pid_sweep(p, g, values, **kw) for g in ("kp", "ki", "kd")}
    rep.figure(plot_gain_studies(studies, "roll, 0-3 s",
                                 title="Parametric studies: roll after a 0.1 m left-wheel step"),
               "Each gain swept over 1 ... 1e6 with the other two zero; gaps are unstable "
               "loops (integral alone) or responses that never settle.")
    rep.text("As in 004, the proportional and derivative gains dominate the RMS of the "
             "indicial response; the integral gain alone destabilises the loop at high values.")

    # ------------------------------------------------------------- tuning
    rep.section("PD tuning: minimum RMS of the indicial response")
    pd = tune_pd(p, seed=SEED, maxiter=20 if fast else 60, popsize=8 if fast else 12,
                 overshoot_max=5.0, settling_max=2.0, **kw)
    step = Scenario("0.1 m left-wheel step", roads.Step(0.1, domain="time"), duration=WINDOW[1],
                    right=None)
    seed_ctrl = pid_controller(1.6e5, 0.0, 2e5, TAU, "roll", idt.actuators,
                               idt.T[:, idt.modes.index("roll")], name="pd_seed")
    seed_loop = close_loop(p, seed_ctrl)
    rows_seed = evaluate_specs(seed_loop, [Overshoot("roll", 5.0, step),
                                           SettlingTime("roll", 2.0, step)])
    bound = pd.info["bound_active"]
    rep.table(["gains", "Kp [N·m/rad]", "Kd [N·m·s/rad]", "RMS roll [deg]", "overshoot [%]",
               "settling [s]"],
              [("tuned (ours)", pd.gains["kp"], pd.gains["kd"], np.degrees(pd.info["rms"]),
                pd.info["overshoot_pct"], pd.info["settling_time"]),
               ("004's gains in our model", 1.6e5, 2e5,
                np.degrees(rms(*_roll(step.run(seed_loop)), WINDOW)),
                rows_seed[0].value, rows_seed[1].value)],
              caption=f"Differential evolution (seed {SEED}, {pd.info['evaluations']} "
                      f"closed loops, {pd.info['wall_s']:.1f} s) over log-scaled Kp, Kd in "
                      "[1, 1e6] with overshoot <= 5 % and 2 % settling < 2 s as constraints.")
    kp_note = ("the minimum lies on the upper bound of the seed's range: the RMS keeps falling "
               "as the roll 'spring to the sky' stiffens (a lower final roll angle); 004's "
               "minimize_v is a gradient search from an initial guess, which can stop inside "
               "the range"
               if bound.get("kp") == "upper" else "our minimum of the same objective: {pct}")
    rep.compare("pd.kp", "tuned proportional gain (roll)", "N·m/rad", pd.gains["kp"], 1.6e5,
                kp_note)
    rep.compare("pd.kd", "tuned derivative gain (roll)", "N·m·s/rad", pd.gains["kd"], 2e5,
                "tuned jointly with Kp under the settling constraint; with 004's Kp and Kd our "
                f"model settles in {rows_seed[1].value:.2f} s, outside the 2 s spec")
    rep.compare("pd.overshoot_pct", "overshoot of the tuned loop", "%", pd.info["overshoot_pct"],
                None, "004 states only the limit (5 %)")
    rep.compare("pd.settling_s", "2 % settling time of the tuned loop", "s",
                pd.info["settling_time"], None, "004 states only the limit (< 2 s)")
    rep.add_specs(evaluate_specs(pd, [Stable(), Overshoot("roll", 5.0, step),
                                      SettlingTime("roll", 2.0, step)]))

    # ---------------------------------------------------------- cascade
    rep.section("Cascade SAS over the left-wheel bump (table 1)")
    active = pd_cascade(car, p, {"roll": (pd.gains["kp"], pd.gains["kd"]),
                                 "pitch": (pd.gains["kp"], pd.gains["kd"])}, tau=TAU)
    bump = Scenario("ADAMS STEP bump, 50 mm, left wheel",
                    roads.CubicStepBump(0.05, 0.25, domain="time"), duration=WINDOW[1],
                    right=None)
    runs = {"passive": bump.run(p), "active (cascade PD + IDT)": bump.run(active.closed_loop)}
    add_responses(rep, runs, ["road_left", "roll", "pitch", "roll_rate", "force_left"],
                  "STEP(t,0,0,0.25,50) + STEP(t,0.25,0,0.5,-50) under the left wheel, the "
                  "right wheel on flat ground.")
    rows = []
    for key, label in (("passive", "passive"), ("active", "active (cascade PD + IDT)")):
        res = runs[label]
        vals = {o: np.degrees(rms(res.t, res[o], WINDOW)) for o in ("roll", "pitch", "roll_rate")}
        for w_end in (1.0, 2.0, 3.0):
            rows.append((label, f"0-{w_end:g} s",
                         *[np.degrees(rms(res.t, res[o], (0.0, w_end)))
                           for o in ("roll", "pitch", "roll_rate")]))
        note = ("RMS values depend on the unstated window (see table); "
                "our linear model without bushings or bump stops gives {pct}")
        rep.compare(f"{key}.rms_roll_deg", f"{label}: RMS roll angle", "deg", vals["roll"],
                    PAPER[key]["roll"], note)
        rep.compare(f"{key}.rms_pitch_deg", f"{label}: RMS pitch angle", "deg", vals["pitch"],
                    PAPER[key]["pitch"], note)
        rep.compare(f"{key}.rms_roll_rate_degs", f"{label}: RMS roll rate", "deg/s",
                    vals["roll_rate"], PAPER[key]["roll_rate"], note)
    rep.table(["suspension", "window", "RMS roll [deg]", "RMS pitch [deg]",
               "RMS roll rate [deg/s]"], rows,
              caption=f"Table 1 of 004: passive {PAPER['passive']['roll']}°, "
                      f"{PAPER['passive']['pitch']}°, {PAPER['passive']['roll_rate']}°/s; "
                      f"active {PAPER['active']['roll']}°, {PAPER['active']['pitch']}°, "
                      f"{PAPER['active']['roll_rate']}°/s.")
    rep.add_specs(evaluate_specs(active.closed_loop, [
        RmsLimit("roll", rms(runs["passive"].t, runs["passive"]["roll"], WINDOW), bump, WINDOW)]))

    # ---------------------------------------------------------- Bode
    rep.section("Frequency response (fig. 20)")
    curves = add_bode(rep, {"passive": p, "active": active.closed_loop}, "road_left", "roll",
                      "Left road displacement to body roll [rad/m].")
    g, f = peak_gain(active.closed_loop, "road_left", "roll", f=curves["active"].f)
    rep.compare("bode.peak_db", "resonance peak of the active system", "dB", 20 * np.log10(g),
                -18.0, "004 does not say which input and output its Bode plot shows; ours is "
                f"left road -> roll, peaking at {f:.2f} Hz ({{pct}})")

    from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits

    add_nonlinear_section(rep, {"passive": None, "pd_cascade": active}, car,
                          roads.CubicStepBump(0.05, 0.25, domain="time"), runs["passive"].t,
                          limits=typical_limits(car), right=None, headline="roll",
                          road_label="the 50 mm left-wheel bump")
    return rep.write(out_dir)


def _roll(res):
    return res.t, res["roll"]


if __name__ == "__main__":
    main()
