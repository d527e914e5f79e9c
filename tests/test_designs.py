
import itertools

import numpy as np
import pytest
from cars import P001, P003, P004, QC

from suspctl import roads
from suspctl.analysis import first_peak
from suspctl.closedloop import close_loop, closed_loop_batch
from suspctl.covariance import iso8608_rms
from suspctl.design import (
    GAINS_003,
    clipped_skyhook,
    idt_for,
    idt_full,
    idt_pitch,
    idt_roll,
    lqr_design,
    pid_controller,
    pid_sweep,
    sas_design,
    skyhook_design,
    tune_pd,
)
from suspctl.errors import SpecNotMetError
from suspctl.model import car_model
from suspctl.plants import mechanics, plant
from suspctl.sim import simulate, time_vector
from suspctl.specs import (
    ForceLimit,
    GainMargin,
    Overshoot,
    PeakTravel,
    PhaseMargin,
    Scenario,
    SettlingTime,
    Stable,
    TyreLoadRatio,
    assert_specs,
    evaluate_specs,
)


# ------------------------------------------------------------------------- IDT
@pytest.mark.parametrize("idt", [idt_pitch(1.4, 1.7), idt_roll(1.45), idt_roll(1.45, 2.6),
                                 idt_full(P001), idt_for(car_model(P004))])
def test_idt_and_its_inverse_compose_to_identity(idt):
    np.testing.assert_allclose(idt.G @ idt.T, np.eye(len(idt.modes)), atol=1e-12)
    np.testing.assert_allclose(idt.T @ idt.G, np.eye(len(idt.corners)), atol=1e-12)
    modal = np.arange(1.0, len(idt.modes) + 1) * 100.0
    np.testing.assert_allclose(idt.modal_forces(idt.corner_forces(modal)), modal)


def test_idt_pitch_is_eq_3_27_of_study_003():
    a, b = 1.4, 1.7
    expected = np.array([[b, -1.0], [a, 1.0]]) / (a + b)
    np.testing.assert_allclose(idt_pitch(a, b).T, expected)


@pytest.mark.parametrize("params", [P003, P004, P001])
def test_idt_modal_forces_are_those_the_plant_feels(params):
    """Corner forces T f excite exactly the demanded modal forces in the model."""
    m = mechanics(params)
    idt = idt_for(car_model(params))
    for k, mode in enumerate(idt.modes):
        f = np.zeros(len(idt.modes))
        f[k] = 1000.0
        gen = m.force_input @ idt.corner_forces(f)  # generalised forces on the DOFs
        if mode == "warp":
            body = [m.dofs.index(d) for d in ("heave", "pitch", "roll")]
            np.testing.assert_allclose(gen[body], 0.0, atol=1e-9)
            continue
        if mode == "pitch" and getattr(params, "pitch_arm", None):
            # pitch about the front pivot of a roll-plane car is heave force times L
            assert gen[m.dofs.index("heave")] * params.pitch_arm == pytest.approx(1000.0)
            continue
        expected = np.zeros(len(m.dofs))
        expected[m.dofs.index(mode)] = 1000.0
        body = [i for i, d in enumerate(m.dofs) if d in ("heave", "pitch", "roll")]
        np.testing.assert_allclose(gen[body], expected[body], atol=1e-9)


# ----------------------------------------------------------------- closed loops
def test_batched_closed_loop_equals_interconnect():
    p = plant(P003)
    ctrl = pid_controller(2e4, 50.0, 3e3, 0.01, measurement="pitch",
                          actuators=["force_front", "force_rear"],
                          output_map=idt_pitch(1.4, 1.7).T[:, 1])
    cl = close_loop(p, ctrl)
    b = closed_loop_batch(p, np.asarray(ctrl.A)[None], np.asarray(ctrl.B)[None],
                          np.asarray(ctrl.C)[None], np.asarray(ctrl.D)[None],
                          list(ctrl.input_labels), list(ctrl.output_labels))
    w = 2 * np.pi * np.array([0.3, 1.5, 9.0])
    for s in 1j * w:
        np.testing.assert_allclose(b.system(0)(s), cl(s), rtol=1e-9, atol=1e-12)
    assert cl.input_labels == ["road_front", "road_rear"]
    assert cl.output_labels[-2:] == ["force_front", "force_rear"]


def _same_eigenvalues(a, b, rtol=1e-7):
    """The two spectra agree, matched one to one (close pairs included)."""
    from scipy.optimize import linear_sum_assignment

    a, b = np.linalg.eigvals(a), np.linalg.eigvals(b)
    assert a.shape == b.shape
    rows, cols = linear_sum_assignment(np.abs(a[:, None] - b[None, :]))
    np.testing.assert_allclose(a[rows], b[cols], rtol=rtol, atol=rtol * np.abs(a).max())


@pytest.mark.parametrize("params", [QC, P003, P004, P001], ids=["quarter", "pitch", "roll", "full"])
def test_skyhook_is_a_dashpot_to_the_sky_at_every_corner(params):
    # Ideal skyhook F_c = -c_sky v_c, v_c the body velocity above corner c, the force
    # pushing the body up and the wheel down. In second-order form that is the passive
    # car plus the damping matrix c_sky * F * J, F the corner-force input matrix and
    # J = (F's body rows)^T the body-point velocities: the loop's poles must be those of
    # the passive car with that extra damping (signs, sensors and the corner geometry
    # all enter; a wrong one moves the poles).
    c_sky = 3000.0
    m = mechanics(params)
    F = np.asarray(m.force_input, dtype=float)
    J = np.where(np.isin(m.dofs, ("heave", "pitch", "roll"))[:, None], F, 0.0).T
    M, C, K = (np.asarray(x, dtype=float) for x in (m.mass, m.damping, m.stiffness))
    n = len(m.dofs)

    def first_order(damping):
        return np.block([[np.zeros((n, n)), np.eye(n)],
                         [-np.linalg.solve(M, K), -np.linalg.solve(M, damping)]])

    sky = skyhook_design(plant(params), c_sky)
    _same_eigenvalues(np.asarray(sky.closed_loop.A), first_order(C + c_sky * F @ J))
    # and it damps the body: the slowest-decaying body mode decays faster than passive
    assert (np.linalg.eigvals(np.asarray(sky.closed_loop.A)).real.max()
            < np.linalg.eigvals(first_order(C)).real.max())


@pytest.mark.parametrize("params", [QC, P003, P004, P001], ids=["quarter", "pitch", "roll", "full"])
def test_lqr_poles_are_those_of_the_riccati_solution(params):
    # J = int sum_i w_i y_i^2 + r |u|^2 dt with y = C x + D u: Q = C' W C, N = C' W D,
    # R = r I + D' W D, written out here and solved with SciPy's CARE (not control.lqr),
    # K = R^-1 (B' P + N'). With no road input the deflection-coordinate law acts on the
    # same state, so the loop's poles must be eig(A - B K).
    from scipy.linalg import solve_continuous_are

    p = plant(params)
    weights = {"heave_acc": 1.0}
    weights.update({o: 1e4 for o in p.output_labels if o.startswith("travel") and "vel" not in o})
    r = 1e-7
    lqr = lqr_design(p, weights, force_weight=r)
    forces = [i for i, name in enumerate(p.input_labels) if name.startswith("force")]
    A, B = np.asarray(p.A), np.asarray(p.B)[:, forces]
    rows = [list(p.output_labels).index(o) for o in weights]
    Cw, Dw = np.asarray(p.C)[rows], np.asarray(p.D)[rows][:, forces]
    W = np.diag(list(weights.values()))
    Q, N, R = Cw.T @ W @ Cw, Cw.T @ W @ Dw, r * np.eye(len(forces)) + Dw.T @ W @ Dw
    P = solve_continuous_are(A, B, Q, R, s=N)
    K = np.linalg.solve(R, B.T @ P + N.T)
    _same_eigenvalues(np.asarray(lqr.closed_loop.A), A - B @ K, rtol=1e-6)
    assert "measurability" in lqr.info


@pytest.mark.parametrize("params", [P003, P004, P001], ids=["pitch", "roll", "full"])
def test_sas_stabilises_every_multi_corner_model(params):
    modes = idt_for(car_model(params)).modes
    from suspctl.design import SasGains
    gains = SasGains(attitude={m: (1e3, 5e3) for m in modes if m != "warp"},
                     ride={c: (1e3, 500.0) for c in idt_for(car_model(params)).corners})
    for variant in ("attitude", "ride", "both"):
        d = sas_design(car_model(params), gains, variant)
        assert np.linalg.eigvals(d.closed_loop.A).real.max() < 0


@pytest.mark.parametrize("test", ["step40", "step100", "sine40", "sine100"])
def test_sas_gain_tables_of_study_003_damp_the_heave_they_were_tuned_for(test):
    # Each of study 003's tables (4.1/4.3/4.5/4.7) was tuned on its own road: a 5 cm step,
    # or a 5 cm, 1 Hz sine -- the heave mode's own frequency (0.998 Hz), where the passive
    # body amplifies the road about fourfold. Their heave loop (attitude, and both) must
    # cut the peak heave on that road: by over 30 % on the step, by over 90 % on the
    # resonant sine. A misread table (a gain on the wrong mode, P and D swapped) does not.
    p = plant(P003)
    road = (roads.Step(0.05, at=1.0, domain="time") if test.startswith("step")
            else roads.Sine(0.05, 1.0, domain="time", ramp_in=2.0))
    speed = roads.kmh(float("".join(filter(str.isdigit, test))))  # "sine40" -> 40 km/h
    t = time_vector(6.0, 1e-3)
    passive = np.abs(simulate(p, road, t, speed=speed, wheelbase=P003.wheelbase)["heave"]).max()
    if test.startswith("sine"):
        assert passive > 3 * 0.05  # at resonance
    for variant in ("attitude", "both"):
        d = sas_design(car_model(P003), GAINS_003[test][variant], variant)
        heave = np.abs(d.simulate(road, t, speed=speed, wheelbase=P003.wheelbase)["heave"]).max()
        assert heave < (0.7 if test.startswith("step") else 0.1) * passive, (variant, heave)
    assert set(GAINS_003) == {"step40", "step100", "sine40", "sine100"}


def test_sas_attitude_and_ride_lowers_peak_heave_and_pitch_on_the_003_step():
    p = plant(P003)
    step = Scenario("0.05 m step at 40 km/h", roads.Step(0.05, at=1.0, domain="time"),
                    duration=6.0, speed=roads.kmh(40), wheelbase=P003.wheelbase)
    passive = step.run(p)
    active = step.run(sas_design(car_model(P003), GAINS_003["step40"]["both"], "both").closed_loop)
    assert active["heave"].max() < 0.8 * passive["heave"].max()
    assert np.abs(active["pitch"]).max() < np.abs(passive["pitch"]).max()
    t = passive.t
    assert abs(first_peak(t, active["heave_acc"])[0]) < abs(first_peak(t, passive["heave_acc"])[0])


# ---------------------------------------------------------------------- PD/PID
def _roll_pd_kwargs():
    T = P004.strut_track
    return dict(measurement="roll", actuators=["force_left", "force_right"],
                output_map=[1 / T, -1 / T], response="roll", step_input="road_left",
                step_height=0.1, window=(0.0, 3.0))


def test_tuned_pd_meets_overshoot_and_settling_on_the_004_car():
    p = plant(P004)
    pd = tune_pd(p, maxiter=25, popsize=8, seed=1, **_roll_pd_kwargs())
    step = Scenario("0.1 m left-wheel step", roads.Step(0.1, domain="time"), duration=3.0,
                    right=None)
    rows = assert_specs(pd, [Stable(), Overshoot("roll", 5.0, step), SettlingTime("roll", 2.0, step)])
    assert rows[1].value <= 5.0 and rows[2].value < 2.0
    assert pd.info["overshoot_pct"] == pytest.approx(rows[1].value, abs=1e-6)
    assert set(pd.gains) == {"kp", "kd", "ki", "tau"}
    # same seed, same gains
    again = tune_pd(p, maxiter=25, popsize=8, seed=1, **_roll_pd_kwargs())
    assert again.gains == pd.gains


def test_impossible_pd_spec_raises_the_named_error():
    with pytest.raises(SpecNotMetError, match="settling time < 0.05 s") as err:
        tune_pd(plant(P004), overshoot_max=5.0, settling_max=0.05, maxiter=5, popsize=5,
                **_roll_pd_kwargs())
    assert "shortest reached" in str(err.value)


def test_pid_sweep_records_rms_and_step_metrics():
    study = pid_sweep(plant(P004), "kd", np.logspace(0, 6, 7), **{
        k: v for k, v in _roll_pd_kwargs().items()})
    assert study.rms.shape == (7,)
    # more roll damping lowers the overshoot of the roll step response
    assert study.overshoot_pct[-2] < study.overshoot_pct[0]
    assert np.all(study.stable[:-1])


def test_pid_filter_is_a_first_order_lag_on_the_derivative():
    c = pid_controller(0.0, 0.0, 2.0, tau=0.1, measurement="travel", actuators=["force"])
    s = 1j * 3.0
    assert complex(np.squeeze(c(s))) == pytest.approx(-2.0 * s / (0.1 * s + 1))
    with pytest.raises(ValueError, match="kp"):
        pid_controller(-1.0)


# ------------------------------------------------------------------------- LQR
def test_lqr_comfort_weight_lowers_rms_body_acceleration():
    p = plant(QC, road="velocity")
    values = []
    for w in (0.1, 1.0, 10.0, 100.0):
        d = lqr_design(p, {"heave_acc": w, "travel": 1e3, "tyre_defl": 1e4}, force_weight=1e-6)
        values.append(iso8608_rms(d.closed_loop, "C", 20.0, outputs=["heave_acc"])["heave_acc"])
    assert all(b < a for a, b in itertools.pairwise(values)), values


# --------------------------------------------------------------------- skyhook
def test_clipped_skyhook_never_injects_energy():
    semi = clipped_skyhook(car_model(QC), c_sky=4000.0, c_min=200.0, c_max=5000.0)
    res = semi.simulate(roads.HalfSineBump(0.05, 1.0, at=0.5), time_vector(3.0, 1e-3), speed=10.0)
    assert np.all(res["power"] <= 1e-9)
    assert np.all((res["damping"] >= 200.0 - 1e-9) & (res["damping"] <= 5000.0 + 1e-9))
    assert np.any(res["damping"] > 201.0)  # it does switch
    # the bounds are honoured at the extremes: c_min = c_max is a passive damper
    fixed = clipped_skyhook(car_model(QC), c_sky=4000.0, c_min=QC.damping, c_max=QC.damping)
    r2 = fixed.simulate(roads.HalfSineBump(0.05, 1.0, at=0.5), time_vector(3.0, 1e-3), speed=10.0)
    ref = simulate(plant(QC), roads.HalfSineBump(0.05, 1.0, at=0.5), time_vector(3.0, 1e-3), speed=10.0)
    np.testing.assert_allclose(r2["heave_acc"], ref["heave_acc"], atol=1e-5 * np.abs(ref["heave_acc"]).max())


def test_clipped_skyhook_bad_bounds():
    with pytest.raises(ValueError, match="c_min"):
        clipped_skyhook(car_model(QC), 1000.0, 3000.0, 2000.0)


# ----------------------------------------------------------------------- specs
def test_specs_rows_margins_and_readable_failures():
    p = plant(QC)
    d = skyhook_design(p, 2500.0)
    bump = Scenario("20 mm bump", roads.HalfSineBump(0.02, 2.0, at=0.5), duration=3.0, speed=10.0)
    loads = QC.static_wheel_loads()
    rows = evaluate_specs(d, [Stable(), PeakTravel(0.08, bump), TyreLoadRatio(loads, bump),
                              ForceLimit(1e5, bump), GainMargin("force", 6.0),
                              PhaseMargin("force", 30.0)])
    assert all(r.passed for r in rows)
    with pytest.raises(AssertionError) as err:
        assert_specs(d, [PeakTravel(1e-4, bump), ForceLimit(1.0, bump), Stable()])
    msg = str(err.value)
    assert "2 of 3 specs failed" in msg and "peak.travel" in msg and "peak.force" in msg
    assert "stable" not in msg.split("\n", 1)[1]
