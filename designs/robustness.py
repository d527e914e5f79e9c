"""Robustness: every controller family over an uncertain quarter car and half car.

Each design of the comparison (passive, ideal skyhook, PD, cascade SAS, LQR and
constrained H-infinity, built by the comparison's rules on the nominal car) is
closed on thousands of sampled cars: study 002's quarter car and study 003's
pitch-plane half car, from curb to gross sprung mass, with tyre-stiffness and damper
tolerances, over a speed range on an ISO 8608 class C road.  Per design and car:
yield per spec (Monte Carlo, Latin hypercube), percentiles, worst cases found by
vertices plus a local search (as MATLAB's wcgain), histograms and the worst case
against the sprung mass.

Its designs and scenarios are also what :func:`export_designs` hands out -- the hook
by which any study gives ``suspctl robust`` (and ``suspctl export``) its designs, the
uncertain car and the scenarios (a :class:`suspctl.robustness.DesignSet` per car; see
the README, "Robustness of your own study", and ``examples/suv/suv_study.py``).  This
study itself is run by its hand-built ``main(out_dir, fast, samples, executor)``, which
``suspctl robust`` prefers when a script has both.
"""

from __future__ import annotations

import numpy as np

from suspctl import presets
from suspctl.design import (
    hinf_state_feedback,
    lqr_design,
    pd_cascade,
    rules,
    sas_design,
    skyhook_design,
)
from suspctl.model import car_model
from suspctl.plants import plant
from suspctl.report import Report, add_parameters
from suspctl.report.implementation_section import add_implementation_section
from suspctl.report.nonlinear_section import add_nonlinear_section, typical_limits
from suspctl.robustness import (
    Analysis,
    DesignSet,
    Requirement,
    analyse,
    check_analysis_memory,
    passive_design,
    worst_case,
    worst_versus,
)
from suspctl.robustness.plots import plot_histograms, plot_worst_versus
from suspctl.sim import time_vector
from suspctl.uncertain import Range, UncertainCar

STUDY = "robustness"
#: About how long the full run takes on one core [s] (20 000 samples of two cars):
#: parallel runs of `suspctl report` start it first.
RUN_SECONDS = 300
SEED = 7
SPEED = 20.0  # m/s, nominal (the comparison's 72 km/h)
SPEED_RANGE = (10.0, 30.0)  # m/s (36 - 108 km/h)
ROAD_CLASS = "C"
STROKE = 0.08  # m, travel limit (LQR weights, H-inf constraints, travel spec)
FORCE = 2500.0  # N, actuator limit per corner
ENERGY = 0.01  # m²/s, road-velocity energy bound of the H-inf peak constraints
ZETA_SKY = 0.7
PAYLOAD = 450.0  # kg, curb -> gross: 4 occupants x 75 kg + 150 kg luggage
TYRE_TOL = 0.10  # tyre stiffness ±10 % (inflation pressure, wear, temperature)
DAMPER_TOL = 0.15  # damping ±15 % (production tolerance and wear)
FAMILIES = ("passive", "skyhook", "pd", "sas", "lqr", "hinf_nominal")
COMFORT = 1.25  # m/s², ISO 2631-1 Annex C: above ~1.25 "very uncomfortable"


def uncertain_car(label: str, params) -> UncertainCar:
    """The stated uncertainty of one car (see the report's assumptions)."""
    m = params.sprung_mass
    if label == "quarter":
        mass = Range("sprung_mass", m, m + PAYLOAD / 4)
        tyre = Range.tolerance("tyre_stiffness", TYRE_TOL)
        damper = Range.tolerance("damping", DAMPER_TOL)
    else:
        mass = Range("sprung_mass", m, m + PAYLOAD, also=("pitch_inertia",))
        tyre = Range.tolerance("front.tyre_stiffness", TYRE_TOL, also=("rear.tyre_stiffness",))
        damper = Range.tolerance("front.damping", DAMPER_TOL, also=("rear.damping",))
    return UncertainCar(params, [mass, tyre, damper, Range("speed", *SPEED_RANGE)],
                        speed=SPEED, road_class=ROAD_CLASS, name=f"{label} car")


def designs_for(params, label: str, fast: bool) -> tuple:
    """The comparison's six families on the nominal car: ``{id: DesignResult}``, notes."""
    model = car_model(params)
    p = model.plant
    out, notes = {"passive": passive_design(p)}, {}
    out["skyhook"] = skyhook_design(p, rules.skyhook_coefficients(model, ZETA_SKY))
    notes["skyhook"] = f"c_sky = 2·{ZETA_SKY}·sqrt(k·m_s/n) per corner"
    # fast mode: enough generations that the evolution converges (with 2 it ended at
    # Kp 43 or 1.1e5 N/m as round-off flipped one selection); as the comparison's
    pd = rules.heave_pd(model, maxiter=12 if fast else 40, popsize=8 if fast else 10,
                        seed=SEED)
    kp, kd = pd.gains["kp"], pd.gains["kd"]
    out["pd"] = pd_cascade(model, rules.pd_mode_gains(model, kp, kd))
    notes["pd"] = f"heave PD by study 004's minimum-RMS step rule: Kp = {kp:.3g} N/m, Kd = {kd:.3g} N·s/m"
    out["sas"] = sas_design(model, rules.sas_gains(model, ZETA_SKY), "both")
    notes["sas"] = "attitude spring 5 % of modal stiffness + skyhook ζ 0.7; ride +20 % damping"
    out["lqr"] = lqr_design(p, rules.bryson_weights(model, STROKE, comfort=1.0),
                            force_weight=1 / FORCE**2)
    notes["lqr"] = "Bryson weights 1/(1 m/s²)², 1/stroke², 1/(static tyre deflection)², 1/F_max²"
    pv = plant(params, road="velocity")
    dist, perf, cons = hinf_channel(params, pv)
    h = hinf_state_feedback(pv, dist, perf, constraints=cons, name="hinf_nominal")
    out["hinf_nominal"] = h
    notes["hinf_nominal"] = (f"velocity form, z = {perf}, stroke/tyre/force limits for road-velocity "
                             f"energy <= {ENERGY} m²/s; nominal γ_LMI = {h.gamma_lmi:.4g}, "
                             f"achieved {h.gamma_achieved:.4g}")
    return out, notes


def hinf_channel(params, pv) -> tuple:
    """Disturbances, performance weights and peak constraints of every H-infinity
    design of this study (nominal, robust, scheduled) on the velocity-form plant."""
    cons = rules.peak_constraints(params, STROKE, FORCE, ENERGY)
    perf = {"heave_acc": 1.0, "force": 1e-4}
    if "pitch_acc" in pv.output_labels:
        perf["pitch_acc"] = 1.0
    return [n for n in pv.input_labels if n.startswith("road_vel")], perf, cons


def mass_grid(car: UncertainCar, levels: int) -> tuple:
    """Parameter sets over the sprung-mass range at every vertex of the other plant
    fields: ``(masses, [[params at each vertex] per mass])``."""
    k = car.names.index("sprung_mass")
    d = car.dims[k]
    masses = np.linspace(d.low, d.high, levels)
    vertices = car.vertex_params()
    rows = []
    for m in masses:
        at = []
        for v in vertices:
            row = car.nominal_row()
            for j, dim in enumerate(car.dims):
                if dim.name != "sprung_mass" and dim.name not in ("speed", "road_class"):
                    row[j] = _field(v, dim.name)
            row[k] = m
            at.append(car.params_at(row))
        rows.append(at)
    return masses, rows


def _field(params, name: str) -> float:
    obj = params
    for part in name.split("."):
        obj = getattr(obj, part)
    return float(obj)


def robust_hinf_designs(params, car: UncertainCar) -> tuple:
    """Robust (polytopic) and load-scheduled H-infinity on the study's channel.

    ``hinf_robust``: one gain, one Lyapunov matrix at every vertex of the box of
    sprung mass x tyre stiffness x damping (``gamma_lmi`` certified over the polytope:
    the plant matrices are affine in the damping and tyre stiffness and in
    1/sprung mass, so the certificate holds between vertices along those directions
    and on the grid in general).  ``hinf_scheduled``: ``u = (K0 + K1/m_s) x`` designed
    on the nominal tyre and damper at curb and gross mass (the sprung mass, or the
    static load, measured); its gain depends on the sample, so it is reported by its
    worst achieved norm over the mass grid (see :func:`main`), not by the Monte Carlo
    analysis of fixed-gain designs.
    """
    from suspctl.design import hinf_scheduled

    pv = plant(params, road="velocity")
    dist, perf, cons = hinf_channel(params, pv)
    vertices = [plant(p, road="velocity") for p in car.vertex_params()]
    robust = hinf_state_feedback(vertices, dist, perf, constraints=cons, name="hinf_robust")
    k = car.names.index("sprung_mass")
    lo, hi = car.dims[k].low, car.dims[k].high
    ends = []
    for m in (hi, lo):  # theta = 1/m_s increasing
        row = car.nominal_row()
        row[k] = m
        ends.append(car.params_at(row))
    sched = hinf_scheduled([plant(p, road="velocity") for p in ends], [1 / hi, 1 / lo], dist,
                           perf, name="hinf_scheduled")
    notes = {"hinf_robust": (f"one gain over the {len(vertices)} vertices of the mass x tyre x "
                             f"damper box, same channel and limits as the nominal design; "
                             f"certified γ = {robust.gamma_lmi:.4g}, worst vertex "
                             f"{robust.gamma_achieved:.4g}"),
             "hinf_scheduled": ("u = (K0 + K1/m_s) x on the nominal tyre and damper, curb to "
                                f"gross; certified γ over the mass range {sched.gamma_lmi:.4g} "
                                "(no peak constraints: the scheduled LMI takes none)")}
    return {"hinf_robust": robust}, {"scheduled": sched}, notes


def requirements() -> dict:
    """Specs of the yield (the same for every design and car), by short id."""
    return {
        "stable": Requirement("stable", 1.0, ">=", "closed loop stable"),
        "comfort": Requirement("rms_heave_acc_wk", COMFORT, "<=",
                               f"ISO 2631 Wk-weighted RMS body acc <= {COMFORT} m/s²"),
        "travel": Requirement("rms_travel", STROKE / 3, "<=",
                              f"RMS travel <= stroke/3 = {STROKE / 3:.4g} m"),
        "tyre_rms": Requirement("rms_tyre_load_ratio", 1 / 3, "<=",
                                "RMS dynamic tyre-load ratio <= 1/3 (3σ without lift-off)"),
        "tyre_bump": Requirement("peak_tyre_load_ratio", 1.0, "<=",
                                 "bump: peak tyre-load ratio < 1"),
        "force": Requirement("peak_force", FORCE, "<=", f"bump: peak actuator force <= {FORCE:g} N"),
    }


def export_designs(fast: bool = False) -> list:
    r"""The robustness hook: every design of this study per car, with its uncertain car,
    the study's scenario (:class:`~suspctl.robustness.Analysis` of the bump and road) and
    its requirements, as :class:`~suspctl.robustness.DesignSet`\ s.

    Parameters
    ----------
    fast : bool
        Short design tuning (the test suite's run).
    """
    out = []
    for label, name in (("quarter", "study002"), ("half", "study003")):
        params = presets.get(name).params
        car = uncertain_car(label, params)
        designs, notes = designs_for(params, label, fast)
        extra, scheduled, extra_notes = robust_hinf_designs(params, car)
        designs.update(extra)
        designs["hinf_scheduled"] = scheduled["scheduled"]
        scenario = Analysis(name=f"class {ROAD_CLASS} road and bump",
                            dt=0.005 if fast else 0.002,
                            performance=dict(designs["hinf_nominal"].info["performance"]))
        out.append(DesignSet(f"{label} car", car, designs, (scenario,),
                             tuple(requirements().values()), notes={**notes, **extra_notes}))
    return out


def main(out_dir="reports", fast: bool = False, samples: int | None = None, executor=None):
    n = samples or (64 if fast else 20_000)
    cars = {"quarter": presets.get("study002"), "half": presets.get("study003")}
    for label, preset in cars.items():  # refuse what cannot fit before any design is made
        check_analysis_memory(uncertain_car(label, preset.params), n,
                              Analysis(groups=("rms", "peak", "hinf")))
    rep = Report(STUDY, "Robustness of every controller family over uncertain cars",
                 "suspctl robustness study (no published figures)", seed=SEED, summary=[
                     f"Each design is made on the nominal car and analysed over {n} Latin-"
                     "hypercube samples of the uncertain car (seeded, identical in-process or "
                     "on Dask). Yield = share of samples meeting each spec; worst cases by "
                     "box vertices plus a local search from the worst vertex."])
    if fast:
        rep.add_assumptions(["FAST MODE (a quick check, not the study): few samples, short "
                             "design tuning and searches, bump simulated at 5 ms."])
    rep.add_assumptions([
        f"Sprung mass from curb to gross: the seeds' sprung masses are taken as the curb "
        f"(unladen) car, gross adds a {PAYLOAD:g} kg payload (4 occupants × 75 kg + 150 kg "
        "luggage) -- a quarter of it on the quarter car, all of it on the half car -- placed at "
        "the centre of gravity; the half car's pitch inertia scales with the mass (constant "
        "radius of gyration).",
        f"Tyre stiffness ±{TYRE_TOL:.0%} (pressure, wear, temperature) and damping "
        f"±{DAMPER_TOL:.0%} (production tolerance, wear), front and rear together; speed "
        f"{SPEED_RANGE[0]:g}-{SPEED_RANGE[1]:g} m/s, uniform; all uniform and independent.",
        f"RMS metrics: stationary ISO 8608 class {ROAD_CLASS} road by the Lyapunov route, the "
        "road as white noise through a first-order filter with cut-on 0.011 cycles/m (the "
        "standard's band edge), rear wheel delayed by wheelbase/speed exactly (a lagged "
        "covariance expm(Fτ)P, no Padé approximant). Peak metrics: "
        "half-sine bump 0.05 m high and 2 m long at the sample's speed, simulated 3 s at 2 ms.",
        "γ: H-infinity norm from the road velocities (independent per wheel) to the H∞ "
        "design's performance outputs [heave_acc; 1e-4 F (; pitch_acc)], the same channel for "
        "every design. A displacement-form loop G(s) (PD and SAS, which feed back absolute "
        "body heave/pitch, so their force follows the static road height) is measured by its "
        "dynamic part (G(s) - G(0))/s; the static part G(0), per metre of constant road "
        "height, is the separate metric static_gain (a velocity norm would call it "
        "infinite: a ramp road needs an ever-growing force, a real road is bounded).",
        f"Designs are made once on the nominal car by the comparison study's rules (stroke "
        f"{STROKE} m, force limit {FORCE:g} N); the analysis never retunes them.",
    ])
    for label, preset in cars.items():
        params = preset.params
        add_parameters(rep, preset, heading=f"{label} car: {preset.name}")
        car = uncertain_car(label, params)
        designs, notes = designs_for(params, label, fast)
        extra, scheduled, extra_notes = robust_hinf_designs(params, car)
        designs.update(extra)
        designs["hinf_scheduled"] = scheduled["scheduled"]  # gain at each sample's mass
        notes.update(extra_notes)
        reqs = requirements()
        # gamma of every design on the same channel: the H-infinity design's outputs
        analysis = Analysis(groups=("rms", "peak", "hinf"), dt=0.005 if fast else 0.002,
                            performance=dict(designs["hinf_nominal"].info["performance"]))
        rep.section(f"{label} car: uncertainty and designs")
        rep.table(["quantity", "low", "nominal", "high"],
                  [(d.name, d.low, d.nominal, d.high) for d in car.dims])
        rep.bullets([f"{k}: {v}" for k, v in notes.items()])
        results, worst = {}, {}
        for fam, design in designs.items():
            results[fam] = analyse(design, car, n, method="lhs", seed=SEED, analysis=analysis,
                                   executor=executor)
            worst[fam] = {m: worst_case(design, car, m, analysis=analysis, executor=executor,
                                        maxfev=8 if fast else 120)
                          for m in ("rms_heave_acc", "peak_tyre_load_ratio", "gamma")}
        rep.section(f"{label} car: yield per spec")
        rows = []
        for fam, res in results.items():
            y = res.yield_of(reqs.values())
            rows.append([fam] + [100 * y[r.text] for r in reqs.values()] + [100 * y["all"]])
            rep.compare(f"{fam}.{label}.yield", f"{fam} ({label} car): yield, all specs", "%",
                        100 * y["all"])
            for key, r in reqs.items():
                rep.compare(f"{fam}.{label}.yield_{key}", f"{fam} ({label} car): yield, {r.text}",
                            "%", 100 * y[r.text])
        rep.table(["design"] + [f"{r.text} [%]" for r in reqs.values()] + ["all [%]"], rows,
                  caption=f"Share of {n} Latin-hypercube samples meeting each spec.")
        rep.section(f"{label} car: percentiles and worst cases")
        rows = []
        for fam, res in results.items():
            for m in ("rms_heave_acc", "rms_heave_acc_wk", "rms_travel", "rms_tyre_load_ratio",
                      "peak_tyre_load_ratio", "peak_force", "gamma"):
                pc = res.percentiles(m)
                mc_worst, _ = res.worst(m)
                wc = worst[fam].get(m)
                rows.append([fam, m, pc[5], pc[50], pc[95], mc_worst,
                             wc.value if wc else None, wc.how if wc else "Monte Carlo only"])
        rep.table(["design", "metric", "p5", "p50", "p95", "worst sample", "worst case",
                   "how the worst case was found"], rows)
        rows = []
        for fam, wcs in worst.items():
            for m, wc in wcs.items():
                mc = results[fam].worst(m)[0]
                # the search must never report less than a sample it could have found
                value = max(wc.value, mc)
                ids = {"rms_heave_acc": "worst_rms_heave_acc",
                       "peak_tyre_load_ratio": "worst_peak_tyre_load_ratio",
                       "gamma": "worst_gamma"}
                if m != "gamma" or fam.startswith("hinf"):
                    note = ""
                    if not np.isfinite(value):
                        note = ("infinite (null in results.json): the closed loop is unstable "
                                "at some sampled car, or γ is unbounded (see the notes)")
                    elif wc.value < mc:
                        note = "a Monte Carlo sample exceeded the vertex/local-search value"
                    rep.compare(f"{fam}.{label}.{ids[m]}", f"{fam} ({label} car): worst {m}",
                                "-" if m != "rms_heave_acc" else "m/s²", value, note=note)
                rows.append([fam, m, value, ", ".join(f"{k}={v:.4g}" for k, v in wc.params.items()),
                             wc.how])
            design = designs[fam]
            if getattr(design, "gamma_lmi", None) is not None and fam != "hinf_nominal":
                rep.compare(f"{fam}.{label}.gamma_lmi", f"{fam} ({label} car): certified γ",
                            "-", design.gamma_lmi)
        rep.table(["design", "metric", "worst", "at", "how found"], rows)
        # nominal / robust / scheduled H-infinity over the same mass grid x vertices
        from suspctl.robust import worst_norm

        masses, grid = mass_grid(car, 5 if fast else 17)
        sched = scheduled["scheduled"]
        worst_by_mass = {"hinf_nominal": [], "hinf_robust": [], "hinf_scheduled": []}
        for m, at in zip(masses, grid):
            pvs = [plant(q, road="velocity") for q in at]
            worst_by_mass["hinf_nominal"].append(worst_norm(designs["hinf_nominal"], pvs))
            worst_by_mass["hinf_robust"].append(worst_norm(designs["hinf_robust"], pvs))
            worst_by_mass["hinf_scheduled"].append(float(np.max(sched.norms_at(pvs, [1 / m] * len(pvs)))))
        worst_s = max(worst_by_mass["hinf_scheduled"])
        if worst_s > sched.gamma_lmi:
            rep.text(f"The scheduled design's worst γ over the mass grid and the tyre/damper "
                     f"vertices, {worst_s:.4g}, is above its certified {sched.gamma_lmi:.4g}: "
                     "that certificate holds at the nominal tyre and damper only (the "
                     "scheduled LMI spans the mass range), so the tolerances are outside it.")
        rep.table(["sprung mass [kg]", "nominal H∞: worst γ", "robust H∞: worst γ",
                   "scheduled H∞: worst γ"],
                  [(m, *(worst_by_mass[f][i] for f in worst_by_mass)) for i, m in enumerate(masses)],
                  title="H∞ designs over the mass range",
                  caption="Worst achieved γ over the vertices of the tyre and damper ranges at "
                          "each mass (speed does not enter γ). Certified bounds: robust "
                          f"{designs['hinf_robust'].gamma_lmi:.4g} over the whole box; "
                          f"scheduled {sched.gamma_lmi:.4g} over the mass range at nominal "
                          "tyre and damper.")
        rep.figure(plot_histograms({f: r.metrics["rms_heave_acc_wk"] for f, r in results.items()},
                                   "ISO 2631 Wk-weighted RMS body acceleration [m/s²]",
                                   limit=COMFORT, title=f"{label} car: comfort over the samples"),
                   "Distribution over the sampled cars; the dashed line is the comfort spec.")
        rep.figure(plot_histograms({f: r.metrics["peak_tyre_load_ratio"]
                                    for f, r in results.items()},
                                   "peak dynamic tyre-load ratio on the bump [-]", limit=1.0,
                                   title=f"{label} car: road holding over the samples"),
                   "Above 1 the tyre leaves the road (linear model).")
        curves = {}
        levels = 3 if fast else 9
        for fam, design in designs.items():
            xs, ys = worst_versus(design, car, "sprung_mass", "rms_heave_acc", levels=levels,
                                  analysis=Analysis(groups=("rms",)), executor=executor)
            curves[fam] = ys
        rep.figure(plot_worst_versus(xs, curves, "sprung mass [kg]",
                                     "worst RMS body acceleration [m/s²]",
                                     nominal=params.sprung_mass,
                                     title=f"{label} car: worst case over the other quantities"),
                   "At each mass, the worst over every vertex of the tyre, damper and speed "
                   "ranges." + "".join(
                       f" {f}: unstable at some vertex for {int(np.sum(~np.isfinite(y)))} of "
                       f"{len(y)} masses (infinite, not drawn)."
                       for f, y in curves.items() if not np.all(np.isfinite(y))))
        # every design on the nonlinear nominal car, on the analysis' bump: the robust gain
        # (made on the polytope's vertices) and the scheduled gain (at the nominal mass)
        # closed on the nominal car
        import dataclasses

        pv_nominal = plant(params, road="velocity")
        on_nominal = dict(designs)
        on_nominal["hinf_robust"] = dataclasses.replace(
            designs["hinf_robust"], plant=pv_nominal,
            closed_loop=designs["hinf_robust"].close(pv_nominal))
        on_nominal["hinf_scheduled"] = scheduled["scheduled"].close_at(
            pv_nominal, 1 / params.sprung_mass)
        add_nonlinear_section(rep, {f"{fam}.{label}": (None if fam == "passive" else d)
                                    for fam, d in on_nominal.items()},
                              params, analysis.bump,
                              time_vector(4.0, 2e-3 if fast else 1e-3),
                              limits=typical_limits(params), speed=SPEED,
                              wheelbase=getattr(params, "wheelbase", None),
                              heading=f"Beyond the linear model: {label} car (nominal)",
                              road_label=f"the analysis' bump at {SPEED:g} m/s")
        # every active design measured, sampled and its margins, on the same bump
        add_implementation_section(
            rep, {f"{fam}.{label}": d for fam, d in on_nominal.items() if fam != "passive"},
            analysis.bump, 4.0, record=False, per_decade=3 if fast else 6, speed=SPEED,
            wheelbase=getattr(params, "wheelbase", None),
            heading=f"From design to the car: {label} car (nominal), measured, sampled and "
                    "its margins")
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
