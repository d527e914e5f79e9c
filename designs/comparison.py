"""Comparison: controller families on one quarter car and one full car, each tuned to
the same limits before it is ranked.

Passive, ideal skyhook, PD (tuned by study 004's minimum-RMS method), cascade SAS
with input decoupling, LQR (Bryson weights) and H-infinity state feedback on the
LQR's own weighted output (the central Riccati controller 5 % above the optimal γ),
on study 002's quarter car over an ISO 8608 class C road and on study 000's full car
(with seat, no absorber) over class B -- on class C the passive full car already lifts
a wheel, so class C is its stress case: the same designs, checked, not re-tuned --,
at 72 km/h.

A design is compared only under the same rules: one limit set (peak stroke 0.08 m,
peak dynamic tyre-load ratio < 1 -- the wheel stays on the road --, peak actuator
force 2500 N per corner).  Every active family is a one-parameter family (skyhook
coefficient, PD and SAS gains, LQR and H-infinity comfort weight) tuned by
:func:`suspctl.design.tune_to_limits` on the ranking road itself, in both modes: the
most comfortable member that meets every limit, with what stopped the search (a
limit, an interior comfort optimum, or the end of the family's range).  A family with
no member inside the limits is shown, marked outside the limits, and not ranked.
Reported per design and car: RMS body acceleration (comfort), RMS travel, RMS and
peak tyre-load ratio, peak force, whether the limits hold (``within_limits``), and
for H-infinity its certified γ, achieved norm and (quarter car) the invariant-point
floor of its channel.
"""

from __future__ import annotations

import numpy as np

from suspctl import presets, roads
from suspctl.analysis import rms
from suspctl.design import (
    LimitSet,
    hinf_state_feedback,
    invariant_point_bound,
    lqr_design,
    pd_cascade,
    rules,
    sas_design,
    simulate_scenario,
    skyhook_design,
    tune_to_limits,
)
from suspctl.errors import InfeasibleDesignError, SolverError, UnstableSystemError, unknown
from suspctl.model import car_model
from suspctl.plants import plant, static_tyre_loads
from suspctl.plotting import plot_limits, plot_scatter
from suspctl.report import (
    Report,
    add_design,
    add_design_modes,
    add_parameters,
    add_spec_table,
    lift_off_note,
)
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.report.preview_rows import add_preview_rows
from suspctl.signals import base_of, corner_of, road_input
from suspctl.sim import time_vector
from suspctl.specs import (
    ForceLimit,
    PeakTravel,
    Scenario,
    Stable,
    TyreLoadRatio,
    evaluate_specs,
)

STUDY = "comparison"
#: About how long the full run takes on one core [s] (every family tuned on two
#: cars): parallel runs of `suspctl report` start it first.
RUN_SECONDS = 100
SEED = 7
SPEED = 20.0  # m/s (72 km/h)
STROKE = 0.08  # m, travel limit
FORCE = 2500.0  # N, actuator limit (per corner)
LIMITS = LimitSet(stroke=STROKE, force=FORCE, tyre_load_ratio=1.0)
# ISO 8608 road class of each car's ranking.  The full car (study 000's, soft tyres) lifts a
# wheel on class C even passive (peak tyre-load ratio 1.22), so it is ranked on class B and
# class C is kept as its stress case (the same designs, checked, not re-tuned)
ROAD_CLASS = {"quarter": "C", "full": "B"}
STRESS_CLASS = {"full": "C"}
HINF_MARGIN = 0.05  # the H-inf design's gamma above the Riccati optimum (relative)
ZETA_SKY = 0.7
WASHOUT = 2.0  # s, washout on the absolute attitude of PD and SAS (no static force)
# a scale at which the family has no (stable, solvable) design counts as infeasible
NO_DESIGN = (InfeasibleDesignError, SolverError, UnstableSystemError)
FIDS = {"passive": "passive", "skyhook": "skyhook", "PD": "pd", "SAS": "sas", "LQR": "lqr",
        "H∞": "hinf"}


def families_for(params, label, fast):
    """The families for one car: ``{family: (build(scale), bounds, note)}`` (passive:
    ``build`` ignores the scale), and the static tyre loads."""
    model = car_model(params)
    p = model.plant
    loads = static_tyre_loads(params)  # the car's own equilibrium, not the lever rule
    out = {"passive": (lambda s: p, None, "the car's own springs and dampers")}
    # ideal skyhook: zeta 0.7 on the corner's share of the body, times the scale
    c_sky = rules.skyhook_coefficients(model, ZETA_SKY)
    out["skyhook"] = (lambda s: skyhook_design(p, {a: s * c for a, c in c_sky.items()}),
                      (0.05, 20.0),
                      f"c_sky = scale·2·{ZETA_SKY}·sqrt(k·m_s/n) per corner (scale 1: "
                      f"{', '.join(f'{v:.0f}' for v in c_sky.values())} N·s/m)")
    # PD on heave by the 004 method; pitch/roll gains scaled by inertia/mass
    pd = rules.heave_pd(model, maxiter=12 if fast else 40, popsize=8 if fast else 10,
                        seed=SEED)
    kp, kd = pd.gains["kp"], pd.gains["kd"]
    out["PD"] = (lambda s: pd_cascade(model, rules.pd_mode_gains(model, kp, kd, scale=s),
                                      washout=WASHOUT),
                 (1e-3, 2.0),
                 f"heave PD tuned on a 0.1 m step under {pd.info['step_input']} (scale 1): Kp = "
                 f"{kp:.3g} N/m, Kd = {kd:.3g} N·s/m (pitch/roll gains scaled by "
                 f"inertia/mass), attitude washed out with T = {WASHOUT:g} s")
    # SAS: skyhook (zeta 0.7) and a small spring on each body mode, extra ride damping
    out["SAS"] = (lambda s: sas_design(model, rules.sas_gains(model, ZETA_SKY, scale=s),
                                       "both", washout=WASHOUT),
                  (0.05, 20.0),
                  "scale x (attitude: spring 5 % of each mode's stiffness, skyhook ζ = 0.7; "
                  f"ride: 20 % extra damping per corner); attitude washed out, T = {WASHOUT:g} s")
    # LQR with Bryson weights (1 / allowed value²) and a comfort weight = the scale
    out["LQR"] = (lambda s: lqr_design(p, rules.bryson_weights(model, STROKE, comfort=s),
                                       force_weight=1 / FORCE**2),
                  (1e-3, 1e2),
                  "Bryson weights 1/stroke², 1/(static tyre deflection)², 1/F_max², comfort "
                  "weight ρ = scale on body accelerations [1/(m/s²)²]; on deflection "
                  "coordinates (no static force after a road step)")
    # H-infinity on the LQR's own weighted output (Bryson's rule, the square roots of its
    # weights), so the two optimal families differ only in the norm they minimise
    if label == "quarter":
        hp, dist = plant(params, road="velocity"), ["road_vel"]
    else:
        hp, dist = p, [road_input(c) for c in params.corners]

    def hinf(s):
        return hinf_state_feedback(hp, dist, hinf_weights(model, s), method="riccati",
                                   gamma_margin=HINF_MARGIN)

    note = ("z = [sqrt(ρ)·body accelerations; travel/stroke; tyre deflection/static "
            "deflection; force/F_max] (the LQR's weighted output), from the road velocity"
            + ("" if label == "quarter" else " under each wheel (deflection coordinates: "
               "no static force after a road step)")
            + f"; ρ = scale; the central H∞ controller at γ = (1 + {HINF_MARGIN:g})·γ* "
            "(γ* the Riccati optimum: one controller, not a flat LMI optimum). γ is the "
            "largest gain from road velocity [m/s] to that normalised vector over frequency: "
            "a sinusoidal road velocity of amplitude 1/γ m/s at the worst frequency drives "
            "the vector to unit size (e.g. travel to the full stroke)")
    out["H∞"] = (hinf, (1e-3, 1e2), note)
    return out, loads


def hinf_weights(model, comfort: float) -> dict:
    """The H∞ performance channel: the square roots of the LQR's Bryson weights
    (comfort ``comfort`` on each body acceleration) and 1/F_max on every force."""
    w = {k: float(np.sqrt(v)) for k, v in
         rules.bryson_weights(model, STROKE, comfort=comfort).items()}
    w["force"] = 1.0 / FORCE
    return w


def nonlinear_designs(params, found):
    """Every family, plus semi-active (clipped) skyhook, groundhook and LQR through
    damper bounds and an anti-windup PD, for "Beyond the linear model"."""
    from suspctl.design import groundhook_design

    label = "quarter" if params.corners.keys() == {""} else "full"
    ids = {"skyhook": "skyhook", "PD": "pd", "SAS": "sas", "LQR": "lqr", "H∞": "hinf"}
    lim = typical_limits(params)
    semi = lim.semi_active(*rules.semi_active_damper_range(params))
    ground = groundhook_design(found["skyhook"].plant, rules.groundhook_coefficient(params))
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
    ratio = [rms(t, res[n]) / loads[corner_of(n)] for n in tyre]
    return {"rms_heave_acc": rms(t, res["heave_acc"]),
            "rms_travel": max(rms(t, res[n]) for n in travel),
            "rms_tyre_load_ratio": max(ratio),
            "peak_force": max((float(np.abs(res[n]).max()) for n in force), default=0.0)}


def stop_text(tuned) -> str:
    """What stopped one family's tuning, in words."""
    return tuned.reason


def scenario_for(params, label, road_class, duration):
    """The comparison road of one car: ISO 8608 ``road_class`` at SPEED (full car:
    independent tracks, wheelbase delay)."""
    left = roads.ISO8608(road_class, seed=SEED, fade_in=5.0)
    kw = dict(duration=duration, speed=SPEED)
    if label == "full":
        kw.update(wheelbase=params.wheelbase,
                  right=roads.ISO8608(road_class, seed=SEED + 1, fade_in=5.0))
    return Scenario(f"ISO 8608 class {road_class} at {SPEED * 3.6:.0f} km/h", left, **kw)


def main(out_dir="reports", fast: bool = False):
    cars = {"quarter": presets.get("study002"), "full": presets.get("study000")}
    rep = Report(STUDY, "Controller families on one quarter car and one full car, under one "
                 "limit set", "suspctl comparison of designs on the seeds' cars (no published "
                 "figures)", seed=SEED, summary=[
                     "Six controller families on the same car over the same random road. Each "
                     "active family is tuned to the same limits (stroke, tyre-load ratio < 1, "
                     "actuator force) before it is ranked, in both modes; the table says what "
                     "stopped each tuning. A design outside the limits is shown but not "
                     "ranked. RMS travel and tyre-load ratio are of the worst corner; peak "
                     "force of the largest actuator."])
    duration = 8.0 if fast else 20.0
    rep.add_seed(SEED, "left-track ISO 8608 road").add_seed(SEED + 1, "right-track ISO 8608 road")
    rep.add_assumptions([
        f"Roads: ISO 8608 at {SPEED * 3.6:.0f} km/h, {duration:g} s, 5 m fade-in; quarter car "
        f"class {ROAD_CLASS['quarter']}; full car class {ROAD_CLASS['full']} (on class C "
        "study 000's passive full car already lifts a wheel, so nothing could be ranked "
        "there), with class C as its stress case; the full car's tracks independent (seeds "
        f"{SEED}, {SEED + 1}) with wheelbase delay.",
        f"Limit set for every design: peak |travel| <= {STROKE} m, peak dynamic tyre load "
        f"< static load (ratio < 1), peak |force| <= {FORCE:g} N per actuator; checked by "
        "simulation on the ranking road.",
        "Each active family is one-parameter (its scale) and tuned in both modes by "
        "suspctl.design.tune_to_limits on the ranking road: log grid over the scale's range, "
        "bisection next to the first infeasible point or, where comfort has its own "
        "optimum inside the limits, as many steps narrowing it between its neighbours; "
        "the most comfortable feasible member kept. Tuning and ranking use the same road, so the ranking says which "
        "family does best when allowed exactly these limits on it. 'Stopped by' says why "
        "the search ended: a limit that the nearest member tried beside it breaks; an "
        "interior comfort optimum (the members on both sides are feasible and less "
        "comfortable, so the limits did not decide it); or the end of the family's range.",
        f"PD and SAS attitude terms act through a washout T s/(T s + 1), T = {WASHOUT:g} s "
        "(an integrated accelerometer/gyro cannot hold absolute height), so no design holds "
        "a static force after a road step.",
    ])
    for label, preset in cars.items():
        add_parameters(rep, preset, heading=f"{label} car: {preset.name}")
        params = preset.params
        fams, loads = families_for(params, label, fast)
        sc = scenario_for(params, label, ROAD_CLASS[label], duration)
        left, sc_kw = sc.road, sc.road_kwargs()
        rows, points, sizes, limit_points, ranked, loops = [], {}, {}, {}, [], {}
        spec_rows = {}
        rep.section(f"{label} car: results")
        notes = []
        for family, (build, bounds, note) in fams.items():
            fid = FIDS[family]
            if bounds is None:
                design, scale, on_bound, stopped = build(1.0), None, False, \
                    "not tuned (no parameter)"
                check = LIMITS.check(design, sc, loads)
            else:
                grid, refine = (5, 3) if fast else (9, 6)
                tuned = tune_to_limits(build, LIMITS, sc, loads, bounds=bounds, grid=grid,
                                       refine=refine, no_design=NO_DESIGN)
                design, scale, on_bound, check = (tuned.design, tuned.scale, tuned.on_bound,
                                                  tuned.check)
                stopped = stop_text(tuned)
            loop = getattr(design, "closed_loop", design)
            loops[family] = design
            res = simulate_scenario(loop, sc)
            m = metrics(res, loads)
            tuned_text = "" if scale is None else (
                f"; tuned scale {scale:.3g} (range {bounds[0]:g}-{bounds[1]:g}); stopped by: "
                f"{stopped}")
            notes.append(f"{family}: {note}{tuned_text}")
            for key, unit in (("rms_heave_acc", "m/s²"), ("rms_travel", "m"),
                              ("rms_tyre_load_ratio", "-"), ("peak_force", "N")):
                rep.compare(f"{fid}.{label}.{key}", f"{family} ({label} car): {key}", unit, m[key])
            rep.compare(f"{fid}.{label}.peak_tyre_load_ratio",
                        f"{family} ({label} car): peak dynamic tyre-load ratio", "-",
                        check.peak_tyre_load_ratio)
            rep.compare(f"{fid}.{label}.peak_travel", f"{family} ({label} car): peak |travel|",
                        "m", check.peak_travel)
            rep.compare(f"{fid}.{label}.within_limits",
                        f"{family} ({label} car): 1 if every limit holds on the road, else 0",
                        "-", 1.0 if check.within else 0.0,
                        note="" if check.within else "outside the limits ("
                        + ", ".join(check.failing) + "): not ranked")
            if scale is not None:
                rep.compare(f"{fid}.{label}.limit_scale", f"{family} ({label} car): tuned "
                            "scale of the family", "-", scale,
                            note=("on a search bound; " if on_bound else "")
                            + f"stopped by: {stopped}")
            if family == "H∞":
                g_opt = design.info["gamma_optimal"]
                rep.compare(f"hinf.{label}.gamma_lmi", f"H∞ ({label} car): certified γ, "
                            f"(1 + {HINF_MARGIN:g}) × the Riccati optimum {g_opt:.5g}", "-",
                            design.gamma_lmi)
                rep.compare(f"hinf.{label}.gamma_achieved",
                            f"H∞ ({label} car): achieved closed-loop H∞ norm (at "
                            f"{design.peak_frequency_hz:.3g} Hz)", "-", design.gamma_achieved)
                floor_text = ""
                if label == "quarter":
                    floor = invariant_point_bound(params, weight=float(np.sqrt(scale)))
                    rep.compare("hinf.quarter.gamma_floor", "H∞ (quarter car): invariant-point "
                                "floor of the channel, sqrt(ρ)·k_t/(m_s ω_t) at the wheel-hop "
                                f"frequency {floor['frequency_hz']:.4g} Hz (no force between "
                                "body and wheel moves it)", "-", floor["bound"])
                    above = g_opt / floor["bound"] - 1
                    floor_text = (
                        f" Its floor, the body-acceleration term alone at the invariant "
                        f"point ({floor['frequency_hz']:.4g} Hz), is {floor['bound']:.4g}; "
                        f"the optimum is {100 * above:.2g} % above it. "
                        + ("The channel's other terms set the worst case, so the tuning "
                           "decides γ." if above > 0.01 else
                           "At the tuned comfort weight the invariant point sets the worst "
                           "case, so γ says little beyond the floor; the design is still one "
                           "controller (the central one at the margin above γ*, a smooth "
                           "function of ρ and the weights), and the tuning shows in the rows "
                           "above, not in γ."))
                rep.text(f"H∞ ({label} car): certified γ = {design.gamma_lmi:.5g} (the Riccati "
                         f"optimum γ* = {g_opt:.5g} plus {HINF_MARGIN:.0%}), achieved "
                         f"{design.gamma_achieved:.5g} at {design.peak_frequency_hz:.3g} Hz: "
                         "the worst-case gain from road velocity [m/s] to the normalised "
                         "vector [sqrt(ρ)·acceleration, travel/stroke, tyre deflection/static "
                         "deflection, force/F_max]." + floor_text)
            status = "within" if check.within else "outside: " + ", ".join(check.failing)
            rows.append((family, m["rms_heave_acc"], m["rms_travel"], m["rms_tyre_load_ratio"],
                         check.peak_tyre_load_ratio, check.peak_travel, m["peak_force"], status,
                         stopped, lift_off_note(check.peak_tyre_load_ratio, "peak ratio") or "—"))
            if check.within:
                ranked.append((m["rms_heave_acc"], family))
            points[family] = (m["rms_heave_acc"], m["rms_tyre_load_ratio"])
            sizes[family] = m["rms_travel"]
            limit_points[family] = (m["rms_heave_acc"], check.worst, check.within)
            specs = [Stable(), TyreLoadRatio(loads, sc), PeakTravel(STROKE, sc)]
            if family != "passive":
                specs.append(ForceLimit(FORCE, sc))
            spec_rows[family] = evaluate_specs(loop, specs, prefix=f"{fid}.{label}")
            rep.add_specs(spec_rows[family])
        rep.bullets(notes)
        add_design_modes(rep, loops, params=params)
        rep.table(["family", "RMS body acc [m/s²]", "RMS travel [m]", "RMS tyre-load ratio [-]",
                   "peak tyre-load ratio [-]", "peak travel [m]", "peak force [N]", "limits",
                   "tuning stopped by", "validity"], rows,
                  caption=f"Every design on {sc.name}: each active family after tuning to "
                          "the limit set on this road (passive: the car's own springs and "
                          "dampers, nothing to tune). 'validity': a peak tyre-load ratio "
                          "above 1 means the wheel lifts off and the linear figures of that "
                          "row are outside the model's validity.")
        ranked.sort()
        unranked = [f for f in fams if f not in {f for _, f in ranked}]
        rep.text("Ranking by comfort (RMS body acceleration) among the designs inside the "
                 "limits: " + (", ".join(f"{i + 1}. {f} ({v:.3g} m/s²)"
                                        for i, (v, f) in enumerate(ranked))
                               or "none: no design is inside the limits on this road")
                 + ". Not ranked (outside the limits): " + (", ".join(unranked) or "none")
                 + ".")
        add_preview_rows(rep, label, params, sc, LIMITS, loads, fast, ranked)  # sampled rows
        if label in STRESS_CLASS:
            add_stress_case(rep, label, params, loops, loads, duration)
        rep.figure(plot_limits(limit_points, "RMS body acceleration [m/s²] (comfort)",
                               title=f"{label} car: comfort against the limit set"),
                   "Every design: comfort against the largest peak/limit ratio (travel/stroke, "
                   "tyre-load ratio, force/limit). Below the dashed line every limit holds; "
                   "hollow crosses are outside the limits and not ranked.")
        rep.figure(plot_scatter(points, "RMS body acceleration [m/s²] (comfort)",
                                "RMS dynamic tyre-load ratio [-] (road holding)", size=sizes,
                                title=f"{label} car: comfort, road holding and travel "
                                      "(marker area ~ RMS travel)"),
                   "Lower-left is better on both axes; larger markers use more suspension "
                   "travel.")
        rep.section(f"{label} car: each design and its verdict")
        rep.text("What each design is (gains, weights, γ, constraints) and the sensors it "
                 "needs, those a car cannot measure marked; then every spec with the "
                 "passive car as the baseline row (it has no actuator, so no force spec).")
        for family, design in loops.items():
            if family != "passive":
                add_design(rep, design, family, spec_rows[family])
        add_spec_table(rep, spec_rows,
                       title=f"{label} car: specs of every design against the passive car")
        found = {k: v for k, v in loops.items() if k != "passive"}
        checked = add_nonlinear_section(
            rep, nonlinear_designs(params, found), params, left,
            time_vector(duration, 2e-3 if fast else 1e-3), limits=typical_limits(params),
            speed=SPEED, wheelbase=sc_kw.get("wheelbase"),
            right=sc_kw.get("right", "same"),
            heading=f"Beyond the linear model: {label} car", road_label=sc.name)
        broken = [(f, checked[f"{FIDS[f]}.{label}"]["verdict"]) for _, f in ranked
                  if not checked[f"{FIDS[f]}.{label}"]["linear_holds"]]
        if not ranked:
            verdict = ("nothing is ranked on this road, so there is no ranking for the "
                       "nonlinear car to confirm.")
        elif not broken:
            verdict = (f"each of the {len(ranked)} ranked designs keeps its linear "
                       "figures.")
        else:
            verdict = ("these ranked designs do not keep them, so their rank holds only as far "
                       "as the linear model does: " + "; ".join(f"{f}: {v}" for f, v in broken)
                       + ".")
        rep.text("The ranking above is that of the linear model under the limit set. On the "
                 "nonlinear car (tyre lift-off, stops, actuator limits and lag) " + verdict)
        add_implementation(rep, label, loops, sc, duration, fast)
    return rep.write(out_dir)


#: the sensor set of the ``D.C.estimated.rms_heave_acc`` ids: body accelerometers and
#: travel (ride-height) sensors at every corner, what production semi-active cars fit
DEFAULT_SENSORS = "body_acc+travel"


def add_implementation(rep, label, loops, sc, duration, fast):
    """Issue 22's "From design to the car" for one car's active designs on its ranking
    road: estimated (three sensor sets, the ids on DEFAULT_SENSORS), sampled at 1 kHz
    with one sample of delay, the slowest rate within 5 % (a coarser grid, 3 rates per
    decade, in fast mode) and the all-loop disk margin."""
    from suspctl.report.implementation_section import add_implementation_section

    designs = {f"{FIDS[f]}.{label}": d for f, d in loops.items() if f != "passive"}
    return add_implementation_section(
        rep, designs, sc.road, duration, default_set=DEFAULT_SENSORS, dt=1e-3, delay=1,
        per_decade=3 if fast else 12, heading=f"From design to the car: {label} car",
        speed=sc.speed, wheelbase=sc.wheelbase, right=sc.right)


def export_designs(fast: bool = False, names=None) -> dict:
    """The hook of ``suspctl export``: the active designs by their results name
    (``lqr.quarter``, ``skyhook.full`` ...), tuned to the limit set on each car's
    ranking road exactly as :func:`main` tunes them.

    ``names`` (optional) limits the work to those designs; an unknown one raises
    UnknownNameError listing the valid ones."""
    cars = {"quarter": presets.get("study002"), "full": presets.get("study000")}
    valid = [f"{FIDS[f]}.{label}" for label in cars for f in FIDS if f != "passive"]
    for n in names or ():
        if n not in valid:
            raise unknown("design", n, valid)
    duration = 8.0 if fast else 20.0
    out = {}
    for label, preset in cars.items():
        params = preset.params
        wanted = [f for f in FIDS if f != "passive"
                  and (names is None or f"{FIDS[f]}.{label}" in names)]
        if not wanted:
            continue
        fams, loads = families_for(params, label, fast)
        sc = scenario_for(params, label, ROAD_CLASS[label], duration)
        for family in wanted:
            build, bounds, _note = fams[family]
            grid, refine = (5, 3) if fast else (9, 6)
            out[f"{FIDS[family]}.{label}"] = tune_to_limits(
                build, LIMITS, sc, loads, bounds=bounds, grid=grid, refine=refine,
                no_design=NO_DESIGN).design
    return out


def add_stress_case(rep, label, params, loops, loads, duration):
    """The designs tuned on the ranking road, checked (not re-tuned) on the harsh road."""
    sc = scenario_for(params, label, STRESS_CLASS[label], duration)
    rows = []
    for family, design in loops.items():
        fid = FIDS[family]
        check = LIMITS.check(design, sc, loads)
        rep.compare(f"{fid}.{label}.stress_peak_tyre_load_ratio",
                    f"{family} ({label} car), stress road {sc.name}: peak dynamic tyre-load "
                    "ratio", "-", check.peak_tyre_load_ratio)
        rep.compare(f"{fid}.{label}.stress_within_limits",
                    f"{family} ({label} car), stress road {sc.name}: 1 if every limit holds, "
                    "else 0", "-", 1.0 if check.within else 0.0)
        rows.append((family, check.rms_heave_acc, check.peak_tyre_load_ratio, check.peak_travel,
                     check.peak_force, "within" if check.within
                     else "outside: " + ", ".join(check.failing)))
    rep.table(["family", "RMS body acc [m/s²]", "peak tyre-load ratio [-]", "peak travel [m]",
               "peak force [N]", "limits"], rows,
              caption=f"Stress case: the designs tuned on the ranking road, on {sc.name} "
                      "(not re-tuned). A ratio above 1 is a wheel off the road: the linear "
                      "figures of that row are outside the model's validity.")


if __name__ == "__main__":
    main()
