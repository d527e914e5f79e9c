"""Study 004: roll-plane half car of a rear beam axle -- PD tuned by minimum-RMS indicial
response, cascade SAS with input decoupling, left-wheel bump, Bode plot.

Reproduces "A comparative analysis between the vehicles' passive and active
suspensions" (2011): the parametric studies of figs. 10-12, the PD tuning of section
III (Kp ≈ 1.6e5, Kd ≈ 2e5, overshoot <= 5 %, settling < 2 s), the RMS roll, pitch and
roll rate of table 1 over the ADAMS STEP bump under the left wheel, and the -18 dB
resonance of fig. 20.

Which limit sets the gains: with an ideal actuator the RMS falls monotonically with the
gains, so the PD is tuned under an assumed actuator peak-force limit during the
indicial response, and the optimum is traced against that limit (2 ... 20 kN).

Which loop the gains act on: the outer attitude loop.  The PD regulates the body
roll angle (measured, with a filtered derivative) to zero and commands a roll torque,
which the input decoupling transformation turns into equal and opposite left/right
forces; the same PD acts on pitch about the front pivot.  The "indicial response" is
the roll angle after a 0.1 m step under the left wheel.  004 gives no inner-loop
gains, so the inner (ride) loop is left out.
"""

from __future__ import annotations

import numpy as np

from suspctl import roads
from suspctl.analysis import modes, resonance, rms, step_metrics
from suspctl.analysis.metrics import DEFAULT_TAIL_FRACTION
from suspctl.closedloop import close_loop
from suspctl.design import DesignResult, idt_for, pd_cascade, pid_controller, pid_sweep, tune_pd
from suspctl.errors import SpecNotMetError
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.plotting import plot_gain_studies, plot_trace
from suspctl.report import (
    add_bode,
    add_design_modes,
    add_model,
    add_responses,
)
from suspctl.report.implementation_section import add_implementation_section
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.specs import (
    ForceLimit,
    Overshoot,
    RmsLimit,
    Scenario,
    SettlingTime,
    Stable,
    evaluate_specs,
)
from suspctl.studies import preset_report

STUDY = "004"
#: About how long the full run takes on one core [s] (PD tuning and its checks).
RUN_SECONDS = 12
TITLE = "Roll-plane half car: PD by minimum-RMS step response, cascade SAS"
SUMMARY = [  # the report's opening paragraph
    "The rear axle of a compact car as a roll-plane half car whose body pivots about a "
    "front spherical joint: body heave at the axle (= pitch × 2.6 m) and roll, beam-axle "
    "heave and roll, with an actuator beside each strut."]
SEED = 4
PAPER = {"passive": {"roll": 0.9394, "pitch": 0.2578, "roll_rate": 7.6409},
         "active": {"roll": 0.0578, "pitch": 0.0273, "roll_rate": 0.4878}}
WINDOW = (0.0, 3.0)
TAU = 0.005  # derivative filter [s]
SEED_GAINS = (1.6e5, 2e5)  # 004's Kp [N·m/rad], Kd [N·m·s/rad]
FORCE_LIMIT = 5e3  # assumed actuator peak force during the indicial response [N]
TRACE_LIMITS = (2e3, 5e3, 1e4, 2e4)  # force limits the optimum is traced against [N]
GAIN_BOUNDS = (1.0, 1e6)  # search range of Kp and Kd (tune_pd's default, as in 004)


def main(out_dir="reports", fast: bool = False):
    preset, rep = preset_report(STUDY, "study004", TITLE, SUMMARY, seed=SEED)
    car = preset.params
    p = plant(car)
    rep.add_assumptions([
        f"PD derivative filter time constant τ = {TAU} s (004's lead-lag constants are not "
        "given).",
        "The PD acts on the outer loop (roll, and pitch about the pivot), through the IDT; "
        "no inner ride loop (004 gives no gains for it).",
        f"RMS values over {WINDOW[0]}-{WINDOW[1]} s (004 does not state its window); other "
        "windows are tabulated.",
        "Bode plot of fig. 20 read as left road displacement -> body roll angle [rad/m] of "
        "the active car (004 does not name the channel).",
        f"Actuator peak force limited to {FORCE_LIMIT / 1e3:g} kN per actuator during the "
        "0.1 m indicial response (004 states no limit; with an ideal actuator the minimum-RMS "
        "gains end on the search bound).  The optimum is traced against "
        f"{', '.join(f'{x / 1e3:g}' for x in TRACE_LIMITS)} kN in the report.",
        "Settling times: 2 % band around the final value from the loop's DC gain; a response "
        "not inside it for the last 10 % of the window is 'not settled'.",
    ])
    add_model(rep, car, "passive roll-plane half car")
    idt = idt_for(car_model(car))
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
               "loops, responses not settled within the window, or loops with integral "
               "action, whose final roll (from the DC gain) is zero so that a percentage "
               "overshoot is undefined.")
    rep.text("As in 004, the proportional and derivative gains dominate the RMS of the "
             "indicial response; the integral gain alone destabilises the loop at high values.")

    # ------------------------------------------------------------- tuning
    rep.section("PD tuning: minimum RMS of the indicial response under a force limit")
    rep.text(
        "With an ideal actuator the RMS of the roll indicial response keeps falling as Kp "
        "grows (the steady roll is φ_road·k_r/(k_r + Kp)) and as Kd grows (a slower roll "
        "keeps the angle small early), so a minimiser ends on the upper Kp bound with Kd "
        "pinned only by the settling limit -- a bound, not an optimum.  A real actuator "
        f"has a force limit: we tune under a peak force of {FORCE_LIMIT / 1e3:g} kN per "
        "actuator during the indicial response (an assumption; 004 states none) and trace "
        "the optimum against the limit below.  Settling times use the final value from "
        "the loop's DC gain; a response that has not stayed in the 2 % band for the last "
        f"{100 * DEFAULT_TAIL_FRACTION:g} % of the {WINDOW[1]:g} s window is 'not settled'.")
    tune_kw = dict(seed=SEED, maxiter=8 if fast else 60, popsize=6 if fast else 12,
                   overshoot_max=5.0, settling_max=2.0, progress=not fast,
                   bounds=(GAIN_BOUNDS, GAIN_BOUNDS), **kw)
    trace = {}
    for limit in (None, *TRACE_LIMITS):
        ideal = trace.get(None)
        if limit is not None and isinstance(ideal, DesignResult) and \
                ideal.info["peak_force"] <= limit:
            trace[limit] = ideal  # the limit is inactive at the ideal optimum: same gains
            continue
        try:
            trace[limit] = tune_pd(p, force_max=limit, name="pd", **tune_kw)
        except SpecNotMetError as err:
            trace[limit] = err
    pd = trace[FORCE_LIMIT]
    if isinstance(pd, SpecNotMetError):
        raise pd
    ideal = trace[None]
    step = Scenario("0.1 m left-wheel step", roads.Step(0.1, domain="time"), duration=WINDOW[1],
                    right=None)
    seed_ctrl = pid_controller(SEED_GAINS[0], 0.0, SEED_GAINS[1], TAU, "roll", idt.actuators,
                               idt.T[:, idt.modes.index("roll")], name="pd_seed")
    seed_loop = close_loop(p, seed_ctrl)
    step_specs = [Overshoot("roll", 5.0, step), SettlingTime("roll", 2.0, step)]
    rows_seed = evaluate_specs(seed_loop, step_specs)
    rows_tuned = evaluate_specs(pd, step_specs)
    # second route: the system's own step metrics, horizon extended until settled
    long_seed = step_metrics(seed_loop, "road_left", "roll", amplitude=0.1)
    long_tuned = step_metrics(pd.closed_loop, "road_left", "roll", amplitude=0.1)
    seed_run = step.run(seed_loop)
    seed_force = max(float(np.abs(seed_run[a]).max()) for a in idt.actuators)
    seed_rate = max(float(np.abs(np.diff(seed_run[a])).max()) for a in idt.actuators) / (
        seed_run.t[1] - seed_run.t[0])

    def settle_text(row):
        return f"{row.value:.4g}" if np.isfinite(row.value) else f"not settled within {WINDOW[1]:g} s"

    rep.table(["gains", "Kp [N·m/rad]", "Kd [N·m·s/rad]", "RMS roll [deg]", "overshoot [%]",
               f"2 % settling in the {WINDOW[1]:g} s window [s]",
               "2 % settling, horizon until settled [s]", "peak force [kN]",
               "peak force rate [MN/s]"],
              [(f"tuned, peak force <= {FORCE_LIMIT / 1e3:g} kN", pd.gains["kp"], pd.gains["kd"],
                np.degrees(pd.info["rms"]), rows_tuned[0].value, settle_text(rows_tuned[1]),
                long_tuned.settling_time, pd.info["peak_force"] / 1e3,
                pd.info["peak_force_rate"] / 1e6),
               ("004's gains in our model", *SEED_GAINS,
                np.degrees(rms(seed_run.t, seed_run["roll"], WINDOW)), rows_seed[0].value,
                settle_text(rows_seed[1]), long_seed.settling_time, seed_force / 1e3,
                seed_rate / 1e6)],
              caption=f"Differential evolution (seed {SEED}, {pd.info['evaluations']} closed "
                      f"loops, {pd.timings['wall_s']:.1f} s) over log-scaled Kp, Kd in [1, 1e6] "
                      "with overshoot <= 5 %, 2 % settling < 2 s and the peak force as "
                      "constraints.  The last settling column is a second route: the "
                      "system's step response run until it has stayed settled for as long "
                      "again (suspctl.analysis.step_metrics(system, input, output)).")

    # ---- the optimum against the force limit
    rows, finite = [], [lim for lim in TRACE_LIMITS if not isinstance(trace[lim], SpecNotMetError)]
    for lim in (*TRACE_LIMITS, None):
        d = trace[lim]
        label = "none (ideal actuator)" if lim is None else f"{lim / 1e3:g}"
        if isinstance(d, SpecNotMetError):
            rows.append((label, None, None, None, None, None, None, f"infeasible: {d}"))
            continue
        rows.append((label, d.gains["kp"], d.gains["kd"], np.degrees(d.info["rms"]),
                     d.info["overshoot_pct"], d.info["settling_time"], d.info["peak_force"] / 1e3,
                     _what_sets(d)))
    rep.table(["force limit [kN]", "Kp [N·m/rad]", "Kd [N·m·s/rad]", "RMS roll [deg]",
               "overshoot [%]", "settling [s]", "peak force [kN]", "what sets the gains"], rows,
              caption="The minimum-RMS PD against the actuator's peak-force limit (same seed, "
                      "same overshoot and settling limits; a limit above the ideal actuator's "
                      "peak force is inactive and leaves its gains).  'The upper Kp bound' "
                      "means the tuning ended within 1 % of the search range's end: not an "
                      "optimum.  A limit counts as setting the gains when it is met within 1 %.")
    if finite:
        ref = {} if isinstance(ideal, SpecNotMetError) else {
            "gain": {"Kp, ideal actuator (on the bound)": ideal.gains["kp"]},
            "RMS roll [deg]": {"ideal actuator": np.degrees(ideal.info["rms"])}}
        ref.setdefault("gain", {}).update({"004's Kp": SEED_GAINS[0], "004's Kd": SEED_GAINS[1]})
        rep.figure(plot_trace(
            [lim / 1e3 for lim in finite],
            {"gain": {"Kp [N·m/rad]": [trace[lim].gains["kp"] for lim in finite],
                      "Kd [N·m·s/rad]": [trace[lim].gains["kd"] for lim in finite]},
             "RMS roll [deg]": {"tuned": [np.degrees(trace[lim].info["rms"]) for lim in finite]},
             "peak force [kN]": {"reached": [trace[lim].info["peak_force"] / 1e3
                                             for lim in finite],
                                 "limit": [lim / 1e3 for lim in finite]}},
            "actuator peak-force limit [kN]", refs=ref, logy=("gain",),
            title="Minimum-RMS PD gains against the actuator force limit"),
            "Tuned gains, RMS roll and peak force against the force limit; dashed: the "
            "ideal actuator's optimum and 004's gains.")
    if not isinstance(ideal, SpecNotMetError):
        rep.text(
            f"With an ideal actuator the tuning ends at Kp = {ideal.gains['kp']:.4g} N·m/rad "
            f"({'on' if ideal.info['on_bound'] else 'not on'} the search bound 1e6), Kd = "
            f"{ideal.gains['kd']:.4g} N·m·s/rad, pinned by {_what_sets(ideal)}; its peak "
            f"force is {ideal.info['peak_force'] / 1e3:.3g} kN, so every limit above that "
            "leaves the gains on the bound.")
    # ---- what 004's interior answer would need (stated, not fitted)
    try:
        at_seed_force = tune_pd(p, force_max=seed_force, name="pd_seed_force", **tune_kw)
    except SpecNotMetError as err:
        at_seed_force = err
    need = [
        f"004's gains (Kp {SEED_GAINS[0]:g}, Kd {SEED_GAINS[1]:g}) settle in "
        f"{long_seed.settling_time:.3g} s in our model (final value from the DC gain; at "
        f"{WINDOW[1]:g} s the roll is at {100 * np.interp(WINDOW[1], seed_run.t, seed_run['roll']) / long_seed.final_value:.1f} % "
        "of it), so they fail the 2 % / 2 s spec they were tuned to meet: they would need a "
        f"settling limit of at least {long_seed.settling_time:.3g} s.",
        f"Their own indicial response needs a peak force of {seed_force / 1e3:.3g} kN and "
        f"{seed_rate / 1e6:.3g} MN/s.",
    ]
    if not isinstance(at_seed_force, SpecNotMetError):
        need.append(
            f"Under that same peak force ({seed_force / 1e3:.3g} kN) and 004's overshoot and "
            f"settling limits, the minimum-RMS gains are Kp = {at_seed_force.gains['kp']:.4g}, "
            f"Kd = {at_seed_force.gains['kd']:.4g} ({_what_sets(at_seed_force)}), RMS roll "
            f"{np.degrees(at_seed_force.info['rms']):.3g}° against "
            f"{np.degrees(rms(seed_run.t, seed_run['roll'], WINDOW)):.3g}° for 004's gains: a "
            "force limit alone does not make 004's point the optimum.  It would need another "
            "objective or a model whose roll settles faster at those gains (004's ADAMS car "
            "has bushings and a non-linear tyre we do not model).")
    rep.text("What 004's interior answer would need (we do not fit to it):")
    rep.bullets(need)
    on_bound_note = (" The tuning ended on a search bound (within 1 %): not an interior optimum."
                     if pd.info["on_bound"] else "")
    rep.compare("pd.kp", "tuned proportional gain (roll)", "N·m/rad", pd.gains["kp"], SEED_GAINS[0],
                f"minimum RMS under a {FORCE_LIMIT / 1e3:g} kN peak-force limit (our assumption; "
                f"set by {_what_sets(pd)}); 004's gains fail its own settling spec in our "
                "model (see the table)" + on_bound_note, bounds=GAIN_BOUNDS)
    rep.compare("pd.kd", "tuned derivative gain (roll)", "N·m·s/rad", pd.gains["kd"],
                SEED_GAINS[1], "tuned jointly with Kp; with 004's Kp and Kd our model settles in "
                f"{long_seed.settling_time:.3g} s, outside the 2 s spec", bounds=GAIN_BOUNDS)
    rep.compare("pd.on_bound", "tuned gains within 1 % of a search bound (1 yes, 0 no)", "-",
                float(pd.info["on_bound"]), None, "")
    rep.compare("pd.overshoot_pct", "overshoot of the tuned loop", "%", pd.info["overshoot_pct"],
                None, "004 states only the limit (5 %)")
    rep.compare("pd.settling_s", "2 % settling time of the tuned loop", "s",
                pd.info["settling_time"], None,
                "final value from the loop's DC gain; 004 states only the limit (< 2 s); "
                f"a run until settled gives {long_tuned.settling_time:.4g} s")
    rep.compare("pd.peak_force_n", "peak actuator force of the tuned indicial response", "N",
                pd.info["peak_force"], None, f"limit {FORCE_LIMIT:g} N (our assumption)")
    rep.compare("pd.seed_settling_s", "2 % settling time with 004's gains (run until settled)",
                "s", long_seed.settling_time, None,
                "004 claims < 2 s for these gains; in the 3 s window they are not settled")
    if not isinstance(ideal, SpecNotMetError):
        rep.compare("pd.ideal.kp", "minimum-RMS Kp with an ideal actuator", "N·m/rad",
                    ideal.gains["kp"], None, "", bounds=GAIN_BOUNDS)
        rep.compare("pd.ideal.on_bound", "ideal-actuator tuning on a search bound (1 yes, 0 no)",
                    "-", float(ideal.info["on_bound"]), None, "")
    rep.add_specs(evaluate_specs(pd, [Stable(), *step_specs, ForceLimit(FORCE_LIMIT, step)]))

    # ---------------------------------------------------------- cascade
    rep.section("Cascade SAS over the left-wheel bump (table 1)")
    active = pd_cascade(car_model(car), {"roll": (pd.gains["kp"], pd.gains["kd"]),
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
        if key == "active":
            note += (f", with the PD tuned under our {FORCE_LIMIT / 1e3:g} kN force limit "
                     "(the gains, and so these figures, depend on that limit: see the trace)")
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
    add_design_modes(rep, {"PD (roll loop)": pd, "cascade SAS": active}, passive=modes(car),
                     params=car)
    rep.add_specs(evaluate_specs(active.closed_loop, [
        RmsLimit("roll", rms(runs["passive"].t, runs["passive"]["roll"], WINDOW), bump, WINDOW)]))
    rep.add_specs(evaluate_specs(active.closed_loop, [ForceLimit(FORCE_LIMIT, bump)],
                                 prefix="cascade"))

    # ---------------------------------------------------------- Bode
    rep.section("Frequency response (fig. 20)")
    add_bode(rep, {"passive": p, "active": active.closed_loop}, "road_left", "roll",
             "Left road displacement to body roll [rad/m].")
    res = resonance(active.closed_loop, "road_left", "roll")  # RESONANCE_PROMINENCE_DB
    fine = resonance(active.closed_loop, "road_left", "roll", prominence_db=1e-6)
    rep.compare("bode.has_resonance", "the active system's |G| has an interior maximum that "
                f"stands out by {res.prominence_db:g} dB (1 yes, 0 no)", "-",
                float(res.has_resonance), None,
                f"searched {res.f_range[0]:.3g}-{res.f_range[1]:.3g} Hz: {res.describe()}")
    rep.compare("bode.dc_gain_db", "DC gain of the active system (left road -> roll)", "dB",
                res.dc_gain_db, None, "the static roll per metre of left-wheel lift")
    top_db = max([res.dc_gain_db] + [20 * np.log10(g) for _, g in fine.peaks])
    rep.compare("bode.max_db", "largest |G| of the active system (left road -> roll) over "
                "the searched range", "dB", top_db, -18.0,
                "004's '-18 dB resonance' against our largest level, {pct} (levels compare "
                "as dB differences); 004 does not say which input and output its Bode plot "
                "shows, ours is left road -> roll")
    if res.has_resonance:
        rep.compare("bode.peak_db", "resonance peak of the active system", "dB", res.peak_db,
                    -18.0, "004 does not say which input and output its Bode plot shows; ours "
                    f"is left road -> roll, an interior maximum at {res.peak_hz:.3g} Hz "
                    f"({{pct}}){'; the curve is higher at DC' if res.peak_gain < res.dc_gain else ''}")
        rep.compare("bode.peak_hz", "frequency of the resonance peak", "Hz", res.peak_hz, None,
                    "refined by a bounded scalar search between grid points")
    else:
        bump = ("" if not fine.has_resonance else
                f" Its largest interior maximum, {fine.peak_db:.3g} dB at {fine.peak_hz:.3g} "
                f"Hz, is {fine.peak_db - res.dc_gain_db:+.2f} dB from the DC level: a "
                "shoulder on a flat curve, not a resonance.")
        rep.text(f"The active left-road-to-roll curve has no maximum that stands out by "
                 f"{res.prominence_db:g} dB (half power: the prominence a resonance needs "
                 "here), so "
                 "004's '-18 dB resonance' has no counterpart in our model; the DC gain is "
                 f"{res.dc_gain_db:.3g} dB, {res.dc_gain_db + 18.0:+.2f} dB from 004's "
                 "-18 dB." + bump)


    add_nonlinear_section(rep, {"passive": None, "pd_cascade": active}, car,
                          roads.CubicStepBump(0.05, 0.25, domain="time"), runs["passive"].t,
                          limits=typical_limits(car), right=None, headline="roll",
                          road_label="the 50 mm left-wheel bump")
    add_implementation_section(rep, {"pd_cascade": active},
                               roads.CubicStepBump(0.05, 0.25, domain="time"), WINDOW[1],
                               record=False, per_decade=3 if fast else 12, right=None,
                               heading="From design to the car: the cascade PD measured, "
                                       "sampled and its margins")
    return rep.write(out_dir)


def _what_sets(design) -> str:
    """Which limits (within 1 %) and search bounds pin a tuned PD."""
    words = {"overshoot": "overshoot 5 %", "settling": "settling 2 s",
             "peak_force": "peak force", "peak_force_rate": "force rate"}
    parts = [words[k] for k in design.info["active_constraints"]]
    parts += [f"the {side} {gain.capitalize()} bound"
              for gain, side in design.info["bound_active"].items() if side]
    return ", ".join(parts) or "an interior minimum"


if __name__ == "__main__":
    main()
