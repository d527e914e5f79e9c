"""A user's robustness scenarios (issue 19, section 3): two tracks related by a named
coherence model, a bump under one side only, a speed per scenario, roll and pitch
metrics, a γ that stays finite when a varied tyre gives a design a static road gain,
and the ``export_designs`` hook that hands a study's designs to ``suspctl robust``.

Each figure is checked by a second route (a frequency-domain integral, a plain
simulation, python-control's DC gain), on the SUV of ``examples/suv`` -- a full car
that is not a preset -- or on a quarter car where a full car adds nothing.
"""

import dataclasses
import json
import subprocess
import sys
import textwrap

import control
import numpy as np
import pytest
from conftest import ROOT

from suspctl import presets, roads, simulate
from suspctl.design import hinf_state_feedback
from suspctl.errors import InvalidRangeError, UnknownNameError
from suspctl.plants import full_car, quarter_car
from suspctl.robustness import (
    Analysis,
    Coherence,
    DesignSet,
    RoadFilter,
    evaluate,
    passive_design,
)
from suspctl.signals import REAR_CORNERS, RIGHT_CORNERS, corner_of
from suspctl.uncertain import Range, UncertainCar

SUV = presets.load(ROOT / "examples" / "suv" / "suv.toml").params
Q = presets.get("study002").params
SPEED = 20.0


def _suv_car(**kw):
    return UncertainCar(SUV, [Range("sprung_mass", SUV.sprung_mass, SUV.sprung_mass + 400)],
                        speed=SPEED, road_class="C", **kw)


def _frequency_rms(loop, outputs, coherence: Coherence, speed, wheelbase):
    """RMS by integrating the output spectrum of the two-track road (second route)."""
    rf = RoadFilter()
    a = 2 * np.pi * rf.n_c * speed
    q = rf.intensity("C", speed)
    w = np.concatenate([np.linspace(1e-4, 200, 8001), np.geomspace(200, 2e4, 1500)[1:]])
    delay = np.exp(-1j * w * wheelbase / speed)  # the rear wheels' delay, exact
    n = w / (2 * np.pi * speed)
    gamma = {"identical": np.ones_like(n), "independent": np.zeros_like(n),
             "rational": 1 / (1 + (n / coherence.n_half) ** 2)}[coherence.model]
    A, B, C, D = (np.asarray(x, float) for x in (loop.A, loop.B, loop.C, loop.D))
    ins = [k for k, nm in enumerate(loop.input_labels) if nm.startswith("road")]
    rows = [loop.output_labels.index(o) for o in outputs]
    M = 1j * w[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    H = C[rows][None] @ np.linalg.solve(M, B[:, ins][None]) + D[rows][:, ins][None]  # (F,p,m)
    names = [loop.input_labels[k] for k in ins]
    H = H * np.array([delay if corner_of(nm) in REAR_CORNERS else np.ones_like(w)
                      for nm in names]).T[:, None, :]
    right = np.array([corner_of(nm) in RIGHT_CORNERS for nm in names])
    L, R = H[:, :, ~right].sum(axis=2), H[:, :, right].sum(axis=2)
    S = np.abs(L) ** 2 + np.abs(R) ** 2 + 2 * gamma[:, None] * np.real(L * np.conj(R))
    var = np.trapezoid(S * (q / (w**2 + a**2))[:, None], w, axis=0) / np.pi
    out = dict(zip(outputs, np.sqrt(np.maximum(var, 0.0))))
    return out


@pytest.fixture(scope="module")
def suv_passive():
    return passive_design(full_car(SUV))


@pytest.mark.parametrize("model", ["identical", "independent", "rational"])
def test_two_track_rms_matches_the_spectral_integral(suv_passive, model):
    coh = Coherence(model, n_half=0.1)
    car = _suv_car()
    got = evaluate(suv_passive, car, car.nominal_row()[None],
                   analysis=Analysis(groups=("rms",), coherence=coh))
    ref = _frequency_rms(suv_passive.closed_loop, ["heave_acc", "roll_acc", "pitch_acc"], coh,
                         SPEED, SUV.wheelbase)
    for o in ("heave_acc", "pitch_acc"):
        assert got[f"rms_{o}"][0] == pytest.approx(ref[o], rel=2e-3)
    if model == "identical":  # one track under a symmetric car: no roll at all
        assert got["rms_roll_acc"][0] < 1e-6 * got["rms_pitch_acc"][0]
    else:
        assert got["rms_roll_acc"][0] == pytest.approx(ref["roll_acc"], rel=2e-3)


def test_correlated_tracks_lie_between_identical_and_independent(suv_passive):
    car = _suv_car()
    row = car.nominal_row()[None]
    rms = {m: evaluate(suv_passive, car, row, Analysis(groups=("rms",), coherence=m))
           for m in ("identical", "rational", "independent")}
    heave = [rms[m]["rms_heave_acc"][0] for m in ("identical", "rational", "independent")]
    roll = [rms[m]["rms_roll_acc"][0] for m in ("identical", "rational", "independent")]
    assert heave[0] > heave[1] > heave[2] and roll[0] < roll[1] < roll[2]


def test_a_bump_on_the_left_rolls_the_car_as_a_simulation_says(suv_passive):
    car = _suv_car()
    row = car.nominal_row()[None]
    bump = roads.HalfSineBump(0.05, 2.0, at=1.0)
    both = evaluate(suv_passive, car, row, Analysis(groups=("peak",), bump=bump))
    left = evaluate(suv_passive, car, row, Analysis(groups=("peak",), bump=bump,
                                                    bump_side="left"))
    assert both["peak_roll"][0] < 1e-9  # symmetric car, bump under both sides
    t = np.arange(0, 3.0 + 1e-12, 0.002)
    res = simulate(suv_passive.closed_loop, bump, t, speed=SPEED, wheelbase=SUV.wheelbase,
                   right=None)
    assert left["peak_roll"][0] == pytest.approx(np.abs(res["roll"]).max(), rel=1e-6)
    assert left["peak_pitch"][0] == pytest.approx(np.abs(res["pitch"]).max(), rel=1e-6)
    assert left["peak_heave_acc"][0] == pytest.approx(np.abs(res["heave_acc"]).max(), rel=1e-6)
    assert left["peak_roll"][0] > 1e-3


def test_a_scenario_speed_replaces_the_sample_speed(suv_passive):
    car = UncertainCar(SUV, [Range("speed", 10.0, 30.0)], speed=SPEED)
    rows = np.array([[10.0], [30.0]])
    free = evaluate(suv_passive, car, rows, Analysis(groups=("peak",)))
    fixed = evaluate(suv_passive, car, rows, Analysis(groups=("peak",), speed=10.0))
    assert free["peak_travel"][0] != pytest.approx(free["peak_travel"][1], rel=1e-3)
    assert fixed["peak_travel"][1] == fixed["peak_travel"][0] == free["peak_travel"][0]


@pytest.fixture(scope="module")
def suv_hinf():
    """The SUV's H∞ design of examples/suv (displacement plant, deflection coordinates)."""
    from suspctl.design import rules
    from suspctl.model import car_model
    from suspctl.signals import road_input

    model = car_model(SUV)
    return hinf_state_feedback(
        model.plant, [road_input(c) for c in SUV.corners],
        {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0, "force": 1e-3},
        constraints=rules.peak_constraints(model, 0.08, 3000.0, 0.04, tyre=False))


def test_gamma_stays_finite_and_the_static_gain_is_reported_when_the_tyre_varies(suv_hinf):
    h = suv_hinf
    tyres = [f"{c}.tyre_stiffness" for c in ("fr", "rl", "rr")]
    car = UncertainCar(SUV, [Range.tolerance("fl.tyre_stiffness", 0.2, also=tuple(tyres))],
                       speed=SPEED)
    kt = SUV.fl.tyre_stiffness
    m = evaluate(h, car, np.array([[kt], [1.2 * kt]]), Analysis(groups=("hinf",)))
    assert m["static_gain"][0] == 0.0
    assert m["gamma"][0] == pytest.approx(h.gamma_achieved, rel=1e-6)
    assert np.isfinite(m["gamma"][1]) and m["static_gain"][1] > 1e-3
    # second route: the closed loop on the stiffer tyres, by python-control
    stiff = dataclasses.replace(SUV, **{c: dataclasses.replace(getattr(SUV, c),
                                                               tyre_stiffness=1.2 * kt)
                                        for c in SUV.corners})
    loop = h.close(full_car(stiff))
    perf = h.info["performance"]
    z = np.vstack([np.eye(len(loop.output_labels))[[loop.output_labels.index(o)]]
                   * (perf["force"] if o.startswith("force") else perf[o])
                   for o in loop.output_labels
                   if o in perf or (o.startswith("force") and o in h.actuators)])
    ins = [k for k, nm in enumerate(loop.input_labels) if nm.startswith("road")]
    G = control.ss(loop.A, loop.B[:, ins], z @ loop.C, z @ loop.D[:, ins])
    G0 = np.atleast_2d(control.dcgain(G))
    assert m["static_gain"][1] == pytest.approx(np.linalg.svd(G0, compute_uv=False)[0],
                                                rel=1e-6)
    w = np.geomspace(0.01, 1e3, 3000)
    resp = G(1j * w)  # (p, m, F)
    dyn = max(np.linalg.svd((resp[:, :, k] - G0) / (1j * wk), compute_uv=False)[0]
              for k, wk in enumerate(w))
    assert dyn <= m["gamma"][1] * (1 + 1e-6) and dyn >= m["gamma"][1] * (1 - 1e-2)


def test_bad_scenarios_are_refused_naming_the_choice():
    with pytest.raises(UnknownNameError, match="independent"):
        Coherence("isotropic")
    with pytest.raises(UnknownNameError, match="left"):
        Analysis(bump_side="middle")
    with pytest.raises(InvalidRangeError, match="m/s"):
        Analysis(speed=0.0)
    car = UncertainCar(Q, [Range.tolerance("damping", 0.1)])
    d = {"passive": passive_design(quarter_car(Q))}
    with pytest.raises(InvalidRangeError, match="repeat"):
        DesignSet("q", car, d, (Analysis(name="a"), Analysis(name="a")))
    with pytest.raises(TypeError, match="Analysis"):
        DesignSet("q", car, d, ("bump",))


_OWN_STUDY = '''\
    """My quarter car: passive and skyhook, robust over the load."""
    from suspctl import presets, roads
    from suspctl.design import skyhook_design
    from suspctl.plants import quarter_car
    from suspctl.robustness import Analysis, DesignSet, Requirement, passive_design
    from suspctl.uncertain import Range, UncertainCar

    STUDY = "mine"


    def export_designs(fast=False):
        car = presets.get("study002").params
        p = quarter_car(car)
        uc = UncertainCar(car, [Range("sprung_mass", car.sprung_mass, car.sprung_mass + 100)])
        return DesignSet("my car", uc, {"passive": passive_design(p),
                                        "skyhook": skyhook_design(p, 2000.0)},
                         (Analysis(name="slow bump", speed=5.0, groups=("peak",), dt=0.005),
                          Analysis(name="rough")),
                         (Requirement("peak_travel", 0.1),))


    def main(out_dir, fast=False):
        raise RuntimeError("the report is not what suspctl robust runs")
'''


def test_suspctl_robust_runs_a_users_study_by_its_hook(tmp_path, capsys):
    from suspctl.cli import main

    (tmp_path / "mine.py").write_text(textwrap.dedent(_OWN_STUDY))
    out = tmp_path / "reports"
    assert main(["robust", "mine", "--designs", str(tmp_path), "--samples", "6",
                 "--out", str(out)]) == 0
    data = json.loads((out / "mine_robust" / "results.json").read_text())
    ids = {f["id"]: f["ours"] for f in data["figures"]}
    assert ids["my_car.slow_bump.skyhook.yield"] == 100.0
    html = (out / "mine_robust" / "index.html").read_text()
    assert "static_gain" in html and "peak_travel" in html and "under every wheel" in html
    assert (out / "index.html").exists()


def test_a_study_without_the_hook_is_refused_before_it_is_imported(tmp_path, capsys):
    from suspctl.cli import main

    (tmp_path / "plain.py").write_text('"""Plain."""\nraise SystemExit("imported!")\n'
                                       'STUDY = "plain"\n\ndef main(out_dir, fast=False):\n'
                                       '    pass\n')
    assert main(["robust", "plain", "--designs", str(tmp_path), "--samples", "4"]) == 2
    err = capsys.readouterr().err
    assert "export_designs(fast=False)" in err and "DesignSet" in err


def test_the_shipped_robustness_study_exports_its_designs_and_keeps_its_report():
    from suspctl.studies import find_studies, robust_entry, select_studies

    (study,) = select_studies(find_studies(ROOT / "designs"), ["robustness"])
    assert robust_entry(study) == "main"  # its hand-built report wins
    assert "def export_designs(fast: bool = False)" in study.path.read_text(encoding="utf-8")
    (suv,) = select_studies(find_studies(ROOT / "examples" / "suv"), ["suv"])
    assert robust_entry(suv) == "export_designs"


def test_help_and_cli_errors_do_not_import_the_numerical_stack(tmp_path):
    """What keeps ``suspctl --help`` and every error under 1 s: nothing heavy loaded."""
    code = textwrap.dedent(f"""
        import sys
        from suspctl.cli import main
        for argv in (["--help"], ["robust", "--help"], ["modes", "nope"],
                     ["modes", "--car", "{tmp_path}/none.toml"], ["report", "nope"],
                     ["show", "nope", "--out", "{tmp_path}"],
                     ["robust", "nope", "--samples", "4"],
                     ["robust", "robustness", "--samples", "0"], ["list"]):
            try:
                main(argv)
            except SystemExit:
                pass
        heavy = [m for m in ("control", "scipy", "matplotlib", "cvxpy", "numba", "distributed")
                 if m in sys.modules]
        print("HEAVY", heavy)
    """)
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert "HEAVY []" in proc.stdout, proc.stdout + proc.stderr
