"""Comparison: controller families on one quarter car and one full car over one road.

Passive, ideal skyhook, PD (tuned by study 004's minimum-RMS method), cascade SAS
with input decoupling, LQR (Bryson weights) and constrained H-infinity state
feedback (stroke, tyre-load and force limits as energy-to-peak constraints), each on
study 002's quarter car and study 000's full car (with seat, no absorber), all over
the same ISO 8608 class C road at 72 km/h: RMS body acceleration (comfort), RMS
suspension travel (working space), RMS dynamic tyre-load ratio (road holding) and
peak actuator force, in one table and one trade-off plot per car.
"""

from __future__ import annotations

import numpy as np

from suspctl import presets, roads
from suspctl.analysis import rms
from suspctl.design import (PeakConstraint, SasGains, hinf_state_feedback, idt_for, lqr_design,
                            pd_cascade, skyhook_design, sas_design, tune_pd)
from suspctl.plants import plant
from suspctl.plotting import plot_scatter
from suspctl.signals import base_of
from suspctl.report import Report, add_parameters
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.sim import time_vector
from suspctl.specs import ForceLimit, Scenario, Stable, TyreLoadRatio, evaluate_specs

STUDY = "comparison"
SEED = 7
SPEED = 20.0  # m/s (72 km/h)
STROKE = 0.08  # m, travel limit used by LQR weights and the H-infinity constraints
FORCE = 2500.0  # N, actuator limit (per corner)
ENERGY = {"quarter": 0.01, "full": 1e-4}  # H-inf design energy bounds (road vel / road disp)
ZETA_SKY = 0.7


def _modal(params):
    """(mass or inertia, stiffness) of each body mode seen through the suspension."""
    from suspctl.analysis import modes
    from suspctl.plants import mechanics

    m = mechanics(params)
    an = modes(params)
    out = {}
    for mode in idt_for(params).modes:
        if mode == "warp":
            continue
        k = m.dofs.index(mode)
        inertia = m.mass[k, k]
        w = 2 * np.pi * an.find(mode, which="undamped").frequency_hz
        out[mode] = (inertia, inertia * w**2)
    return out


def designs_for(params, label, fast):
    """The six families for one car; returns ``{family: closed loop}`` and notes."""
    p = plant(params)
    loops = {"passive": p}
    notes = {}
    corners = params.corners if hasattr(params, "corners") else {"": params.corner}
    modal = _modal(params)
    # ideal skyhook: zeta 0.7 on the corner's share of the body
    share = params.sprung_mass / len(corners)
    c_sky = {("force" if c == "" else f"force_{c}"):
             2 * ZETA_SKY * np.sqrt(corner.spring_stiffness * share)
             for c, corner in corners.items()}
    found = {"skyhook": skyhook_design(p, c_sky)}
    loops["skyhook"] = found["skyhook"].closed_loop
    notes["skyhook"] = (f"c_sky = 2·{ZETA_SKY}·sqrt(k·m_s/n) per corner "
                        f"({', '.join(f'{v:.0f}' for v in c_sky.values())} N·s/m)")
    # PD on heave by the 004 method; pitch/roll gains scaled by inertia/mass
    idt = idt_for(params)
    step_inputs = [n for n in p.input_labels if n.startswith("road")]
    pd = tune_pd(p, measurement="heave", actuators=idt.actuators,
                 output_map=idt.T[:, idt.modes.index("heave")], response="heave",
                 step_input=step_inputs[0], step_height=0.1, window=(0.0, 3.0),
                 maxiter=12 if fast else 40, popsize=8 if fast else 10, seed=SEED,
                 bounds=((1.0, 1e6), (1.0, 1e6)))
    kp, kd = pd.gains["kp"], pd.gains["kd"]
    m_body = modal["heave"][0]
    pd_gains = {mode: (kp * inertia / m_body, kd * inertia / m_body)
                for mode, (inertia, _) in modal.items()}
    found["PD"] = pd_cascade(params, p, pd_gains)
    loops["PD"] = found["PD"].closed_loop
    notes["PD"] = (f"heave PD tuned on a 0.1 m step under {step_inputs[0]}: Kp = {kp:.3g} N/m, "
                   f"Kd = {kd:.3g} N·s/m (pitch/roll gains scaled by inertia/mass)")
    # SAS: skyhook (zeta 0.7) and a small spring on each body mode, extra ride damping
    gains = SasGains(attitude={mode: (0.05 * k, 2 * ZETA_SKY * np.sqrt(k * inertia))
                               for mode, (inertia, k) in modal.items()},
                     ride={c: (0.0, 0.2 * corner.damping) for c, corner in corners.items()})
    found["SAS"] = sas_design(params, p, gains, "both")
    loops["SAS"] = found["SAS"].closed_loop
    notes["SAS"] = ("attitude: spring 5 % of each mode's stiffness, skyhook ζ = 0.7; ride: "
                    "20 % extra damping per corner")
    # LQR with Bryson weights (1 / allowed value²)
    w = {"heave_acc": 1.0}
    loads = params.static_wheel_loads() if hasattr(params, "static_wheel_loads") else \
        {"": params.static_wheel_load}
    for c, corner in corners.items():
        sfx = f"_{c}" if c else ""
        w[f"travel{sfx}"] = 1 / STROKE**2
        w[f"tyre_defl{sfx}"] = 1 / (loads[c] / corner.tyre_stiffness) ** 2
    for extra in ("pitch_acc", "roll_acc"):
        if extra in p.output_labels:
            w[extra] = 1.0
    found["LQR"] = lqr_design(p, w, force_weight=1 / FORCE**2)
    loops["LQR"] = found["LQR"].closed_loop
    notes["LQR"] = "Bryson weights: 1/(1 m/s²)², 1/stroke², 1/(static tyre deflection)², 1/F_max²"
    # H-infinity with peak constraints
    if label == "quarter":
        pv = plant(params, road="velocity")
        E = ENERGY["quarter"]
        cons = [PeakConstraint("travel", STROKE, E),
                PeakConstraint("tyre_defl", loads[""] / params.tyre_stiffness, E),
                PeakConstraint("force", FORCE, E)]
        h = hinf_state_feedback(pv, ["road_vel"], {"heave_acc": 1.0, "force": 1e-4},
                                constraints=cons)
        notes["H∞"] = (f"velocity input, z = [heave_acc; 1e-4 F], stroke/tyre/force limits for "
                       f"road-velocity energy <= {E} m²/s; achieved γ = {h.gamma_achieved:.4g}")
    else:
        E = ENERGY["full"]
        cons = [PeakConstraint(f"travel_{c}", STROKE, E) for c in corners]
        cons.append(PeakConstraint("force", FORCE, E))
        h = hinf_state_feedback(p, [f"road_{c}" for c in corners],
                                {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
                                 "force": 1e-3}, constraints=cons)
        notes["H∞"] = (f"displacement input (no road-warp integrator), stroke and force limits "
                       f"for road-displacement energy <= {E} m²·s; tyre load checked in "
                       f"simulation; achieved γ = {h.gamma_achieved:.4g}")
    loops["H∞"] = h.closed_loop
    found["H∞"] = h
    return loops, notes, loads, found


def nonlinear_designs(params, found):
    """Every family, plus semi-active (clipped) skyhook, groundhook and LQR through
    damper bounds and an anti-windup PD, for "Beyond the linear model"."""
    from suspctl.design import groundhook_design

    label = "quarter" if not hasattr(params, "corners") else "full"
    ids = {"skyhook": "skyhook", "PD": "pd", "SAS": "sas", "LQR": "lqr", "H∞": "hinf"}
    lim = typical_limits(params)
    corners = params.corners if hasattr(params, "corners") else {"": params.corner}
    c_pass = float(np.mean([c.damping for c in corners.values()]))
    semi = lim.semi_active(0.2 * c_pass, 3.0 * c_pass)
    ground = groundhook_design(found["skyhook"].plant, 0.5 * c_pass)
    out = {f"passive.{label}": None}
    out.update({f"{ids[k]}.{label}": d for k, d in found.items()})
    out[f"groundhook.{label}"] = ground
    out[f"skyhook_semi_active.{label}"] = (found["skyhook"], semi)
    out[f"groundhook_semi_active.{label}"] = (ground, semi)
    out[f"lqr_semi_active.{label}"] = (found["LQR"], semi)
    out[f"pd_anti_windup.{label}"] = (found["PD"], lim.saturation_aware())
    return out


def metrics(res, loads):
    t = res.t
    travel = [n for n in res.output_names if base_of(n) == "travel"]
    tyre = [n for n in res.output_names if base_of(n) == "tyre_force"]
    force = [n for n in res.output_names if base_of(n) == "force"]
    ratio = [rms(t, res[n]) / loads[n[len("tyre_force"):].lstrip("_")] for n in tyre]
    return {"rms_heave_acc": rms(t, res["heave_acc"]),
            "rms_travel": max(rms(t, res[n]) for n in travel),
            "rms_tyre_load_ratio": max(ratio),
            "peak_force": max((float(np.abs(res[n]).max()) for n in force), default=0.0)}


def main(out_dir="reports", fast: bool = False):
    cars = {"quarter": presets.get("study002"), "full": presets.get("study000")}
    rep = Report(STUDY, "Controller families on one quarter car and one full car",
                 "suspctl comparison of designs on the seeds' cars (no published figures)",
                 seed=SEED, summary=[
                     "Six controller families, each designed by its own rule on the same car, "
                     "driven over the same random road. RMS travel and tyre-load ratio are of "
                     "the worst corner; peak force of the largest actuator."])
    duration = 8.0 if fast else 20.0
    left = roads.ISO8608("C", seed=SEED, fade_in=5.0)
    right = roads.ISO8608("C", seed=SEED + 1, fade_in=5.0)
    rep.add_assumptions([
        f"Road: ISO 8608 class C, {SPEED * 3.6:.0f} km/h, {duration:g} s, 5 m fade-in; the "
        f"full car's tracks independent (seeds {SEED}, {SEED + 1}) with wheelbase delay.",
        f"Stroke limit {STROKE} m and actuator limit {FORCE:g} N (for the LQR weights and "
        "H-infinity constraints); gains of skyhook, SAS and LQR follow stated rules, not "
        "tuning.",
    ])
    for label, preset in cars.items():
        add_parameters(rep, preset, heading=f"{label} car: {preset.name}")
        params = preset.params
        loops, notes, loads, found = designs_for(params, label, fast)
        sc_kwargs = dict(duration=duration, speed=SPEED)
        if label == "full":
            sc_kwargs.update(wheelbase=params.wheelbase, right=right)
        sc = Scenario(f"ISO 8608 class C at {SPEED * 3.6:.0f} km/h", left, **sc_kwargs)
        rows, points, sizes = [], {}, {}
        rep.section(f"{label} car: results")
        rep.bullets([f"{k}: {v}" for k, v in notes.items()])
        for family, loop in loops.items():
            res = sc.run(loop)
            m = metrics(res, loads)
            fid = {"passive": "passive", "skyhook": "skyhook", "PD": "pd", "SAS": "sas",
                   "LQR": "lqr", "H∞": "hinf"}[family]
            for key, unit in (("rms_heave_acc", "m/s²"), ("rms_travel", "m"),
                              ("rms_tyre_load_ratio", "-"), ("peak_force", "N")):
                rep.compare(f"{fid}.{label}.{key}", f"{family} ({label} car): {key}", unit, m[key])
            rows.append((family, m["rms_heave_acc"], m["rms_travel"], m["rms_tyre_load_ratio"],
                         m["peak_force"]))
            points[family] = (m["rms_heave_acc"], m["rms_tyre_load_ratio"])
            sizes[family] = m["rms_travel"]
            specs = [Stable(), TyreLoadRatio(loads, sc)]
            if family != "passive":
                specs.append(ForceLimit(FORCE, sc))
            rep.add_specs(evaluate_specs(loop, specs, prefix=f"{fid}.{label}"))
        rep.table(["family", "RMS body acc [m/s²]", "RMS travel [m]",
                   "RMS tyre-load ratio [-]", "peak force [N]"], rows)
        rep.figure(plot_scatter(points, "RMS body acceleration [m/s²] (comfort)",
                                "RMS dynamic tyre-load ratio [-] (road holding)", size=sizes,
                                title=f"{label} car: comfort, road holding and travel "
                                      "(marker area ~ RMS travel)"),
                   "Lower-left is better on both axes; larger markers use more suspension "
                   "travel.")
        add_nonlinear_section(rep, nonlinear_designs(params, found), params, left,
                              time_vector(duration, 2e-3 if fast else 1e-3),
                              limits=typical_limits(params), speed=SPEED,
                              wheelbase=sc_kwargs.get("wheelbase"),
                              right=sc_kwargs.get("right", "same"),
                              heading=f"Beyond the linear model: {label} car", road_label=sc.name)
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
