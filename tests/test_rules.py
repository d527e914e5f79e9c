"""The tuning rules of suspctl.design.rules and the seed GA set-ups of suspctl.presets,
against values worked out by hand from the cars' tables."""

import numpy as np
import pytest

from suspctl import presets
from suspctl.design import rules, study002_ga
from suspctl.design.rules import (
    absorber_reach,
    bryson_weights,
    modal_mass_stiffness,
    pd_mode_gains,
    peak_constraints,
    sas_gains,
    skyhook_coefficients,
    static_tyre_deflections,
)
from suspctl.errors import UnknownNameError
from suspctl.model import car_model

QC = presets.get("study002").params  # m_s 210, m_u 21, k 12394, c 1395, k_t 148728
P003 = presets.get("study003").params
P000 = presets.get("study000").params


def quarter_car_body_omega2(ms, mu, k, kt):
    """Smaller root of ms mu w⁴ - (k mu + (k + kt) ms) w² + k kt = 0 (undamped 2-DOF)."""
    b = k * mu + (k + kt) * ms
    return (b - np.sqrt(b**2 - 4 * ms * mu * k * kt)) / (2 * ms * mu)


# ------------------------------------------------------------ modal mass, stiffness
def test_quarter_car_heave_mass_and_stiffness_by_hand():
    (mode, (m, k)), = modal_mass_stiffness(QC).items()
    assert mode == "heave" and m == 210.0
    w2 = quarter_car_body_omega2(210.0, 21.0, 12394.0, 148728.0)
    assert k == pytest.approx(210.0 * w2, rel=1e-9)
    # below the spring and tyre in series (the wheel's inertia lowers it further)
    assert k < 12394.0 * 148728.0 / (12394.0 + 148728.0)


def test_half_car_heave_and_pitch_are_eigenvalues_of_the_hand_built_model():
    a, b, kf, kr, kt, mu = 1.4, 1.7, 35_000.0, 38_000.0, 190_000.0, 59.0
    # DOFs z, theta, z_front wheel, z_rear wheel; deflections z - a th - zf, z + b th - zr
    K = np.array([[kf + kr, -kf * a + kr * b, -kf, -kr],
                  [-kf * a + kr * b, kf * a**2 + kr * b**2, kf * a, -kr * b],
                  [-kf, kf * a, kf + kt, 0.0],
                  [-kr, -kr * b, 0.0, kr + kt]])
    M = np.diag([1500.0, 2160.0, mu, mu])
    eig = np.sort(np.linalg.eigvals(np.linalg.solve(M, K)).real)
    modal = modal_mass_stiffness(P003)
    assert list(modal) == ["heave", "pitch"]
    assert modal["heave"][0] == 1500.0 and modal["pitch"][0] == 2160.0
    got = sorted(k / m for m, k in modal.values())
    np.testing.assert_allclose(got, eig[:2], rtol=1e-9)  # the two body modes


def test_full_car_has_no_warp_and_the_table_inertias():
    modal = modal_mass_stiffness(car_model(P000))
    assert list(modal) == ["heave", "pitch", "roll"]
    assert [m for m, _ in modal.values()] == [840.0, 1100.0, 820.0]


# ------------------------------------------------------------------- skyhook
def test_skyhook_coefficient_per_corner_by_hand():
    # c = 2 ζ sqrt(k m_s / n): the body share m_s/n on its corner spring k at ratio ζ
    quarter = 2 * 0.7 * np.sqrt(QC.spring_stiffness * QC.sprung_mass)  # ≈ 2258.6 N·s/m
    assert skyhook_coefficients(QC) == {"force": pytest.approx(quarter, rel=1e-12)}
    c = skyhook_coefficients(P000, zeta=0.7)  # 10 kN/m corners, 840/4 kg each: ≈ 2028.8
    assert c == {f"force_{k}": pytest.approx(
        2 * 0.7 * np.sqrt(P000.corners[k].spring_stiffness * P000.sprung_mass / 4), rel=1e-12)
        for k in ("fl", "fr", "rl", "rr")}
    assert skyhook_coefficients(QC, zeta=0.35)["force"] == pytest.approx(quarter / 2, rel=1e-12)
    with pytest.raises(ValueError, match="zeta"):
        skyhook_coefficients(QC, zeta=0.0)


# ----------------------------------------------------------------------- SAS
def test_sas_gains_by_hand():
    k = 210.0 * quarter_car_body_omega2(210.0, 21.0, 12394.0, 148728.0)
    g = sas_gains(QC)
    spring, sky = g.attitude["heave"]
    assert spring == pytest.approx(0.05 * k, rel=1e-12)
    assert sky == pytest.approx(1.4 * np.sqrt(k * 210.0), rel=1e-12)
    assert g.ride == {"": (0.0, pytest.approx(0.2 * 1395.0))}
    g3 = sas_gains(QC, zeta=0.5, spring=0.1, ride_damping=0.5, scale=3.0)
    assert g3.attitude["heave"] == (pytest.approx(0.3 * k), pytest.approx(3.0 * np.sqrt(k * 210.0)))
    assert g3.ride[""] == (0.0, pytest.approx(1.5 * 1395.0))
    assert set(sas_gains(P003).ride) == {"front", "rear"}
    with pytest.raises(ValueError, match="spring"):
        sas_gains(QC, spring=-0.1)


# ------------------------------------------------------------------------ PD
def test_pd_spreads_the_heave_gains_by_inertia_over_mass():
    g = pd_mode_gains(P003, 2e4, 4e3)
    assert g["heave"] == (pytest.approx(2e4), pytest.approx(4e3))
    assert g["pitch"] == (pytest.approx(2e4 * 2160 / 1500), pytest.approx(4e3 * 2160 / 1500))
    assert pd_mode_gains(P003, 2e4, 4e3, scale=0.5)["pitch"][0] == pytest.approx(1e4 * 1.44)
    with pytest.raises(UnknownNameError, match="heave"):  # the roll-plane car: roll only
        pd_mode_gains(presets.get("study004").params, 1.0, 1.0)


# ------------------------------------------------------------------- Bryson
def test_bryson_weights_by_hand():
    defl = 9.81 * (210.0 + 21.0) / 148728.0  # static tyre deflection, 15.24 mm
    assert static_tyre_deflections(QC) == {"": pytest.approx(defl, rel=1e-12)}
    w = bryson_weights(QC, stroke=0.08, comfort=2.0)
    assert w == {"travel": pytest.approx(156.25), "tyre_defl": pytest.approx(1 / defl**2),
                 "heave_acc": 2.0}
    w3 = bryson_weights(P003, stroke=0.1)
    front = (9.81 * 1500 * 1.7 / 3.1 + 9.81 * 59) / 190_000.0
    assert w3["tyre_defl_front"] == pytest.approx(1 / front**2, rel=1e-12)
    assert list(w3) == ["travel_front", "tyre_defl_front", "travel_rear", "tyre_defl_rear",
                        "heave_acc", "pitch_acc"]  # no roll_acc on a pitch-plane car
    assert set(bryson_weights(P000, 0.08)) >= {"roll_acc", "travel_rr", "tyre_defl_fl"}
    with pytest.raises(ValueError, match="stroke"):
        bryson_weights(QC, stroke=0.0)


def test_peak_constraints_limit_travel_tyre_and_force():
    cons = peak_constraints(QC, 0.08, 2500.0, 0.01)
    defl = 9.81 * 231.0 / 148728.0
    assert [(c.signal, c.limit, c.energy) for c in cons] == [
        ("travel", 0.08, 0.01), ("tyre_defl", pytest.approx(defl), 0.01), ("force", 2500.0, 0.01)]
    full = peak_constraints(P000, 0.08, 2500.0, 0.04, tyre=False)
    assert [c.signal for c in full] == ["travel_fl", "travel_fr", "travel_rl", "travel_rr",
                                        "force"]


# ----------------------------------------------------------- absorber reach
def test_absorber_reach_follows_the_bounds():
    car = presets.get("study000_absorber").params  # y = -0.1 m, roll inertia 820 kg·m²
    reach = absorber_reach(car, presets.ga_space("000")[0])
    assert reach.max_tuning_frequency_hz == pytest.approx(np.sqrt(100.0 / 1.0) / (2 * np.pi))
    assert reach.max_roll_inertia_ratio == pytest.approx(10.0 * 0.1**2 / 820.0)
    # four times the stiffness doubles the reachable frequency; twice the mass, the ratio
    wider = absorber_reach(car, {"absorber.mass": (1.0, 20.0),
                                 "absorber.stiffness": (5.0, 400.0)})
    assert wider.max_tuning_frequency_hz == pytest.approx(2 * reach.max_tuning_frequency_hz)
    assert wider.max_roll_inertia_ratio == pytest.approx(2 * reach.max_roll_inertia_ratio)
    with pytest.raises(ValueError, match="no absorber"):
        absorber_reach(P000, presets.ga_space("000")[0])
    with pytest.raises(UnknownNameError, match="absorber.stiffness"):
        absorber_reach(car, {"absorber.mass": (1.0, 10.0)})


# ------------------------------------------------------------ GA set-ups
def test_ga_bounds_are_copies_and_unknown_studies_are_named():
    v, ties = presets.ga_space("002")
    v["damping"] = (0.0, 1.0)
    ties.clear()
    assert presets.ga_space("002") == (
        {"unsprung_mass": (15.0, 35.0), "spring_stiffness": (8000.0, 20000.0),
         "damping": (500.0, 2500.0)},
        {"sprung_mass": ("unsprung_mass", 10.0), "tyre_stiffness": ("spring_stiffness", 12.0)})
    assert presets.ga_space("000")[1] == {}
    with pytest.raises(UnknownNameError, match="001"):
        presets.ga_space("001")


def test_study002_ga_is_the_thesis_problem():
    from suspctl.design import evaluate_objectives

    ga = study002_ga()
    assert ga.template == QC
    assert ga.ties == {"sprung_mass": ("unsprung_mass", 10.0),
                       "tyre_stiffness": ("spring_stiffness", 12.0)}
    # the thesis prints RMS body acceleration 2.569 m/s² over 0-2 s for its initial design
    rc, rh = evaluate_objectives([QC], ga.objectives)[0]
    assert rc == pytest.approx(2.569, rel=0.01)
    other = study002_ga({"tyre_defl": 1.0})
    assert evaluate_objectives([QC], other.objectives)[0, 1] != pytest.approx(rh)
    res = ga.optimise(pop_size=8, generations=2, seed=1, progress=False)
    for p in res.params:  # ties honoured, bounds kept
        assert p.sprung_mass == pytest.approx(10 * p.unsprung_mass)
        assert p.tyre_stiffness == pytest.approx(12 * p.spring_stiffness)
        assert 15.0 <= p.unsprung_mass <= 35.0


def test_semi_active_and_groundhook_rules_scale_the_passive_damping():
    full = presets.get("study000").params
    mean = sum(c.damping for c in full.corners.values()) / 4  # by hand over the 4 corners
    assert rules.mean_passive_damping(full) == pytest.approx(mean, rel=1e-15)
    assert rules.semi_active_damper_range(full) == pytest.approx((0.2 * mean, 3.0 * mean))
    assert rules.groundhook_coefficient(QC, 0.5) == pytest.approx(0.5 * QC.damping)
    with pytest.raises(ValueError, match="below"):
        rules.semi_active_damper_range(QC, 2.0, 1.0)
    with pytest.raises(ValueError, match="share"):
        rules.groundhook_coefficient(QC, -1.0)


def test_bad_rule_inputs_name_the_parameter():
    with pytest.raises(ValueError, match="kd = nan"):
        rules.pd_mode_gains(QC, 1e4, float("nan"))
    with pytest.raises(UnknownNameError, match="tyre_deflection"):
        study002_ga({"tyre_deflection": 1.0})  # the output is tyre_defl
