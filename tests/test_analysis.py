import control
import numpy as np
import pytest

from suspctl import presets
from suspctl.analysis import (
    first_peak,
    frequency_response,
    loop_margins,
    peak,
    peak_gain,
    rms,
    settling_time,
    step_metrics,
    transient_metrics,
    transmissibility,
    tyre_load_ratio,
    vdv,
    weighted_rms,
    weighting_gain,
    working_space,
)
from suspctl.covariance import iso8608_velocity_intensity, white_noise_rms
from suspctl.plants import quarter_car
from suspctl.sim import time_vector

QC = presets.get("study002").params


# ------------------------------------------------------------------ metrics
def test_overshoot_of_a_second_order_step_matches_the_formula():
    zeta, wn = 0.3, 5.0
    sys = control.tf([wn**2], [1, 2 * zeta * wn, wn**2])
    t = np.linspace(0, 10, 20001)
    y = control.step_response(sys, t).outputs
    m = step_metrics(t, y, final_value=1.0)
    assert m.overshoot_pct == pytest.approx(100 * np.exp(-np.pi * zeta / np.sqrt(1 - zeta**2)), rel=1e-3)
    assert m.peak_time == pytest.approx(np.pi / (wn * np.sqrt(1 - zeta**2)), rel=1e-3)
    # 2 % settling: inside the envelope bound, at most half a damped period before it
    bound = -np.log(0.02 * np.sqrt(1 - zeta**2)) / (zeta * wn)
    half_period = np.pi / (wn * np.sqrt(1 - zeta**2))
    assert bound - half_period <= m.settling_time <= bound


def test_step_metrics_refuse_channels_that_return_to_zero():
    t = np.linspace(0, 5, 501)
    y = np.exp(-t) * np.sin(5 * t)
    with pytest.raises(ValueError, match="transient_metrics"):
        step_metrics(t, y)


def test_transient_metrics_of_a_damped_sine():
    t = np.linspace(0, 10, 100001)
    sigma, w = 0.5, 2 * np.pi
    y = np.exp(-sigma * t) * np.sin(w * t)
    m = transient_metrics(t, y, band=0.01, window=(0, 10))
    tp = np.arctan(w / sigma) / w  # first maximum of e^{-σt} sin(ωt)
    assert m.first_peak_time == pytest.approx(tp, abs=1e-3)
    assert m.first_peak == pytest.approx(np.exp(-sigma * tp) * np.sin(w * tp), rel=1e-6)
    assert m.peak == pytest.approx(m.first_peak)
    exact_ms = (1 / 10) * np.trapezoid(y**2, t)
    assert m.rms == pytest.approx(np.sqrt(exact_ms))
    # envelope e^{-σt} falls to 0.01 at ln(100)/σ; the last excursion is just before
    assert m.settling_time <= np.log(100) / sigma + 1e-3
    assert m.settling_time > np.log(100) / sigma - 1.0


def test_rms_peak_settling_on_known_signals():
    t = np.linspace(0, 2, 20001)
    y = 3.0 * np.sin(2 * np.pi * 5 * t)
    assert rms(t, y) == pytest.approx(3 / np.sqrt(2), rel=1e-4)
    assert rms(t, np.vstack([y, 2 * y]))[1] == pytest.approx(2 * 3 / np.sqrt(2), rel=1e-4)
    assert peak(t, y)[0] == pytest.approx(3.0, rel=1e-6)
    assert rms(t, y, window=(0.0, 0.1)) == pytest.approx(3 / np.sqrt(2), rel=1e-4)
    assert settling_time(t, y, band=3.1) == 0.0
    assert settling_time(t, y, band=1.0) > 1.95  # still leaving the band at the end
    assert settling_time(t, np.ones_like(t), band=0.5) == np.inf
    with pytest.raises(ValueError, match="band"):
        settling_time(t, y, band=-1)
    with pytest.raises(ValueError, match="window"):
        rms(t, y, window=(1.0, 0.5))
    assert first_peak(t, np.minimum(t, 1.0))[0] == pytest.approx(1.0)


def test_tyre_load_ratio_and_working_space():
    assert tyre_load_ratio(np.array([500.0, -2000.0]), 2000.0).tolist() == [0.25, -1.0]
    with pytest.raises(ValueError, match="static_load"):
        tyre_load_ratio(1.0, 0.0)
    ws = working_space(np.array([0.0, 0.03, -0.05, 0.01]))
    assert ws["range"] == pytest.approx(0.08) and ws["peak"] == pytest.approx(0.05)


# ----------------------------------------------------------------- comfort
# ISO 2631-1:1997 table 3 (weighting factors x 1000)
WK = {0.5: 418, 1.0: 482, 2.0: 531, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988,
      16.0: 768, 31.5: 405, 63.0: 186}
WD = {0.5: 853, 1.0: 1011, 2.0: 890, 4.0: 512, 8.0: 253, 16.0: 125, 31.5: 63.2}


@pytest.mark.parametrize("kind, table", [("Wk", WK), ("Wd", WD)])
def test_iso2631_weightings_match_the_standard_table(kind, table):
    f = np.array(list(table))
    expected = np.array(list(table.values())) / 1000
    np.testing.assert_allclose(weighting_gain(f, kind), expected, rtol=0.01)


def test_weighted_rms_of_a_sine_is_gain_times_rms():
    t = time_vector(20.0, 1e-3)
    a = 2.0 * np.sin(2 * np.pi * 5.0 * t)
    got = weighted_rms(t, a, "Wk", window=(5.0, 20.0))  # after the filter transient
    assert got == pytest.approx(weighting_gain(5.0, "Wk")[0] * 2.0 / np.sqrt(2), rel=0.005)
    assert vdv(t, a, kind=None) == pytest.approx((np.trapezoid(a**4, t)) ** 0.25)
    with pytest.raises(ValueError, match="Wz"):
        weighted_rms(t, a, "Wz")


# --------------------------------------------------------------- frequency
def test_transmissibility_is_one_at_low_frequency_and_has_the_invariant_point():
    sys = quarter_car(QC)
    fr = transmissibility(sys, output="heave", f=[1e-3])
    assert abs(fr.response[0]) == pytest.approx(1.0, rel=1e-4)
    f_hop = np.sqrt(QC.tyre_stiffness / QC.unsprung_mass) / (2 * np.pi)
    # the invariant point: heave_acc per road is the same for any damper at the hop frequency
    g = [abs(frequency_response(quarter_car(QC.__class__(**{**QC.__dict__, "damping": c})),
                                "road", "heave_acc", [f_hop]).response[0]) for c in (300.0, 3000.0)]
    assert g[0] == pytest.approx(g[1], rel=1e-9)
    with pytest.raises(KeyError, match="unknown output 'heav'"):
        frequency_response(sys, "road", "heav")


def test_peak_gain_refines_between_grid_points():
    sys = control.ss(control.tf([1], [1, 0.02, 1]))
    sys = control.ss(sys.A, sys.B, sys.C, sys.D, inputs=["u"], outputs=["y"])
    g, f = peak_gain(sys, "u", "y", f=np.logspace(-2, 1, 30))
    assert g == pytest.approx(1 / (0.02 * np.sqrt(1 - 0.0001)), rel=1e-4)
    assert f == pytest.approx(np.sqrt(1 - 2 * 0.01**2) / (2 * np.pi), rel=1e-4)


def test_loop_margins_of_a_known_loop():
    # L = k / (s (s + 1) (s + 2)), by hand. Phase -90 - atan(w) - atan(w/2) = -180 where
    # w * w/2 = 1: w_pc = sqrt(2) rad/s, |L| = k / (sqrt2 sqrt3 sqrt6) = k / 6 there, so the
    # gain margin is 6 / k. Gain crossover: w^2 (w^2 + 1)(w^2 + 4) = k^2, a cubic in w^2.
    k = 2.0
    m = loop_margins(control.tf([k], [1, 3, 2, 0]))
    assert m["gain_margin"] == pytest.approx(6 / k, rel=1e-6)
    assert m["gain_margin_db"] == pytest.approx(20 * np.log10(3.0), rel=1e-6)  # 9.542 dB
    assert m["phase_crossover_hz"] == pytest.approx(np.sqrt(2) / (2 * np.pi), rel=1e-6)
    x = max(r.real for r in np.roots([1, 5, 4, -k**2]) if abs(r.imag) < 1e-12 and r.real > 0)
    w_gc = np.sqrt(x)
    assert m["gain_crossover_hz"] == pytest.approx(w_gc / (2 * np.pi), rel=1e-6)
    pm = 180 - 90 - np.degrees(np.arctan(w_gc) + np.arctan(w_gc / 2))
    assert m["phase_margin_deg"] == pytest.approx(pm, rel=1e-6)  # about 32.6 deg
    # Stability margin: the closest approach of L(jw) to -1, on a dense grid by hand.
    w = np.linspace(0.05, 10, 200001)
    s = 1j * w
    assert m["stability_margin"] == pytest.approx(np.abs(1 + k / (s * (s + 1) * (s + 2))).min(),
                                                  rel=1e-6)
    # A first-order loop never reaches -180 deg: infinite gain margin, in dB too.
    first = loop_margins(control.tf([5.0], [1, 1]))
    assert first["gain_margin"] == np.inf and first["gain_margin_db"] == np.inf
    assert first["phase_margin_deg"] == pytest.approx(180 - np.degrees(np.arctan(np.sqrt(24))),
                                                      rel=1e-6)


# -------------------------------------------------------------------- RMS
def test_lyapunov_rms_matches_a_long_simulation_within_2_percent():
    # The same computation benchmarks/check_random_road.py prints the figures of.
    import importlib.util

    from conftest import ROOT

    spec = importlib.util.spec_from_file_location(
        "check_random_road", ROOT / "benchmarks" / "check_random_road.py")
    check = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(check)
    for out, (closed, simulated) in check.lyapunov_against_simulation().items():
        assert simulated == pytest.approx(closed, rel=0.02), out


def test_white_noise_rms_against_the_analytic_first_order_result():
    a, q = 3.0, 0.7
    sys = control.ss([[-a]], [[1.0]], [[1.0]], [[0.0]], inputs=["w"], outputs=["y"])
    assert white_noise_rms(sys, {"w": q})["y"] == pytest.approx(np.sqrt(q / (2 * a)))
    batch = white_noise_rms([sys, control.ss([[-2 * a]], [[1.0]], [[1.0]], [[0.0]],
                                             inputs=["w"], outputs=["y"])], {"w": q})
    np.testing.assert_allclose(batch["y"], np.sqrt(q / (2 * a * np.array([1, 2]))))


def test_lyapunov_rejects_unstable_and_feedthrough():
    from suspctl.errors import UnstableSystemError

    sys = control.ss([[1.0]], [[1.0]], [[1.0]], [[0.0]], inputs=["w"], outputs=["y"])
    with pytest.raises(UnstableSystemError):
        white_noise_rms(sys, {"w": 1.0})
    vel = quarter_car(presets.get("sun2011_quarter_car").params, road="velocity")  # ct > 0
    with pytest.raises(ValueError, match="feed white noise"):
        white_noise_rms(vel, {"road_vel": 1.0}, outputs=["tyre_force"])
    assert "tyre_force" not in white_noise_rms(vel, {"road_vel": 1.0})
    assert iso8608_velocity_intensity("A", 10.0) * 4 == pytest.approx(iso8608_velocity_intensity("B", 10.0))
