"""One limit set for every design: LimitSet, tune_to_limits, the lift-off note; mode
names in every state coordinate; the ramped sine and its steady-state amplitude."""

import json

import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.analysis import modes, named_poles, steady_sine_amplitude
from suspctl.analysis.modes import dof_of_velocity_state
from suspctl.design import LimitSet, lqr_design, skyhook_design, tune_to_limits
from suspctl.plants import mechanics, plant
from suspctl.report import LIFT_OFF, Report, lift_off_note
from suspctl.sim import simulate, time_vector
from suspctl.specs import (
    ForceLimit,
    PeakTravel,
    Scenario,
    TyreLoadRatio,
    evaluate_specs,
)

QC, P003 = (presets.get(name).params for name in ("study002", "study003"))
LOADS = QC.static_wheel_loads()
ROAD = Scenario("class C", roads.ISO8608("C", seed=3, fade_in=5.0), duration=6.0, speed=20.0)


# ---------------------------------------------------------------- limit set
def test_limit_check_agrees_with_the_specs():
    loop = skyhook_design(plant(QC), 2500.0).closed_loop
    check = LimitSet(stroke=0.08, force=2500.0).check(loop, ROAD, LOADS)
    rows = {r.id: r.value for r in evaluate_specs(loop, [PeakTravel(0.08, ROAD),
                                                         TyreLoadRatio(LOADS, ROAD),
                                                         ForceLimit(2500.0, ROAD)])}
    assert check.peak_travel == pytest.approx(rows["peak.travel"], rel=1e-12)
    assert check.peak_tyre_load_ratio == pytest.approx(rows["tyre_load_ratio"], rel=1e-12)
    assert check.peak_force == pytest.approx(rows["peak.force"], rel=1e-12)
    assert check.within == (check.worst < 1.0)
    tight = LimitSet(stroke=1e-4, force=1.0).check(loop, ROAD, LOADS)
    assert not tight.within and set(tight.failing) == {"travel", "force"}
    with pytest.raises(ValueError, match="stroke"):
        LimitSet(stroke=-1.0, force=1.0)


def test_tune_to_limits_stops_where_a_limit_becomes_active():
    limits = LimitSet(stroke=0.08, force=400.0)

    def build(scale):
        return skyhook_design(plant(QC), 1000.0 * scale)

    tuned = tune_to_limits(build, limits, ROAD, LOADS, bounds=(0.1, 100.0), grid=7, refine=8)
    assert tuned.within and not tuned.on_bound
    assert tuned.check.peak_force <= 400.0
    # the force limit decides it: 3 % more skyhook breaks it (checked independently)
    over = limits.check(build(tuned.scale * 1.03), ROAD, LOADS)
    assert not over.within and "force" in over.failing
    # and the tuned design is the one that was checked
    assert tuned.check == limits.check(tuned.design, ROAD, LOADS)
    # it says so: a limit stopped it, the force
    assert tuned.stopped_by == "limit" and tuned.binding == ("force",)
    assert tuned.reason == "a limit binds: force"  # the words every report prints


def test_tune_to_limits_says_when_the_limits_did_not_decide():
    # generous limits: the skyhook family's comfort has its own optimum, or the range ends
    limits = LimitSet(stroke=10.0, force=1e9, tyre_load_ratio=100.0)
    tuned = tune_to_limits(lambda s: skyhook_design(plant(QC), 1000.0 * s), limits, ROAD,
                           LOADS, bounds=(0.1, 100.0), grid=7, refine=3)
    assert tuned.within and tuned.binding == ()
    assert tuned.stopped_by == ("upper bound" if tuned.on_bound else "interior optimum")
    if tuned.stopped_by == "interior optimum":  # both neighbours feasible and less comfortable
        for s in (tuned.scale / 1.5, tuned.scale * 1.5):
            c = limits.check(skyhook_design(plant(QC), 1000.0 * s), ROAD, LOADS)
            assert c.within and c.rms_heave_acc >= tuned.check.rms_heave_acc
    none = tune_to_limits(lambda s: skyhook_design(plant(QC), 1000.0 * s),
                          LimitSet(stroke=0.08, force=2500.0, tyre_load_ratio=0.01),
                          ROAD, LOADS, bounds=(0.1, 10.0), grid=3, refine=1)
    assert none.stopped_by == "no feasible member"


class _Member:
    """A stand-in family member: the protocol's attributes and its scale."""

    def __init__(self, scale):
        self.scale, self.controller, self.closed_loop = scale, None, None

    def close(self, plant):
        return None


class _KnownComfort:
    """Limits whose check is a known function of the scale: comfort best at ``best``
    (RMS 1 + (log10 s - log10 best)²) and, optionally, the force limit broken above
    ``force_above``."""

    def __init__(self, best, force_above=np.inf, travel_below=0.0):
        self.best, self.force_above, self.travel_below = best, force_above, travel_below

    def check(self, member, scenario, static_loads=None):
        from suspctl.design import LimitCheck

        s = member.scale
        rms_value = 1.0 + (np.log10(s) - np.log10(self.best)) ** 2
        failing = (("force",) if s > self.force_above else ()) + \
            (("travel",) if s < self.travel_below else ())
        return LimitCheck(0.01, 0.5, s, rms_value, not failing, failing,
                          2.0 if failing else 0.5)


@pytest.mark.parametrize("best", [0.05, 0.4, 2.7, 13.0])
def test_tune_to_limits_narrows_an_interior_optimum_between_grid_points(best):
    # grid points 10^(-3 + 1.25 k): the optimum lies between them, not on one
    grid_only = tune_to_limits(_Member, _KnownComfort(best), ROAD, LOADS, bounds=(1e-3, 1e2),
                               grid=5, refine=0)
    tuned = tune_to_limits(_Member, _KnownComfort(best), ROAD, LOADS, bounds=(1e-3, 1e2),
                           grid=5, refine=8)
    assert tuned.stopped_by == grid_only.stopped_by == "interior optimum"
    grid_error = abs(np.log10(grid_only.scale / best))
    assert grid_error > 0.05  # the case is one the grid alone gets wrong
    # eight narrowing steps: within a small fraction of the grid's 1.25 decades
    assert abs(np.log10(tuned.scale / best)) < grid_error / 4
    assert tuned.check.rms_heave_acc < grid_only.check.rms_heave_acc
    assert len(tuned.history) == 5 + 8  # one evaluation per step


def test_tune_to_limits_stops_at_a_limit_before_the_comfort_optimum():
    # comfort would be best at 5.0, but force breaks above 3.0: the search bisects up to
    # the limit from below and names it (the nearest evaluated member above is infeasible)
    tuned = tune_to_limits(_Member, _KnownComfort(5.0, force_above=3.0), ROAD, LOADS,
                           bounds=(1e-3, 1e2), grid=5, refine=10)
    assert tuned.within and 2.9 < tuned.scale <= 3.0
    assert tuned.stopped_by == "limit" and tuned.binding == ("force",)


@pytest.mark.parametrize("case", [dict(best=2.0, force_above=5.63),
                                  dict(best=8.0, travel_below=5.6)])
def test_tune_to_limits_finds_an_optimum_beside_an_infeasible_neighbour(case):
    # the grid point 5.62 is feasible, its neighbour on one side breaks a limit within
    # a bisection step of it, and comfort is best on its other side: a limit must not
    # end the search there (the optimum is interior, and found between grid points)
    tuned = tune_to_limits(_Member, _KnownComfort(**case), ROAD, LOADS, bounds=(1e-3, 1e2),
                           grid=5, refine=8)
    assert tuned.within and tuned.stopped_by == "interior optimum", tuned.reason
    assert abs(np.log10(tuned.scale / case["best"])) < 0.1
    assert tuned.check.rms_heave_acc < 1.01


def test_tune_to_limits_says_when_no_member_is_inside():
    tuned = tune_to_limits(lambda s: skyhook_design(plant(QC), 1000.0 * s),
                           LimitSet(stroke=0.08, force=2500.0, tyre_load_ratio=0.01),
                           ROAD, LOADS, bounds=(0.1, 10.0), grid=3, refine=1)
    assert not tuned.within and "tyre_load_ratio" in tuned.check.failing
    assert tuned.reason == "no member inside the limits"
    with pytest.raises(ValueError, match="bounds"):
        tune_to_limits(lambda s: None, LimitSet(0.08, 2500.0), ROAD, LOADS, bounds=(1.0, 1.0))


# ---------------------------------------------------------------- lift-off
def test_every_printed_tyre_load_ratio_above_one_says_the_wheel_lifts_off(tmp_path):
    assert lift_off_note(0.99) == "" and lift_off_note(None) == ""
    assert LIFT_OFF in lift_off_note(1.2)
    rep = Report("t", "t", "s")
    rep.compare("a.quarter.peak_tyre_load_ratio", "ratio", "-", 1.52)
    rep.compare("b.quarter.peak_tyre_load_ratio", "ratio", "-", 0.5)
    rep.add_specs([{"id": "x.tyre_load_ratio", "description": "peak ratio", "value": 1.3,
                    "limit": 1.0, "passed": False}])
    data = json.loads((rep.write(tmp_path) / "results.json").read_text())
    notes = {f["id"]: f["note"] for f in data["figures"]}
    assert "lifts off" in notes["a.quarter.peak_tyre_load_ratio"]
    assert "validity" in notes["a.quarter.peak_tyre_load_ratio"]
    assert notes["b.quarter.peak_tyre_load_ratio"] == ""
    assert "lifts off" in data["specs"][0]["description"]


# ---------------------------------------------------------------- modes
@pytest.mark.parametrize("key", ["study002", "study003", "study004", "study000"])
@pytest.mark.parametrize("form", ["displacement", "velocity"])
def test_modes_are_named_by_dof_in_every_plant_form(key, form):
    params = presets.get(key).params
    ref = modes(params)
    got = [m for m in modes(plant(params, road=form), mechanics(params)) if m.name != "static"]
    assert [m.name for m in got] == [m.name for m in ref]
    np.testing.assert_allclose([m.frequency_hz for m in got], [m.frequency_hz for m in ref],
                               rtol=1e-8)
    assert "heave" in [m.name for m in got] and "wheel hop" in [m.name for m in got]


def test_quarter_car_velocity_form_body_mode_is_heave_without_masses():
    names = [(m.name, round(m.frequency_hz, 2)) for m in modes(plant(QC, road="velocity"))]
    assert names == [("heave", 1.21), ("wheel hop", 13.58)]


def test_named_poles_of_closed_loops():
    lqr = lqr_design(plant(QC), {"heave_acc": 1.0, "travel": 156.0}, force_weight=1.6e-7)
    names = [m.name for m in named_poles(lqr.closed_loop)]
    assert names == ["heave", "wheel hop"]
    sky = skyhook_design(plant(P003), 3000.0)  # interconnect prefixes the state names
    assert any(s.startswith("half_car_pitch_") for s in sky.closed_loop.state_labels)
    got = {m.name for m in named_poles(sky.closed_loop, mechanics(P003))}
    assert {"heave", "pitch", "wheel hop"} <= got
    assert dof_of_velocity_state("quarter_car_wheel_vel") == "wheel"
    assert dof_of_velocity_state("wheel_vel_fl_shifted") == "wheel_fl"
    assert dof_of_velocity_state("half_car_roll_axle_heave_vel_shifted") == "axle_heave"
    assert dof_of_velocity_state("half_car_roll_heave_vel") == "heave"
    assert dof_of_velocity_state("travel_fl") is None


# ---------------------------------------------------------------- sine
def test_ramped_sine_starts_without_a_velocity_jump():
    s = roads.Sine(0.05, 1.0, domain="time", ramp_in=1.0)
    t = np.linspace(-0.5, 3.0, 35001)
    h, v = s.height(t), s.slope(t)
    assert abs(v[np.searchsorted(t, 0.0)]) < 1e-12 and np.all(h[t < 0] == 0)
    np.testing.assert_allclose(v[1:-1], np.gradient(h, t)[1:-1], atol=2e-5)
    plain = roads.Sine(0.05, 1.0, domain="time")
    late = t >= 1.0
    np.testing.assert_allclose(h[late], plain.height(t[late]), atol=1e-15)
    assert plain.slope(np.array([0.0]))[0] == pytest.approx(0.05 * 2 * np.pi)
    with pytest.raises(ValueError, match="ramp_in"):
        roads.Sine(0.05, 1.0, ramp_in=-1.0)


@pytest.mark.parametrize("kmh", [40.0, 100.0])
def test_steady_sine_amplitude_matches_a_long_simulation(kmh):
    p = plant(P003)
    delay = roads.rear_delay(P003.wheelbase, roads.kmh(kmh))
    amp = steady_sine_amplitude(p, "heave_acc", 1.0, 0.05, {"road_rear": delay})
    t = time_vector(60.0, 1e-3)
    res = simulate(p, roads.Sine(0.05, 1.0, domain="time", ramp_in=1.0), t,
                   speed=roads.kmh(kmh), wheelbase=P003.wheelbase)
    last = np.abs(res["heave_acc"][t > 55.0]).max()
    assert last == pytest.approx(amp, rel=2e-3)


# ---------------------------------------------------------------- the reports
def _figures(fast_reports, study):
    data = json.loads((fast_reports / study / "results.json").read_text())
    return {f["id"]: f for f in data["figures"]}


def test_003_sine_figures_depend_on_speed(fast_reports):
    f = _figures(fast_reports, "003")
    for d, m in (("passive", "first_peak_heave_acc"), ("passive", "steady_heave_acc_amplitude"),
                 ("sas_both", "steady_heave_amplitude")):
        a, b = f[f"{d}.sine40.{m}"]["ours"], f[f"{d}.sine100.{m}"]["ours"]
        assert abs(a - b) > 0.05 * max(a, b), (d, m, a, b)  # the wheelbase delay matters
    assert f["sine.closest_reading_worst_error_pct"]["ours"] > 10.0  # no reading fits


def test_comparison_within_limits_follows_the_peaks(fast_reports):
    f = _figures(fast_reports, "comparison")
    html = (fast_reports / "comparison" / "index.html").read_text()
    for d in ("passive", "skyhook", "pd", "sas", "lqr", "hinf"):
        for car in ("quarter", "full"):
            ratio = f[f"{d}.{car}.peak_tyre_load_ratio"]["ours"]
            inside = (ratio < 1.0 and f[f"{d}.{car}.peak_force"]["ours"] <= 2500.0
                      and f[f"{d}.{car}.peak_travel"]["ours"] <= 0.08)
            assert f[f"{d}.{car}.within_limits"]["ours"] == (1.0 if inside else 0.0)
            if ratio > 1.0:
                assert "lifts off" in f[f"{d}.{car}.peak_tyre_load_ratio"]["note"]
    assert "outside the limits" in html and "lifts off" in html
