"""Mid-size SUV full car: passive, skyhook, LQR and H-infinity on a one-sided bump and a rough road.

A design script of one's own for a FULL car that is not a suspctl preset: the car comes
from ``suv.toml`` next to this file.  Run it, test it, and run its robustness analysis:

    suspctl report --designs examples/suv --out reports
    python3 -m pytest -q examples/suv/test_suv.py
    suspctl robust suv --designs examples/suv --samples 200 --out reports

It holds no physics: it composes suspctl's plants, designs, analysis and report
sections.  Besides ``STUDY`` and ``main(out_dir, fast=False)`` (the report), it defines
the robustness hook ``export_designs(fast=False)``: the designs, the uncertain car
they must hold over and the scenarios, handed to ``suspctl robust`` (and to
``suspctl export``) as a :class:`suspctl.robustness.DesignSet`.

The designs use the displacement-input full car (``full_car(car)``): every family
closes on it as it is, and the LQR and H-infinity work on deflection coordinates (no
static force after a road step).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from suspctl import roads, specs
from suspctl.design import hinf_state_feedback, lqr_design, rules, skyhook_design
from suspctl.model import car_model
from suspctl.plants import static_tyre_loads
from suspctl.report import add_model, add_responses
from suspctl.report.robust_section import scenario_text
from suspctl.robustness import (
    Analysis,
    Coherence,
    DesignSet,
    Requirement,
    evaluate,
    passive_design,
)
from suspctl.signals import road_input
from suspctl.studies import preset_report
from suspctl.uncertain import Range, UncertainCar

STUDY = "suv"
CAR_FILE = Path(__file__).with_name("suv.toml")
STROKE = 0.08      # suspension stroke to the bump stops [m]
FORCE = 3000.0     # actuator force limit per corner [N]
SPEED = 10.0       # bump speed [m/s] (36 km/h)
ROUGH_SPEED = roads.kmh(72)  # ISO 8608 road speed [m/s]
PAYLOAD = 500.0    # kg, curb -> gross (5 occupants x 75 kg + 125 kg luggage)
ZETA_SKY = 0.7     # skyhook damping ratio per corner
ENERGY = 0.04      # m²/s, road-velocity energy of the H-infinity peak limits per wheel


def load_car():
    """The SUV as a :class:`suspctl.presets.Preset` (from ``suv.toml``)."""
    from suspctl import presets

    return presets.load(CAR_FILE)


def designs(car) -> dict:
    """The passive car and three active designs on the displacement-input full car."""
    model = car_model(car)
    p = model.plant
    sky = skyhook_design(p, rules.skyhook_coefficients(model, ZETA_SKY))
    lqr = lqr_design(p, rules.bryson_weights(model, STROKE, comfort=1.0),
                     force_weight=1 / FORCE**2)
    hinf = hinf_state_feedback(
        p, [road_input(c) for c in car.corners],
        {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0, "force": 1e-3},
        constraints=rules.peak_constraints(model, STROKE, FORCE, ENERGY, tyre=False))
    return {"passive": passive_design(p), "skyhook": sky, "LQR": lqr, "H∞": hinf}


def bump_left(car):
    """The test road: a 50 mm x 2 m cosine bump under the left wheels only (the rear
    wheel meets it ``wheelbase / speed`` later).

    Parameters
    ----------
    car : suspctl.params.FullCar
        The car (its wheelbase).
    """
    return specs.Scenario("left bump", roads.CosineBump(0.05, 2.0, at=1.0), duration=3.0,
                          speed=SPEED, wheelbase=car.wheelbase, right=None)


def uncertain_car(car) -> UncertainCar:
    """Curb to gross sprung mass, tyre stiffness ±10 %, damping ±15 %, 10-30 m/s.

    Parameters
    ----------
    car : suspctl.params.FullCar
        The nominal (curb) car.
    """
    m = car.sprung_mass
    corners = ("fr", "rl", "rr")
    return UncertainCar(car, [
        Range("sprung_mass", m, m + PAYLOAD, also=("pitch_inertia", "roll_inertia")),
        Range.tolerance("fl.tyre_stiffness", 0.10,
                        also=tuple(f"{c}.tyre_stiffness" for c in corners)),
        Range.tolerance("fl.damping", 0.15, also=tuple(f"{c}.damping" for c in corners)),
        Range("speed", 10.0, 30.0)], speed=ROUGH_SPEED, road_class="C", name="SUV")


#: The random road: ISO 8608 class C, left and right tracks of rational coherence.
ROUGH = Analysis(name="class C road, correlated tracks", groups=("rms",),
                 coherence=Coherence("rational", n_half=0.1))


def export_designs(fast: bool = False) -> DesignSet:
    """The robustness hook: designs, uncertain car, scenarios and requirements.

    Parameters
    ----------
    fast : bool
        The short run of the tests (a coarser bump simulation step).
    """
    car = load_car().params
    scenarios = (
        Analysis(name="left bump at 10 m/s", bump=roads.CosineBump(0.05, 2.0, at=1.0),
                 bump_side="left", speed=SPEED, groups=("peak", "hinf"),
                 dt=0.005 if fast else 0.002),
        ROUGH,
    )
    reqs = (Requirement("stable", 1.0, ">=", "stable"),
            Requirement("peak_travel", STROKE, "<=", f"bump: peak travel <= {STROKE} m"),
            Requirement("peak_force", FORCE, "<=", f"bump: peak force <= {FORCE:g} N"),
            Requirement("rms_heave_acc_wk", 1.0, "<=", "road: Wk-weighted RMS <= 1 m/s²"))
    return DesignSet("SUV full car", uncertain_car(car), designs(car), scenarios, reqs, notes={
        "skyhook": f"ζ = {ZETA_SKY} per corner", "LQR": "Bryson weights, deflection "
        "coordinates", "H∞": f"z = [body accelerations; 1e-3 F], stroke and force limits "
        f"for road-velocity energy {ENERGY} m²/s per wheel"})


def main(out_dir, fast: bool = False) -> Path:
    preset, rep = preset_report(
        STUDY, CAR_FILE, "Mid-size SUV full car: passive, skyhook, LQR and H-infinity",
        ["A full car of one's own, from a TOML file: its modes, a bump under the left "
         f"wheels, a class C road with correlated tracks, and specs (stroke {STROKE} m, "
         f"force {FORCE:g} N). Robustness: suspctl robust suv --designs examples/suv."])
    car = preset.params
    active = designs(car)
    add_model(rep, car, "SUV full car",
              closed_loops={k: d for k, d in active.items() if k != "passive"})
    rep.section("Bump under the left wheels")
    scenario = bump_left(car)
    runs = {k: scenario.run(d.closed_loop) for k, d in active.items()}
    add_responses(rep, runs, ["heave_acc", "roll", "pitch", "travel_fl", "force_fl"],
                  f"50 mm x 2 m cosine bump under the left wheels at {SPEED:g} m/s.")
    for k, res in runs.items():
        key = {"H∞": "hinf"}.get(k, k.lower())
        rep.record(f"bump.{key}.peak_roll_deg", f"{k}: peak |roll| on the left bump", "deg",
                   float(abs(res["roll"]).max()) * 57.29577951308232)
    rep.section("Rough road (ISO 8608 class C, correlated tracks)")
    rough = dataclasses.replace(ROUGH, speed=ROUGH_SPEED)
    nominal = uncertain_car(car)
    rows = []
    for k, d in active.items():
        key = {"H∞": "hinf"}.get(k, k.lower())
        r = evaluate(d, nominal, nominal.nominal_row()[None], analysis=rough)
        rows.append([k, r["rms_heave_acc"][0], r["rms_roll_acc"][0], r["rms_pitch_acc"][0],
                     r["rms_heave_acc_wk"][0]])
        rep.record(f"rough.{key}.rms_heave_acc", f"{k}: RMS body acceleration, class C at "
                   f"{ROUGH_SPEED:g} m/s (closed form)", "m/s²", r["rms_heave_acc"][0])
    rep.table(["design", "RMS heave acc [m/s²]", "RMS roll acc [rad/s²]",
               "RMS pitch acc [rad/s²]", "Wk-weighted [m/s²]"], rows,
              caption="Closed form (Lyapunov) on the nominal car: " + scenario_text(rough))
    checks = [specs.Stable(), specs.PeakTravel(STROKE, scenario), specs.ForceLimit(FORCE, scenario),
              specs.TyreLoadRatio(static_tyre_loads(car), scenario)]
    for k, d in active.items():
        if k != "passive":
            rep.add_specs(specs.evaluate_specs(d, checks, prefix={"H∞": "hinf"}.get(k, k.lower())))
    return rep.write(out_dir)


if __name__ == "__main__":
    print(main("reports"))
