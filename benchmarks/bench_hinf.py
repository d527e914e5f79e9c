"""H-infinity state-feedback designs of every model: gamma by the LMI, by Riccati
bisection, by control.hinfsyn (reported and achieved) and the independently verified
achieved norm, with the LMI's build / compile / solve times.

    python benchmarks/bench_hinf.py

control.hinfsyn's own gamma search ("hinfsyn rep./ach.") stops far from the optimum
on these plants; SLICOT's sb10ad at a stated level 0.1 % above the LMI's gamma
("sb10ad@+0.1%", achieved norm) is the meaningful cross-check.

Performance: z = [heave_acc, pitch_acc, roll_acc (where modelled), 1e-3 * force],
disturbances: every road velocity input.  The full car's road-warp integrator is
removed from the synthesis model (see suspctl.design.hinf.generalised).
"""

from __future__ import annotations

from suspctl import presets
from suspctl.design import hinf_state_feedback, hinfsyn_check, invariant_point_bound, riccati_gamma
from suspctl.plants import plant
from suspctl.signals import CORNER_SETS, road_input, signal_name

CASES = [
    ("quarter (study002)", "study002"),
    ("quarter (Sun 2011)", "sun2011_quarter_car"),
    ("pitch half (study003)", "study003"),
    ("roll half (study004)", "study004"),
    ("full car (study001)", "study001"),
]


def run(penalty: float = 1e-3):
    head = (f"{'design':<23}{'states':>7}{'LMI':>10}{'achieved':>10}{'Riccati':>10}"
            f"{'hinfsyn rep.':>13}{'hinfsyn ach.':>13}{'sb10ad@+0.1%':>13}{'build s':>9}"
            f"{'compile s':>10}"
            f"{'solve s':>9}")
    print(head)
    print("-" * len(head))
    for label, name in CASES:
        params = presets.get(name).params
        p = plant(params, road="velocity")
        dist = [n for n in p.input_labels if n.startswith("road_vel")]
        perf = {o: 1.0 for o in ("heave_acc", "pitch_acc", "roll_acc") if o in p.output_labels}
        perf["force"] = penalty
        d = hinf_state_feedback(p, dist, perf)
        total = d.timings["wall_s"]
        ric = riccati_gamma(d.generalised)
        try:
            hs = hinfsyn_check(d.generalised)
            rep, ach = f"{hs['gamma_reported']:.5g}", f"{hs['gamma_achieved']:.5g}"
        except Exception as err:  # noqa: BLE001 -- slycot missing or hinfsyn failure: say so
            rep, ach = "n/a", type(err).__name__
        try:  # SLICOT at a stated level just above the LMI's gamma: must achieve <= it
            at = f"{hinfsyn_check(d.generalised, gamma=1.001 * d.gamma_lmi)['gamma_achieved']:.5g}"
        except Exception as err:  # noqa: BLE001 -- print the failure's name
            at = type(err).__name__
        tm = d.timings
        print(f"{label:<23}{d.generalised.n:>7}{d.gamma_lmi:>10.5g}{d.gamma_achieved:>10.5g}"
              f"{ric:>10.5g}{rep:>13}{ach:>13}{at:>13}{tm['build_s']:>9.3f}{tm.get('compile_s', float('nan')):>10.3f}"
              f"{tm['solve_s']:>9.3f}   (total {total:.2f} s)")
        if name in ("study002", "sun2011_quarter_car"):
            b = invariant_point_bound(params)
            print(f"{'':<23}invariant-point bound on heave_acc/road_vel: {b['bound']:.5g} at "
                  f"{b['frequency_hz']:.3g} Hz (tyre damping {b['tyre_damping_ignored']:g} "
                  "N·s/m ignored)")


def constrained_designs():
    """The comparison study's constrained designs (designs/comparison.py): the quarter
    car of study 002 (road velocity, energy 0.01 m²/s; stroke 0.08 m, static tyre
    deflection, 2500 N) and the full car (displacement-input plant on deflection
    coordinates, road-velocity energy 0.04 m²/s; stroke 0.08 m and 2500 N per corner) of study 000 and, with the same set, study 001.
    Prints the LMI bound, the achieved γ, the unconstrained optimum and each limit
    beside its exact worst-case peak (closed-loop Gramian)."""
    from suspctl.design import PeakConstraint

    corners = CORNER_SETS["full"]
    cases = []
    q = presets.get("study002").params
    E = 0.01
    cases.append(("quarter (study002)", plant(q, road="velocity"), ["road_vel"],
                  {"heave_acc": 1.0, "force": 1e-4},
                  [PeakConstraint("travel", 0.08, E),
                   PeakConstraint("tyre_defl", q.static_wheel_loads()[""] / q.tyre_stiffness, E),
                   PeakConstraint("force", 2500.0, E)]))
    for name in ("study000", "study001"):
        # displacement-input plant, designed on deflection coordinates (the default): the
        # road enters as its velocity, energy 0.04 m^2/s as in designs/comparison.py
        cons = [PeakConstraint(signal_name("travel", c), 0.08, 0.04) for c in corners]
        cons.append(PeakConstraint("force", 2500.0, 0.04))
        cases.append((f"full car ({name})", plant(presets.get(name).params),
                      [road_input(c) for c in corners],
                      {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0, "force": 1e-3},
                      cons))
    print("\nconstrained designs (peak limits for a bounded disturbance energy E)")
    for label, p, dist, perf, cons in cases:
        free = hinf_state_feedback(p, dist, perf)
        d = hinf_state_feedback(p, dist, perf, constraints=cons)
        total = d.timings["wall_s"]
        tm = d.timings
        print(f"{label}: LMI bound {d.gamma_lmi:.5g}, achieved {d.gamma_achieved:.5g} "
              f"(bound/achieved - 1 = {d.gamma_lmi / d.gamma_achieved - 1:+.2%}), "
              f"unconstrained optimum {free.gamma_achieved:.5g}; build {tm['build_s']:.3f} s, "
              f"compile {tm.get('compile_s', float('nan')):.3f} s, solve {tm['solve_s']:.3f} s "
              f"(total {total:.2f} s)")
        for sig, pk in d.peaks.items():
            print(f"    {sig:<12} limit {pk['limit']:<10.5g} worst-case peak "
                  f"{pk['worst_case']:<10.5g} ({pk['worst_case'] / pk['limit']:.1%} of the "
                  f"limit, E = {pk['energy']:g})")


def output_feedback_benchmark():
    """Full-order output feedback on the weighted quarter-car benchmark (study 002's
    car, actuator lag, shaped road, weighted command, two noisy measurements; 9
    states) for three comfort/handling blends: the LMI bound, the achieved norm, the
    two-Riccati (DGKF) optimum, the full-information lower bound and hinfsyn."""
    import control
    import numpy as np

    from suspctl.analysis.norms import hinf_norm
    from suspctl.design import (
        hinf_output_feedback,
        riccati_gamma_output,
        weighted_quarter_car,
    )
    from suspctl.design.hinf.generalised import GeneralisedPlant

    print("\noutput feedback, weighted quarter car (study002), 9 states, y = [travel, heave_acc]")
    head = (f"{'beta':>6}{'LMI':>11}{'achieved':>11}{'DGKF opt.':>11}{'ach./opt.-1':>13}"
            f"{'full-info':>11}{'hinfsyn ach.':>14}{'sb10ad@+0.1%':>14}{'time s':>8}")
    print(head)
    for beta in (0.01, 0.5, 0.99):
        problem = weighted_quarter_car(presets.get("study002").params, beta)
        gp = problem.generalised()
        opt = riccati_gamma_output(gp, rtol=1e-8)
        fi = riccati_gamma(GeneralisedPlant(gp.A, gp.B1, gp.B2, gp.C1, gp.D11, gp.D12, gp.states,
                                            gp.disturbances, gp.controls, gp.performance))
        B = np.hstack([gp.B1, gp.B2])
        C = np.vstack([gp.C1, gp.C2])
        D = np.block([[gp.D11, gp.D12], [gp.D21, gp.D22]])
        try:
            hs = f"{hinf_norm(control.hinfsyn(control.ss(gp.A, B, C, D), 2, 1)[1])[0]:.6g}"
        except Exception as err:  # noqa: BLE001 -- slycot missing or hinfsyn failure: say so
            hs = type(err).__name__
        try:  # SLICOT's sb10ad at a level 0.1 % above the two-Riccati optimum
            import slycot

            out = slycot.sb10ad(gp.n, B.shape[1], C.shape[0], 1, 2, 1.001 * opt, gp.A, B, C, D,
                                job=4)
            at = f"{hinf_norm(control.ss(*out[5:9]))[0]:.6g}"
        except Exception as err:  # noqa: BLE001 -- print the failure's name
            at = type(err).__name__
        d = hinf_output_feedback(**problem.kwargs())
        dt = d.timings["wall_s"]
        print(f"{beta:>6g}{d.gamma_lmi:>11.6g}{d.gamma_achieved:>11.6g}{opt:>11.6g}"
              f"{d.gamma_achieved / opt - 1:>+13.3%}{fi:>11.6g}{hs:>14}{at:>14}{dt:>8.2f}")


if __name__ == "__main__":
    run()
    constrained_designs()
    output_feedback_benchmark()
