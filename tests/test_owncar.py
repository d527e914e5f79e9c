"""A car and a study of one's own: car files, reports without a paper, notebook
displays, specs with units, defaults that do not surprise."""

import json
import math
import warnings

import control
import numpy as np
import pytest
from conftest import ROOT
from matplotlib.figure import Figure

from suspctl import presets, roads, simulate
from suspctl.analysis import frequency_response, modes, transmissibility, weighting_gain
from suspctl.carfile import car_toml, load_car
from suspctl.cli import main as cli
from suspctl.closedloop import displacement_form
from suspctl.design import hinf_state_feedback, lqr_design
from suspctl.errors import CarFileError
from suspctl.params import QuarterCar
from suspctl.plants import mechanics, quarter_car
from suspctl.report import Report, add_parameters
from suspctl.sim import time_vector
from suspctl.specs import (
    ComfortLimit,
    PeakLimit,
    PeakTravel,
    Scenario,
    Stable,
    assert_specs,
    evaluate_specs,
)

PICKUP = ROOT / "examples" / "pickup" / "pickup.toml"


@pytest.fixture(scope="module")
def pickup():
    return load_car(PICKUP)


# ------------------------------------------------------------------ car files
def test_pickup_car_file_gives_the_hand_computed_modes(pickup):
    assert pickup == QuarterCar(600.0, 70.0, 40e3, 3e3, 300e3)
    an = modes(pickup)
    k_series = 40e3 * 300e3 / (40e3 + 300e3)  # spring and tyre in series, wheel fixed
    body = math.sqrt(k_series / 600.0) / (2 * math.pi)
    wheel = math.sqrt((40e3 + 300e3) / 70.0) / (2 * math.pi)  # body held still
    assert an.find("heave", which="undamped").frequency_hz == pytest.approx(body, rel=0.02)
    assert an.find("wheel hop", which="undamped").frequency_hz == pytest.approx(wheel, rel=0.02)


@pytest.mark.parametrize("name", presets.names())
def test_every_preset_round_trips_through_a_car_file(tmp_path, name):
    car = presets.get(name).params
    path = tmp_path / f"{name}.toml"
    path.write_text(car_toml(car))
    assert load_car(path) == car
    assert presets.load(path).params == car


def _write(tmp_path, text, name="car.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


QC = """[quarter_car]
sprung_mass = 600.0
unsprung_mass = 70.0
spring_stiffness = 40e3
damping = 3e3
tyre_stiffness = 300e3
"""


@pytest.mark.parametrize("text, words", [
    (QC.replace("damping = 3e3", "damper = 3e3"), ["unknown key 'damper'", "[quarter_car]",
                                                    "damping"]),
    (QC.replace("sprung_mass = 600.0", 'sprung_mass = "600"'),
     ["sprung_mass", "must be a number [kg]", "a string"]),
    (QC.replace("sprung_mass = 600.0", "sprung_mass = true"), ["sprung_mass", "a boolean"]),
    (QC.replace("tyre_stiffness = 300e3\n", ""), ["missing key 'tyre_stiffness'", "[N/m]"]),
    (QC.replace("damping = 3e3", "damping = -3e3"), ["damping", "must be finite and >= 0"]),
    (QC + "\n[full_car]\n", ["exactly one car table", "[quarter_car], [full_car]"]),
    ("name = 'x'\n", ["exactly one car table", "none"]),
    (QC + "colour = 'red'\n", ["unknown key 'colour'"]),
    ("car = 1\n" + QC, ["unknown top-level key 'car'", "[half_car_pitch]"]),
    ("[quarter_car\n", ["not valid TOML"]),
    ("assumptions = 'one'\n" + QC, ["assumptions", "an array of strings"]),
])
def test_bad_car_files_name_the_file_and_the_key(tmp_path, text, words):
    path = _write(tmp_path, text)
    with pytest.raises(CarFileError) as err:
        load_car(path)
    message = str(err.value)
    assert str(path) in message
    for w in words:
        assert w in message, (w, message)


def test_nested_parts_are_sub_tables_and_checked_too(tmp_path):
    car = presets.get("study001").params
    text = car_toml(car)
    assert "[full_car.fl]" in text and "[full_car.seat]" in text
    bad = text.replace("[full_car.rr]\nunsprung_mass", "[full_car.rr]\nunsprung_mas")
    with pytest.raises(CarFileError, match=r"\[full_car\.rr\] unknown key 'unsprung_mas'"):
        load_car(_write(tmp_path, bad))
    no_corner = text.split("[full_car.fl]")[0]
    with pytest.raises(CarFileError, match=r"missing a \[full_car\.fl\] table"):
        load_car(_write(tmp_path, no_corner, "b.toml"))
    no_seat = text.split("[full_car.seat]")[0]
    assert load_car(_write(tmp_path, no_seat, "c.toml")).seat is None


def test_modes_command_takes_a_car_file(tmp_path, capsys):
    assert cli(["modes", "--car", str(PICKUP)]) == 0
    out = capsys.readouterr().out
    assert "pickup" in out and "heave" in out and "1.220" in out
    bad = _write(tmp_path, QC.replace("damping", "dumping"))
    assert cli(["modes", "--car", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'dumping'" in err and str(bad) in err and "Traceback" not in err
    assert cli(["modes", "--car", str(tmp_path / "none.toml")]) == 2


def test_presets_load_takes_names_and_files():
    assert presets.load("study002") is presets.get("study002")
    p = presets.load(str(PICKUP))
    assert p.name == "pickup" and p.assumptions and p.study is None
    with pytest.raises(KeyError, match="unknown preset 'nope'"):
        presets.load("nope")


# --------------------------------------------------------------- reports
def test_a_report_without_a_paper_has_no_table_of_dashes(tmp_path, pickup):
    rep = Report("own", "own study", "my notes")
    add_parameters(rep, pickup)  # a bare parameter set
    rep.section("Results")
    rep.record("a.peak", "peak", "m", 0.1)
    rep.record("a.rms", "rms", "m/s²", 0.5, note="from a 20 s run")
    folder = rep.write(tmp_path)
    html = (folder / "index.html").read_text()
    assert "Published figures next to ours" not in html and "Our figures" in html
    assert "no published figures to compare with" in html
    data = json.loads((folder / "results.json").read_text())
    assert [f["paper"] for f in data["figures"]] == [None, None]
    assert data["figures"][1]["note"] == "from a 20 s run"
    # every table-of-contents link has its target
    import re

    targets = re.findall(r'href="#([^"]+)"', html)
    ids = set(re.findall(r'id="([^"]+)"', html))
    assert targets and set(targets) <= ids
    assert "parameters-quartercar" in targets


def test_a_second_parameter_set_lists_only_what_differs(tmp_path):
    rep = Report("two", "two cars", "s")
    add_parameters(rep, "study000")
    add_parameters(rep, "study000_absorber")
    tables = [b for s in rep.sections for b in s["blocks"] if b["kind"] == "table"]
    assert tables[0]["collapsed"]  # 30 rows: folded
    diff = [r[0]["text"] for r in tables[1]["rows"]]
    assert diff and all(d.startswith("absorber.") for d in diff)


# ------------------------------------------------------------------ specs
def test_spec_rows_carry_unit_and_relation_everywhere(tmp_path, pickup):
    p = quarter_car(pickup)
    bump = Scenario("bump", roads.CosineBump(0.05, 2.0), duration=3.0, speed=10.0)
    rows = evaluate_specs(p, [Stable(), PeakTravel(0.01, bump)])
    assert [(r.unit, r.relation) for r in rows] == [("1/s", "<"), ("m", "<=")]
    with pytest.raises(AssertionError) as err:
        assert_specs(p, [PeakTravel(0.01, bump)])
    assert "<= 0.01" in str(err.value) and " m " in str(err.value)
    rep = Report("s", "s", "s")
    rep.add_specs(rows)
    spec = json.loads((rep.write(tmp_path) / "results.json").read_text())["specs"][1]
    assert spec["unit"] == "m" and spec["relation"] == "<="
    assert "<= 0.01" in repr(rows) and "<td" in rows._repr_html_()


def test_angle_specs_are_in_degrees_like_the_plots():
    car = presets.get("study003").params
    from suspctl.plants import plant

    sys = plant(car)
    step = Scenario("step", roads.Step(0.05, at=0.5, domain="time"), duration=3.0, delay=0.0)
    row = evaluate_specs(sys, [PeakLimit("pitch", 0.1, step)])[0]
    res = step.run(sys)
    assert row.unit == "deg"
    assert row.value == pytest.approx(np.degrees(np.abs(res["pitch"]).max()))
    assert row.limit == pytest.approx(np.degrees(0.1))


def test_comfort_spec_is_the_weighted_rms_of_a_sine():
    f0, amp = 5.0, 0.8  # m/s² at 5 Hz, where Wk is close to 1
    # heave_acc = road: a pure feedthrough (one idle state, simulate needs one)
    sys = control.ss([[-1.0]], [[0.0]], [[0.0]], [[1.0]], inputs=["road"], outputs=["heave_acc"])
    road = roads.Sine(amp, 1 / f0, domain="time")
    sc = Scenario("sine", road, duration=20.0, dt=1e-3)
    row = evaluate_specs(sys, [ComfortLimit(0.63, sc, window=(5.0, 20.0))])[0]
    expected = amp / math.sqrt(2) * float(weighting_gain(f0)[0])
    assert row.value == pytest.approx(expected, rel=0.01)
    assert row.unit == "m/s²" and row.relation == "<=" and row.passed == (expected <= 0.63)


# ---------------------------------------------------------------- notebook
def test_reprs_are_short_and_html_is_a_table(pickup):
    p = quarter_car(pickup)
    lqr = lqr_design(p, {"heave_acc": 1.0, "travel": 1e4}, 1e-8)
    res = lqr.simulate(roads.CosineBump(0.05, 2.0), time_vector(2.0, 1e-3), speed=10.0)
    fr = frequency_response(p, "road", "heave_acc")
    an = modes(pickup)
    for obj in (an, lqr, res, fr, evaluate_specs(lqr, [Stable()])):
        text = repr(obj)
        html = obj._repr_html_()
        assert len(text.splitlines()[0]) < 200 and "array(" not in text, text
        assert html.startswith("<table") and "array(" not in html
    assert "heave 1.24 Hz" in repr(an)
    assert "lqr" in repr(lqr) and "stable" in lqr._repr_html_()
    assert "3 specs" not in repr(evaluate_specs(lqr, [Stable()]))


def test_plots_take_ax_and_return_the_figure(pickup):
    from suspctl.plotting import plot_frequency_responses, plot_poles

    fig = Figure()
    a1, a2, a3 = fig.subplots(3)
    p = quarter_car(pickup)
    assert plot_poles({"passive": modes(pickup)}, ax=a1) is fig
    fr = frequency_response(p, "road", "heave_acc")
    assert plot_frequency_responses({"passive": fr}, ax=(a2, a3)) is fig
    res = simulate(p, roads.Step(-0.03, at=0.1, domain="time"), time_vector(1.0, 1e-3))
    assert isinstance(res.plot("heave", "travel"), Figure)
    assert res.plot("heave", ax=Figure().subplots()).axes[0].get_ylabel().endswith("[m]")
    with pytest.raises(ValueError, match="needs 2 Axes"):
        plot_frequency_responses({"p": fr}, ax=a1)


def test_no_offset_notation_and_overlaps_are_said():
    from suspctl.plotting import plot_pareto, plot_responses

    F = np.column_stack([np.linspace(1, 2, 20), 0.8307 + 1e-5 * np.linspace(0, 1, 20)])
    fig = plot_pareto(F, "x [-]", "y [-]")
    fig.canvas.draw() if hasattr(fig.canvas, "draw") else None
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()
    ax = fig.axes[0]
    assert ax.yaxis.get_offset_text().get_text() == ""
    p = quarter_car(QuarterCar(600.0, 70.0, 40e3, 3e3, 300e3))
    t = time_vector(1.0, 1e-3)
    r = simulate(p, roads.Step(0.03, domain="time"), t)
    fig = plot_responses({"a": r, "b": r}, ["heave"])
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == ["a", "b (on top of a)"]


def test_to_dataframe_or_a_clear_import_error(monkeypatch, pickup):
    import sys

    res = simulate(quarter_car(pickup), roads.Step(0.03, domain="time"), time_vector(0.1, 1e-3))
    try:
        import pandas  # noqa: F401
    except ImportError:
        pass
    else:
        df = res.to_dataframe()
        assert list(df.columns) == list(res.output_names) and df.index.name == "t"
        assert len(modes(pickup).to_dataframe()) == 2
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match="pip install pandas"):
        res.to_dataframe()


# ------------------------------------------------------- defaults that do not surprise
def test_velocity_form_loops_take_a_step_road_exactly(pickup):
    t = time_vector(3.0, 1e-3)
    step = roads.Step(0.03, at=0.2, domain="time")
    by_disp = simulate(quarter_car(pickup), step, t)
    by_vel = simulate(quarter_car(pickup, road="velocity"), step, t)
    for name in ("heave_vel", "travel", "heave_acc", "tyre_defl", "tyre_force"):
        np.testing.assert_allclose(by_vel[name], by_disp[name], atol=1e-9 * max(
            1.0, np.abs(by_disp[name]).max()))
    # a velocity-form design on a step: static deflections return to zero
    lqr = lqr_design(quarter_car(pickup, road="velocity"), {"heave_acc": 1.0, "travel": 1e4},
                     1e-8)
    res = lqr.simulate(step, time_vector(15.0, 1e-3))
    assert np.abs(res["travel"]).max() > 1e-3  # it moved
    assert abs(res["travel"][-1]) < 1e-6 and abs(res["tyre_defl"][-1]) < 1e-6  # and settled
    fr = frequency_response(displacement_form(quarter_car(pickup, road="velocity")), "road",
                            "heave_acc", [1.0])
    ref = frequency_response(quarter_car(pickup), "road", "heave_acc", [1.0])
    assert fr.response[0] == pytest.approx(ref.response[0], rel=1e-9)


def test_negative_heights_are_potholes(pickup):
    res = simulate(quarter_car(pickup), roads.Step(-0.03, domain="time"),
                   time_vector(10.0, 1e-3))
    assert res["heave"][-1] == pytest.approx(-0.03, rel=1e-3)
    assert roads.CosineBump(-0.02, 1.0).height(0.5) == pytest.approx(-0.02)
    with pytest.raises(ValueError, match="non-zero"):
        roads.Step(0.0)


def test_implausible_speeds_warn_and_name_kmh():
    t = time_vector(1.0, 1e-2)
    with pytest.warns(UserWarning, match=r"roads\.kmh\(80\)"):
        roads.road_inputs(["road"], t, roads.CosineBump(0.05, 1.0), speed=80.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        roads.road_inputs(["road"], t, roads.CosineBump(0.05, 1.0), speed=roads.kmh(80))


def test_profiles_name_their_fields_alike():
    s = roads.Sine(0.01, 2.0, at=0.5)
    with pytest.warns(DeprecationWarning, match="is now"):
        old = roads.Sine(amplitude=0.01, period=2.0, start=0.5)
    assert old == s and s.start == 0.5 and s.amplitude == 0.01
    for cls in (roads.Step, roads.HalfSineBump, roads.CosineBump, roads.Sine, roads.PulseTrain,
                roads.Square, roads.Triangle, roads.GaussianPulse):
        names = [f for f in cls.__dataclass_fields__]
        assert "at" in names, cls
        assert names[0] in ("height_m", "amplitude_m"), cls


def test_one_argument_order_and_the_old_one_still_understood(pickup):
    p = quarter_car(pickup)
    new = transmissibility(p, "road", "travel", f=[2.0])
    with pytest.warns(DeprecationWarning, match="input, output"):
        old = transmissibility(p, "travel", "road", f=[2.0])
    assert old.response[0] == new.response[0] and old.output == "travel"


def test_errors_do_not_leak_internals(pickup):
    pv = quarter_car(pickup, road="velocity")
    one = hinf_state_feedback(pv, "road_vel", {"heave_acc": 1.0, "force": 1e-3})
    assert one.gamma_achieved == pytest.approx(
        hinf_state_feedback(pv, ["road_vel"], {"heave_acc": 1.0, "force": 1e-3}).gamma_achieved)
    no_force = control.ss(pv.A, np.asarray(pv.B)[:, :1], pv.C, np.asarray(pv.D)[:, :1],
                          inputs=["road_vel"], outputs=list(pv.output_labels),
                          states=list(pv.state_labels))
    with pytest.raises(ValueError, match="force inputs"):
        lqr_design(no_force, {"heave_acc": 1.0})


def test_iso8608_rms_is_reachable_from_analysis():
    from suspctl import analysis, covariance

    assert analysis.iso8608_rms is covariance.iso8608_rms and "Lyapunov" in analysis.__doc__


def test_velocity_form_loops_get_named_modes(pickup):
    pv = quarter_car(pickup, road="velocity")
    named = modes(pv, mechanics_model=mechanics(pickup))
    ref = modes(pickup)
    assert [m.name for m in named] == [m.name for m in ref]
    np.testing.assert_allclose([m.frequency_hz for m in named], [m.frequency_hz for m in ref],
                               rtol=1e-9)


def test_readme_car_file_is_the_example(tmp_path):
    readme = (ROOT / "README.md").read_text()
    assert PICKUP.read_text().strip() in readme
    assert "suspctl report --designs" in readme and "Path(" not in readme.split(
        "## Write your own study")[0][-10:]
