"""H∞ state feedback with frequency weights (a band-limited comfort weight, whose
states the controller carries) on a full car in velocity form that no preset describes,
and the comparison's quarter-car H∞ determined by its problem (round-off perturbations
and BLAS thread counts move it < 1e-6)."""

import dataclasses
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from cars import suv
from conftest import ROOT

from suspctl import presets
from suspctl.design import comfort_band, hinf_state_feedback
from suspctl.model import car_model
from suspctl.report.runner import load_study
from suspctl.studies import find_studies

CMP = load_study(next(s for s in find_studies(ROOT / "designs") if s.id == "comparison"))
QC = presets.get("study002").params
#: a body-band comfort weight [Hz] (Butterworth: 2nd-order high-pass, 4th-order low-pass)
COMFORT_BAND = (0.5, 8.0)


def _hinf(params, scale, label="quarter"):
    fams, loads = CMP.families_for(params, label, fast=True)
    return fams["H∞"][0](scale), loads


def _quarter_fingerprint(params):
    d, loads = _hinf(params, 0.5)
    out = {"gamma_lmi": d.gamma_lmi, "gamma_achieved": d.gamma_achieved}
    for name, m in (("A", d.controller.A), ("B", d.controller.B), ("C", d.controller.C),
                    ("D", d.controller.D)):
        out[name] = np.asarray(m, dtype=float)
    sc = CMP.scenario_for(params, "quarter", "C", 3.0)
    out.update(CMP.metrics(CMP.simulate_scenario(d.closed_loop, sc), loads))
    return out


def _moved(a, b):
    return max(float(np.abs(np.asarray(a[k]) - np.asarray(b[k])).max()
                     / max(np.abs(np.asarray(b[k])).max(), 1e-300))
               for k in a if np.asarray(b[k]).size)


def test_the_quarter_car_hinf_is_determined_by_its_problem():
    """Round-off-sized changes of the car (masses and stiffnesses x (1 + 1e-12)) move
    the controller, γ and the road figures by < 1e-6 relative (they moved 0.5 % when
    γ sat on the invariant point and the LMI had a flat set of answers)."""
    base = _quarter_fingerprint(QC)
    for field in ("sprung_mass", "tyre_stiffness", "spring_stiffness"):
        bumped = dataclasses.replace(QC, **{field: getattr(QC, field) * (1 + 1e-12)})
        assert _moved(_quarter_fingerprint(bumped), base) < 1e-6, field


_THREADS_SCRIPT = """
import json, numpy as np
from suspctl import presets
from suspctl.report.runner import load_study
from suspctl.studies import find_studies
C = load_study(next(s for s in find_studies("designs") if s.id == "comparison"))
fams, _ = C.families_for(presets.get("study002").params, "quarter", fast=True)
d = fams["H∞"][0](0.5)
print(json.dumps({"g": d.gamma_lmi, "a": d.gamma_achieved,
                  "K": np.hstack([np.ravel(d.controller.C), np.ravel(d.controller.D)]).tolist()}))
"""


def test_the_quarter_car_hinf_is_the_same_under_one_and_two_blas_threads():
    out = []
    for threads in ("1", "2"):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads,
               "PYTHONPATH": str(ROOT / "src")}
        run = subprocess.run([sys.executable, "-c", _THREADS_SCRIPT], env=env, cwd=ROOT,
                             capture_output=True, text=True, timeout=600, check=True)
        out.append(json.loads(run.stdout.strip().splitlines()[-1]))
    one, two = out
    assert two["g"] == pytest.approx(one["g"], rel=1e-9)
    assert two["a"] == pytest.approx(one["a"], rel=1e-6)
    k1, k2 = np.array(one["K"]), np.array(two["K"])
    assert np.abs(k1 - k2).max() <= 1e-6 * np.abs(k1).max()


def test_band_limited_hinf_on_a_velocity_form_suv_no_preset_describes():
    """Frequency weights on a user's full car in velocity form (its road-warp
    integrator projected out): the controller carries the three comfort weights' states,
    the achieved norm agrees with the tests' own weighted frequency sweep, γ moves with
    the comfort weight, and a round-off change of the car moves γ and the gains < 1e-6."""
    car = suv()

    def design(params, rho):
        m = car_model(params, road="velocity")
        w = {a: np.sqrt(rho) * comfort_band(*COMFORT_BAND)
             for a in ("heave_acc", "pitch_acc", "roll_acc")}
        w["force"] = 1.0 / CMP.FORCE
        dist = [n for n in m.plant.input_labels if n.startswith("road_vel")]
        return hinf_state_feedback(m.plant, dist, w, method="riccati",
                                   gamma_margin=CMP.HINF_MARGIN), dist

    d, dist = design(car, 1.0)
    assert d.controller.nstates == 3 * comfort_band().nstates
    loop = d.closed_loop
    rows = [(o, 1.0, True) for o in ("heave_acc", "pitch_acc", "roll_acc")]
    rows += [(o, 1.0 / CMP.FORCE, False) for o in loop.output_labels
             if o.startswith("force_")]
    sub = loop[[loop.output_labels.index(o) for o, _, _ in rows],
               [loop.input_labels.index(n) for n in dist]]
    # the weighted loop's peak gain by a frequency sweep here, zoomed on its peak
    band = comfort_band(*COMFORT_BAND)

    def peak(hz):
        w = 2 * np.pi * hz
        G = np.asarray(sub.frequency_response(w).complex)  # (outputs, inputs, freqs)
        Wb = np.asarray(band.frequency_response(w).complex).reshape(-1)
        scale = np.array([[Wb if b else np.full_like(Wb, s)] for _, s, b in rows])[:, 0]
        Gw = G * scale[:, None, :]
        sv = np.array([np.linalg.svd(Gw[:, :, k], compute_uv=False)[0] for k in range(w.size)])
        return sv.max(), hz[int(np.argmax(sv))]

    hz = np.geomspace(0.01, 300.0, 3000)
    swept, at = peak(hz)
    for _ in range(3):
        swept, at = max((swept, at), peak(np.geomspace(at / 1.01, at * 1.01, 201)))
    assert swept == pytest.approx(d.gamma_achieved, rel=1e-4)
    assert design(car, 4.0)[0].info["gamma_optimal"] > 1.05 * d.info["gamma_optimal"]
    bumped = design(dataclasses.replace(car, sprung_mass=car.sprung_mass * (1 + 1e-12)),
                    1.0)[0]
    assert bumped.gamma_lmi == pytest.approx(d.gamma_lmi, rel=1e-9)
    K = np.asarray(d.controller.D)
    assert np.abs(np.asarray(bumped.controller.D) - K).max() <= 1e-6 * np.abs(K).max()


def test_the_comparison_channel_on_the_suv_in_deflection_coordinates():
    """The comparison's own full-car channel (per-corner travel and tyre deflection,
    comfort) on the SUV: a stable loop whose achieved norm is within the
    certificate, γ moved by the comfort scale."""
    from suspctl.signals import road_input

    car = suv(seat=False)
    m = car_model(car)
    dist = [road_input(c) for c in car.corners]

    def design(rho):
        return hinf_state_feedback(m.plant, dist, CMP.hinf_weights(m, rho), method="riccati",
                                   gamma_margin=CMP.HINF_MARGIN)

    d = design(1.0)
    assert d.gamma_achieved <= d.gamma_lmi * (1 + 1e-6)
    assert d.gamma_achieved >= d.info["gamma_optimal"] * (1 - 1e-6)
    assert design(4.0).info["gamma_optimal"] > 1.05 * d.info["gamma_optimal"]


@pytest.mark.slow
def test_fast_mode_tunes_every_family(fast_reports):
    """Fast mode tunes every active family (H∞ included), as its caption says: each has
    a tuned scale and says what stopped it."""
    data = json.loads((fast_reports / "comparison" / "results.json").read_text())
    figs = {f["id"]: f for f in data["figures"]}
    for car in ("quarter", "full"):
        for fid in ("skyhook", "pd", "sas", "lqr", "hinf"):
            scale = figs[f"{fid}.{car}.limit_scale"]
            assert "stopped by" in scale["note"], (fid, car, scale)
    html = (fast_reports / "comparison" / "index.html").read_text()
    assert "after tuning to the limit set" in html
