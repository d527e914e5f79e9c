"""Disk margins at the plant input (suspctl.implement.margins): the loop's sign (its
closed loop is the design's), the SISO margin by hand, the μ bound on matrices whose μ
is known, the all-loop margin against control.disk_margins (slycot), and the flag."""

import dataclasses

import control
import numpy as np
import pytest
from cars import QC
from implementation_checks import state_feedback_loop

from suspctl import presets
from suspctl.design import lqr_design, rules, skyhook_design
from suspctl.design.result import empty_controller
from suspctl.errors import UnknownNameError, UnstableSystemError
from suspctl.implement import estimated_design, sensor_set
from suspctl.implement.margins import (
    disk_from_alpha,
    disk_margins,
    input_loop,
    mu_upper,
)
from suspctl.model import car_model
from suspctl.plants import plant

FULL = presets.get("study000").params
W = np.logspace(-2, 4, 300)


def _dense_discrete(dt):
    """A dense grid of a discrete loop's frequencies [rad/s]: 6001 points from 0 to the
    Nyquist frequency and 300 geometric ones from 1e-3 to 10 rad/s."""
    return np.union1d(np.linspace(0.0, np.pi / dt, 6001), np.geomspace(1e-3, 10.0, 300))


def _lqr(params):
    model = car_model(params)
    return lqr_design(model.plant, rules.bryson_weights(model, 0.08, comfort=1.0),
                      force_weight=1 / 2500.0**2)


def test_the_input_loop_closes_to_the_designs_loop():
    d = _lqr(FULL)
    L = input_loop(d)
    cl = control.feedback(L, np.eye(L.ninputs))  # (I + L)^-1 L: negative feedback
    got = np.sort_complex(np.linalg.eigvals(np.asarray(cl.A)))
    want = np.sort_complex(d.poles())
    assert np.allclose(got, want, rtol=1e-7, atol=1e-7)


def test_siso_disk_margin_by_hand():
    d = _lqr(QC)
    A, B = np.asarray(d.plant.A), np.asarray(d.plant.B)[:, [d.plant.input_labels.index("force")]]
    p = d.plant
    Cs = np.asarray(p.C)[[p.output_labels.index(s) for s in d.controller.input_labels]]
    K = np.asarray(d.controller.D)
    L = np.array([(-K @ Cs @ np.linalg.solve(1j * w * np.eye(4) - A, B))[0, 0] for w in W])
    alpha_grid = 1 / np.max(np.abs(1 / (1 + L) - 0.5))
    # by hand on a grid 200 times finer: the margin between W's points
    fine = np.logspace(-2, 4, 60000)
    X = np.linalg.solve(1j * fine[:, None, None] * np.eye(4)[None] - A[None],
                        np.broadcast_to(B, (fine.size, 4, 1)))
    Lf = (-K @ Cs @ X)[:, 0, 0]
    alpha = 1 / np.max(np.abs(1 / (1 + Lf) - 0.5))
    m = disk_margins(d, omega=W)
    assert alpha < alpha_grid  # W's 300 points miss part of the peak ...
    assert m.all_loops["disk_margin"] == pytest.approx(alpha, rel=1e-6)  # ... the zoom does not
    assert m.loops["force"]["disk_margin"] == pytest.approx(alpha, rel=1e-6)
    gm, pm = disk_from_alpha(alpha)
    assert gm == pytest.approx(20 * np.log10((1 + alpha / 2) / (1 - alpha / 2)))
    assert pm == pytest.approx(np.degrees(2 * np.arctan(alpha / 2)))
    assert m.all_loops["gain_margin_db"] == pytest.approx(gm)


def test_mu_upper_on_matrices_whose_mu_is_known():
    rng = np.random.default_rng(3)
    a = rng.normal(size=4) + 1j * rng.normal(size=4)
    b = rng.normal(size=4) + 1j * rng.normal(size=4)
    M = np.outer(a, b.conj())  # rank one: mu = sum |a_i b_i|, reached by D-scaling
    assert mu_upper(M) == pytest.approx(np.sum(np.abs(a * b)), rel=1e-6)
    assert mu_upper(M) < np.linalg.norm(M, 2) * (1 - 1e-3)  # the scaling did something
    D = np.diag([3.0, -1j, 0.5, 2.0])
    assert mu_upper(D) == pytest.approx(3.0)
    # a unitary matrix times c, badly scaled: μ = c (D0 undoes the scaling; every
    # singular value of c Q is c, a kink of σ̄), while the unscaled norm is far above c
    Q = np.linalg.qr(rng.normal(size=(4, 4)) + 1j * rng.normal(size=(4, 4)))[0]
    D0 = np.diag([1.0, 30.0, 0.2, 7.0])
    M = D0 @ (2.5 * Q) @ np.linalg.inv(D0)
    assert np.linalg.norm(M, 2) > 50.0
    assert mu_upper(M) == pytest.approx(2.5, rel=1e-9)


def test_the_scaling_gradient_is_the_derivative_of_the_scaled_norm():
    """∂σ̄(D M D⁻¹)/∂x_i = σ̄ (|u_i|² - |v_i|²), against central differences."""
    from suspctl.implement.margins import _scaled_norm, _scaled_norm_and_gradient

    rng = np.random.default_rng(7)
    for _ in range(5):
        M = rng.normal(size=(4, 4)) + 1j * rng.normal(size=(4, 4))
        x = rng.normal(size=3)
        f, g = _scaled_norm_and_gradient(M, x)
        assert f == pytest.approx(_scaled_norm(M, x), rel=1e-13)
        h = 1e-6
        fd = [(_scaled_norm(M, x + h * e) - _scaled_norm(M, x - h * e)) / (2 * h)
              for e in np.eye(3)]
        assert np.allclose(g, fd, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("which", ["lqr", "estimated", "velocity_skyhook"])
def test_all_loops_equal_control_disk_margins_with_slycot(which):
    pytest.importorskip("slycot", reason="control.disk_margins needs slycot for MIMO loops")
    if which == "velocity_skyhook":
        d = skyhook_design(plant(FULL, road="velocity"), 2000.0)
    else:
        d = _lqr(dataclasses.replace(FULL, sprung_mass=1.2 * FULL.sprung_mass))
        if which == "estimated":
            d = estimated_design(d, sensor_set(d.plant, "body_acc+travel"))
    for skew in (0.0, 1.0):
        m = disk_margins(d, skew=skew, omega=W)
        # slycot on W and on a dense band around the peak suspctl zoomed on
        w_peak = 2 * np.pi * m.all_loops["frequency_hz"]
        band = np.geomspace(0.97 * w_peak, 1.03 * w_peak, 300) if w_peak > 0 else [0.0]
        dense = np.union1d(W, band)
        dm, dgm, dpm = control.disk_margins(input_loop(d), dense, skew=skew)
        assert m.all_loops["disk_margin"] <= control.disk_margins(
            input_loop(d), W, skew=skew)[0] * (1 + 1e-6)  # the zoom only finds less margin
        assert m.all_loops["phase_margin_deg"] == pytest.approx(dpm, rel=1e-3)
        # the estimated loop's μ is largest at ω = 0, below the grid (its lowest point
        # left 1e-3 too much margin): the static loop is evaluated too
        assert m.all_loops["disk_margin"] == pytest.approx(dm, rel=1e-4)
        assert m.all_loops["gain_margin_db"] == pytest.approx(dgm, rel=1e-3)
        # all loops at once never leave more margin than one loop at a time
        assert m.all_loops["disk_margin"] <= min(
            v["disk_margin"] for v in m.loops.values()) * (1 + 1e-9)


def test_threshold_flags_a_small_margin():
    d = _lqr(QC)
    m = disk_margins(d, omega=W)
    assert m.below_threshold == (m.all_loops["gain_margin_db"] < 6.0)
    assert not disk_margins(d, omega=W, threshold_db=0.1).below_threshold
    assert disk_margins(d, omega=W, threshold_db=50.0).below_threshold


def test_a_passive_design_has_no_loop():
    class Passive:
        name = "passive"
        controller = empty_controller()

    with pytest.raises(UnknownNameError, match="no actuators"):
        disk_margins(Passive())


# ---------------------------------------------------------------- discrete controllers
def _preview_designs():
    """Discrete preview LQRs (displacement-form cars, as preview designs need): the 002
    quarter car and a full car that is no preset (heavier, longer, stiffer at the
    rear), each with 0.3 s of look-ahead."""
    from suspctl.design.preview import preview_lqr_design

    qw = {"heave_acc": 1.0, "travel": 1e3, "tyre_defl": 1e4}
    corners = ("fl", "fr", "rl", "rr")
    fw = {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
          **{f"travel_{c}": 1e3 for c in corners}, **{f"tyre_defl_{c}": 1e4 for c in corners}}
    own = car_model(presets.get("study001").params).replace(
        sprung_mass=1350.0, front_distance=1.25, rear_distance=1.45, rl__damping=1400.0,
        rr__spring_stiffness=41_000.0)
    return {"quarter": preview_lqr_design(car_model(presets.get("study002").params), qw,
                                          1e-6, 0.01, preview_time=0.3),
            "full_own": preview_lqr_design(own, fw, 1e-6, 0.02, preview_time=0.3)}


@pytest.mark.parametrize("which", ["quarter", "full_own"])
@pytest.mark.parametrize("delay", [0, 1, 2])
def test_a_discrete_loop_equals_control_disk_margins_of_its_state_feedback(which, delay):
    pytest.importorskip("slycot", reason="control.disk_margins needs slycot for MIMO loops")
    d = _preview_designs()[which]
    m = disk_margins(d, delay=delay)
    assert m.dt == d.dt and m.delay == delay
    nyquist = np.pi / d.dt
    assert m.omega.max() == pytest.approx(nyquist) and 2 * np.pi * m.all_loops[
        "frequency_hz"] <= nyquist * (1 + 1e-12)
    dense = _dense_discrete(d.dt)
    dm, dgm, dpm = control.disk_margins(state_feedback_loop(d, delay), dense)
    assert m.all_loops["disk_margin"] == pytest.approx(dm, rel=2e-4)
    assert m.all_loops["gain_margin_db"] == pytest.approx(dgm, rel=2e-3)
    assert m.all_loops["phase_margin_deg"] == pytest.approx(dpm, rel=2e-3)
    assert m.all_loops["disk_margin"] <= min(
        v["disk_margin"] for v in m.loops.values()) * (1 + 1e-9)


def test_a_delay_is_a_phase_lag_at_the_nyquist_frequency():
    """A static gain k on a car that is its own input (y = F), by hand.  The sensor
    reads the force held until the sample (u(k-1)), so with d samples of computation
    delay L(z) = k z^-(1+d), which reaches -k on the unit circle: |S - 1/2| peaks at
    (1 + k) / (2 (1 - k)), so α = 2 (1 - k) / (1 + k) for every d; for k > 1 the loop
    is unstable (z^(1+d) = -k) and has no margin."""
    class Feedthrough:
        name = "static"
        channels = ()
        plant = control.ss(-1.0, 0.0, 0.0, 1.0, inputs="force", outputs="y", states="x",
                           name="feedthrough")

        def __init__(self, k, dt):
            self.controller = control.ss(np.zeros((0, 0)), np.zeros((0, 1)),
                                         np.zeros((1, 0)), [[-k]], dt, inputs="y",
                                         outputs="force", name="k")

    k = 0.4
    for delay in (0, 1, 2):
        m = disk_margins(Feedthrough(k, 1.0), delay=delay)
        assert m.all_loops["disk_margin"] == pytest.approx(2 * (1 - k) / (1 + k), rel=1e-9)
        if delay < 2:  # where z^-(1+d) = -1 first: ω dt = π / (1 + d) (one such ω up to π)
            assert m.all_loops["frequency_hz"] == pytest.approx(1 / (2 * (1 + delay)), rel=1e-4)
    for delay in (0, 1):
        with pytest.raises(UnstableSystemError, match="computation delay"):
            disk_margins(Feedthrough(1.5, 1.0), delay=delay)


def test_an_accelerometer_in_a_discrete_loop_reads_the_force_held_until_the_sample():
    """A discrete static gain on the body accelerometer: the sensor reads ``C x(k) + D
    u(k-1)`` (suspctl.implement.sampled's convention), so the loop is ``-k (C (zI -
    A_d)⁻¹ B_d + D z⁻¹)``, built here; at a gain where sampled_design's loop is unstable
    the margin is refused."""
    from scipy.linalg import expm

    from suspctl.implement import sampled_design

    p = car_model(presets.get("study002").params).plant
    dt = 0.01

    def gain(k, dt):
        class Acc:
            name, channels, plant = "acc", (), p
            controller = control.ss(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)),
                                    [[k]], dt, inputs="heave_acc", outputs="force", name="k")
        return Acc()

    ins, outs = list(p.input_labels), list(p.output_labels)
    A = np.asarray(p.A, dtype=float)
    B = np.asarray(p.B, dtype=float)[:, [ins.index("force")]]
    C = np.asarray(p.C, dtype=float)[[outs.index("heave_acc")]]
    D = np.asarray(p.D, dtype=float)[[outs.index("heave_acc")], [ins.index("force")]]
    n = A.shape[0]
    E = expm(np.block([[A, B], [np.zeros((1, n + 1))]]) * dt)
    held = control.ss(np.block([[E[:n, :n], np.zeros((n, 1))], [np.zeros((1, n + 1))]]),
                      np.vstack([E[:n, n:], [[1.0]]]), np.hstack([C, D.reshape(1, 1)]), 0, dt)
    k = 100.0
    dm = control.disk_margins(-k * held, np.linspace(0.0, np.pi / dt, 4001))[0]
    assert disk_margins(gain(k, dt)).all_loops["disk_margin"] == pytest.approx(dm, rel=1e-4)
    continuous = gain(1000.0, 0)
    assert not sampled_design(continuous, dt, check_stable=False).is_stable()
    with pytest.raises(UnstableSystemError):
        disk_margins(gain(1000.0, dt))


def test_bad_delays_and_frequencies_are_refused():
    from suspctl.errors import SampleTimeError
    from suspctl.implement.sampled import with_output_delay

    d = _preview_designs()["quarter"]
    for bad in (-1, 0.5, True):
        with pytest.raises(SampleTimeError, match="whole number"):
            with_output_delay(d.controller, bad)
    with pytest.raises(SampleTimeError, match="continuous"):
        with_output_delay(control.ss([], [], [], [[1.0]]), 1)
    with pytest.raises(ValueError, match="whole number"):
        disk_margins(d, delay=-1)
    with pytest.raises(ValueError, match="whole number"):
        disk_margins(d, delay=1.5)
    with pytest.raises(ValueError, match="Nyquist"):
        disk_margins(d, omega=[1.0, 2 * np.pi / d.dt])
    with pytest.raises(ValueError, match="belongs to a discrete controller"):
        disk_margins(_lqr(QC), delay=1)
    with pytest.raises(ValueError, match="finite frequencies >= 0"):
        disk_margins(d, omega=[-1.0, 1.0])
    with pytest.raises(ValueError, match="give the continuous car"):
        disk_margins(d, plant=control.c2d(d.plant, d.dt))
    unspecified = dataclasses.replace(d, controller=control.ss(
        d.controller.A, d.controller.B, d.controller.C, d.controller.D, True,
        inputs=d.controller.input_labels, outputs=d.controller.output_labels))
    with pytest.raises(ValueError, match="unspecified sample time"):
        disk_margins(unspecified)
    # a grid from 0, where the full car's peak is (the zoom cannot be geometric there)
    full = _preview_designs()["full_own"]
    grid = np.linspace(0.0, np.pi / full.dt, 400)
    assert disk_margins(full, omega=grid).all_loops["disk_margin"] == pytest.approx(
        disk_margins(full).all_loops["disk_margin"], rel=1e-6)


def test_a_delay_leaves_the_static_loop_alone():
    """z^-d = 1 at z = 1: a full car whose margin is set at 0 Hz has the same margin with
    any delay, to round-off (a delayed realisation is ill-conditioned at z = 1, so this
    needs an accurate evaluation of the loop there)."""
    d = _preview_designs()["full_own"]
    m0, m1 = disk_margins(d), disk_margins(d, delay=1)
    assert m0.all_loops["frequency_hz"] == m1.all_loops["frequency_hz"] == 0.0
    assert m1.all_loops["disk_margin"] == pytest.approx(m0.all_loops["disk_margin"], rel=1e-12)


def test_a_velocity_form_car_has_the_discrete_margins_of_its_displacement_form():
    """The loop from the forces to the states a preview LQR reads does not depend on how
    the road enters: the own full car in velocity form (with its road-warp integrator,
    which the forces cannot move) gives the displacement form's margins, with and
    without delay."""
    d = _preview_designs()["full_own"]
    velocity = car_model(presets.get("study001").params, road="velocity").replace(
        sprung_mass=1350.0, front_distance=1.25, rear_distance=1.45, rl__damping=1400.0,
        rr__spring_stiffness=41_000.0).plant
    for delay in (0, 1):
        a = disk_margins(d, delay=delay).all_loops
        b = disk_margins(d, delay=delay, plant=velocity).all_loops
        assert b["disk_margin"] == pytest.approx(a["disk_margin"], rel=1e-9)
        assert b["frequency_hz"] == pytest.approx(a["frequency_hz"], abs=1e-9)


def _suv_lqr():
    from cars import suv

    return _lqr(suv(seat=False))


@pytest.mark.parametrize("which", ["quarter", "suv"])
@pytest.mark.parametrize("delay", [0, 1])
def test_a_sampled_design_has_the_margins_of_its_sampled_state_feedback(which, delay):
    """A SampledDesign of an LQR is the loop ``K (zI - A_d)⁻¹ B_d z^-delay`` (its delay
    in its controller): control.disk_margins of that loop built here, on the quarter
    car and a user's SUV; the same margins as the undelayed SampledDesign given the
    delay; and, sampled fast, the continuous design's margins."""
    pytest.importorskip("slycot", reason="control.disk_margins needs slycot for MIMO loops")
    from suspctl.implement import sampled_design

    lqr = _lqr(QC) if which == "quarter" else _suv_lqr()
    dt = 2e-3
    sd = sampled_design(lqr, dt, delay)
    m = disk_margins(sd)
    assert m.dt == dt
    shim = dataclasses.make_dataclass("Shim", ["plant", "dt", "actuators", "gains"])(
        lqr.plant, dt, lqr.actuators, {"Kx": lqr.gains["K"]})
    dense = _dense_discrete(dt)
    dm, _dgm, _dpm = control.disk_margins(state_feedback_loop(shim, delay), dense)
    assert m.all_loops["disk_margin"] == pytest.approx(dm, rel=2e-4)
    given = disk_margins(sampled_design(lqr, dt, 0), delay=delay)
    assert given.all_loops["disk_margin"] == pytest.approx(m.all_loops["disk_margin"],
                                                           rel=1e-12)
    assert m.delay == given.delay == delay  # the loop's delay, the design's own counted
    # its own delay and one more given: the loop with both
    more = disk_margins(sd, delay=1)
    assert more.delay == delay + 1
    both = disk_margins(sampled_design(lqr, dt, 0), delay=delay + 1)
    assert more.all_loops["disk_margin"] == pytest.approx(both.all_loops["disk_margin"],
                                                          rel=1e-12)
    fast = disk_margins(sampled_design(lqr, 1e-5, 0)).all_loops["disk_margin"]
    assert fast == pytest.approx(disk_margins(lqr).all_loops["disk_margin"], rel=2e-3)


@pytest.mark.parametrize("cutoff", [500.0, 100.0])
def test_a_sampled_designs_anti_aliasing_filters_are_in_its_loop(cutoff):
    """With analog first-order filters on its sensors, the quarter car's sampled LQR has
    the margins of ``K c2d(F P_u)``, the filters ``wc / (s + wc)`` and the car cascaded
    and sampled (zoh) here by python-control; they differ from the unfiltered loop's,
    and a cut-off far above the loop's band leaves those."""
    pytest.importorskip("slycot", reason="control.disk_margins needs slycot for MIMO loops")
    from suspctl.implement import sampled_design

    lqr, dt = _lqr(QC), 1e-3
    m = disk_margins(sampled_design(lqr, dt, 0, anti_alias_hz=cutoff)).all_loops
    p = lqr.plant
    outs = [list(p.output_labels).index(s) for s in lqr.controller.input_labels]
    fi = [list(p.input_labels).index(a) for a in lqr.actuators]
    car = control.ss(p.A, np.asarray(p.B)[:, fi], np.asarray(p.C)[outs],
                     np.asarray(p.D)[np.ix_(outs, fi)])
    wc, k = 2 * np.pi * cutoff, len(outs)
    filt = control.ss(-wc * np.eye(k), wc * np.eye(k), np.eye(k), np.zeros((k, k)))
    gain = -np.asarray(lqr.controller.D)  # u = D y: the loop L = -D P
    loop = control.ss(np.zeros((0, 0)), np.zeros((0, k)), np.zeros((1, 0)), gain, dt) \
        * control.c2d(filt * car, dt, "zoh")
    dense = _dense_discrete(dt)
    dense = np.union1d(dense, 2 * np.pi * np.linspace(5.0, 30.0, 10001))  # the wheel hop
    dm = control.disk_margins(loop, dense)[0]
    assert m["disk_margin"] == pytest.approx(dm, rel=2e-4)
    plain = disk_margins(sampled_design(lqr, dt, 0)).all_loops["disk_margin"]
    assert abs(m["disk_margin"] / plain - 1) > 1e-2
    far = disk_margins(sampled_design(lqr, dt, 0, anti_alias_hz=5e4)).all_loops
    assert far["disk_margin"] == pytest.approx(plain, rel=1e-3)
