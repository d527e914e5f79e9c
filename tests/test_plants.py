"""Physics checks of every plant model; each can fail if a sign, term or unit is wrong."""

import dataclasses

import control
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from suspctl import params, presets
from suspctl.analysis import modes
from suspctl.params import GRAVITY, Corner, FullCar, HalfCarPitch, HalfCarRoll, QuarterCar
from suspctl.plants import (
    full_car,
    half_car_pitch,
    mechanics,
    plant,
    quarter_car,
    quarter_car_mechanics,
)
from suspctl.signals import road_inputs_of, signal_name

QC = QuarterCar(sprung_mass=300.0, unsprung_mass=40.0, spring_stiffness=20e3,
                damping=1.2e3, tyre_stiffness=180e3)


def _road_names(sys):
    return road_inputs_of(sys.input_labels)


def _dc(sys, outputs, inputs):
    """DC gain of the sum of the named inputs to each named output."""
    G = control.dcgain(sys)
    oi = [sys.output_labels.index(o) for o in outputs]
    ii = [sys.input_labels.index(i) for i in inputs]
    return np.asarray(G)[np.ix_(oi, ii)].sum(axis=1)


# ----------------------------------------------------------- matrix properties
def test_mass_stiffness_damping_symmetric_definite(preset):
    m = mechanics(preset.params)
    for name, X in (("M", m.mass), ("K", m.stiffness), ("C", m.damping)):
        np.testing.assert_allclose(X, X.T, rtol=0, atol=1e-13 * np.abs(X).max(), err_msg=name)
    assert np.linalg.eigvalsh(m.mass).min() > 0
    assert np.linalg.eigvalsh(m.stiffness).min() > 0
    assert np.linalg.eigvalsh(m.damping).min() > -1e-9 * np.abs(m.damping).max()


# ------------------------------------------------------- static / DC behaviour
def test_equal_unit_road_steps_lift_everything_by_one(preset):
    sys = plant(preset.params)
    roads = _road_names(sys)
    lifted = [o for o in sys.output_labels
              if o in ("heave", "seat", "absorber") or (o.startswith("wheel_") and "vel" not in o
              and "acc" not in o) or o == "wheel"]
    np.testing.assert_allclose(_dc(sys, lifted, roads), 1.0, rtol=1e-9)
    pivot = getattr(preset.params, "pitch_arm", None)
    still = [o for o in sys.output_labels if o.startswith("travel") or o.startswith("tyre_")
             or o in ("roll", "heave_acc") or (o == "pitch" and pivot is None)]
    np.testing.assert_allclose(_dc(sys, still, roads), 0.0, atol=1e-9)
    if pivot is not None:  # body pivoting about a fixed front joint pitches when lifted
        assert _dc(sys, ["pitch"], roads)[0] == pytest.approx(1 / pivot)


def test_quarter_car_static_deflection_is_weight_over_stiffness():
    m = quarter_car_mechanics(QC)
    weight = -GRAVITY * np.diag(m.mass)  # gravity as a generalised force
    q = np.linalg.solve(m.stiffness, weight)
    heave, wheel = q
    assert heave - wheel == pytest.approx(-GRAVITY * QC.sprung_mass / QC.spring_stiffness)
    assert wheel == pytest.approx(-GRAVITY * (QC.sprung_mass + QC.unsprung_mass)
                                  / QC.tyre_stiffness)


def test_quarter_car_static_actuator_force():
    sys = quarter_car(QC)
    F = 1000.0
    travel, heave, wheel = _dc(sys, ["travel", "heave", "wheel"], ["force"]) * F
    assert travel == pytest.approx(F / QC.spring_stiffness)  # strut alone resists F
    assert wheel == pytest.approx(0.0, abs=1e-12)  # internal force: tyre load unchanged
    assert heave == pytest.approx(F / QC.spring_stiffness)


def test_pitch_half_car_static_loads_follow_the_lever_rule():
    car = presets.get("study003").params
    m = mechanics(car)
    q = np.linalg.solve(m.stiffness, -GRAVITY * np.diag(m.mass) * _translational(m))
    sys = half_car_pitch(car)
    # tyre forces from the static deflection, through the plant's own output map
    C = np.asarray(sys.C)
    x = np.concatenate([q, np.zeros_like(q)])
    loads = {c: (C[sys.output_labels.index(signal_name("tyre_force", c))] @ x) for c in ("front", "rear")}
    expected = car.static_wheel_loads()
    for c in loads:
        assert loads[c] == pytest.approx(expected[c], rel=1e-9)


def test_full_car_tyre_forces_carry_total_weight(preset):
    m = mechanics(preset.params)
    q = np.linalg.solve(m.stiffness, -GRAVITY * np.diag(m.mass) * _translational(m))
    sys = plant(preset.params, road="velocity")
    # velocity form: states are the element deflections then velocities
    e = m.deflection_map @ q
    x = np.concatenate([e, np.zeros(len(m.dofs))])
    C = np.asarray(sys.C)
    total = sum(C[sys.output_labels.index(o)] @ x for o in sys.output_labels
                if o.startswith("tyre_force"))
    weight = GRAVITY * sum(np.diag(m.mass) * _translational(m))
    assert total == pytest.approx(weight, rel=1e-9)


def _translational(m):
    return np.array([0.0 if u == "rad" else 1.0 for u in m.dof_units])


# ------------------------------------------------------------- sign conventions
def test_sign_convention_pitch_nose_down_roll_right_down():
    car = presets.get("study001").params
    sys = full_car(car)
    L, T = car.wheelbase, car.track_width
    # front roads up 1 m: body front up, nose up -> pitch (nose-down +) = -1/L
    assert _dc(sys, ["pitch"], ["road_fl", "road_fr"])[0] == pytest.approx(-1 / L)
    assert _dc(sys, ["heave"], ["road_fl", "road_fr"])[0] == pytest.approx(car.rear_distance / L)
    # left roads up 1 m: left side up = right side down -> roll + = 1/T
    assert _dc(sys, ["roll"], ["road_fl", "road_rl"])[0] == pytest.approx(1 / T)


def test_actuator_pushes_body_up_and_wheel_down():
    sys = quarter_car(QC)
    # initial acceleration response to a force step: D-matrix of accelerations
    D = np.asarray(sys.D)
    j = sys.input_labels.index("force")
    assert D[sys.output_labels.index("heave_acc"), j] == pytest.approx(1 / QC.sprung_mass)
    assert D[sys.output_labels.index("wheel_acc"), j] == pytest.approx(-1 / QC.unsprung_mass)


# ---------------------------------------------------------- symmetry/decoupling
def _symmetric_full_car():
    front = Corner(unsprung_mass=40.0, spring_stiffness=22e3, damping=1.5e3, tyre_stiffness=2e5)
    rear = Corner(unsprung_mass=45.0, spring_stiffness=26e3, damping=1.7e3, tyre_stiffness=2e5)
    return FullCar(sprung_mass=1300.0, pitch_inertia=2100.0, roll_inertia=480.0,
                   front_distance=1.15, rear_distance=1.45, left_distance=0.76,
                   right_distance=0.76, fl=front, fr=front, rl=rear, rr=rear)


def test_symmetric_full_car_does_not_roll_under_equal_left_right_inputs():
    sys = full_car(_symmetric_full_car())
    t = np.linspace(0, 3, 1501)
    bump = 0.05 * np.sin(np.pi * np.clip(t, 0, 0.3) / 0.3)
    delayed = np.interp(t - 0.2, t, bump, left=0)
    u = np.zeros((8, t.size))
    u[0] = u[1] = bump  # fl, fr
    u[2] = u[3] = delayed  # rl, rr
    y = control.forced_response(sys, t, u).outputs
    roll = y[sys.output_labels.index("roll")]
    pitch = y[sys.output_labels.index("pitch")]
    assert np.abs(pitch).max() > 1e-3  # the test drives the car ...
    assert np.abs(roll).max() < 1e-12  # ... but it does not roll


def test_half_car_with_dynamic_index_one_decouples_into_quarter_cars():
    m, a, b = 1400.0, 1.1, 1.5
    front = Corner(unsprung_mass=38.0, spring_stiffness=24e3, damping=1.4e3, tyre_stiffness=2e5)
    rear = Corner(unsprung_mass=42.0, spring_stiffness=21e3, damping=1.3e3, tyre_stiffness=1.9e5)
    half = HalfCarPitch(sprung_mass=m, pitch_inertia=m * a * b, front_distance=a,
                        rear_distance=b, front=front, rear=rear)
    L = a + b
    quarters = [
        QuarterCar(sprung_mass=share, unsprung_mass=c.unsprung_mass,
                   spring_stiffness=c.spring_stiffness, damping=c.damping,
                   tyre_stiffness=c.tyre_stiffness)
        for share, c in ((m * b / L, front), (m * a / L, rear))
    ]
    f_half = sorted(md.frequency_hz for md in modes(half).undamped)
    f_quarter = sorted(md.frequency_hz for q in quarters for md in modes(q).undamped)
    np.testing.assert_allclose(f_half, f_quarter, rtol=1e-9)
    z_half = sorted(md.damping_ratio for md in modes(half).damped)
    z_quarter = sorted(md.damping_ratio for q in quarters for md in modes(q).damped)
    np.testing.assert_allclose(z_half, z_quarter, rtol=1e-9)


def test_beam_axle_with_point_masses_equals_independent_wheels():
    c = Corner(unsprung_mass=55.0, spring_stiffness=40e3, damping=3e3, tyre_stiffness=2.5e5,
               tyre_damping=500.0)
    base = HalfCarRoll(sprung_mass=900.0, roll_inertia=300.0, track_width=1.4, left=c, right=c)
    beam = dataclasses.replace(base, axle="beam", axle_roll_inertia=110.0 * 0.7**2)
    f1 = [m.frequency_hz for m in modes(base).damped]
    f2 = [m.frequency_hz for m in modes(beam).damped]
    np.testing.assert_allclose(sorted(f1), sorted(f2), rtol=1e-9)
    inboard = dataclasses.replace(beam, spring_track=1.0)  # softer in roll
    assert modes(inboard).find("roll").frequency_hz < modes(beam).find("roll").frequency_hz


# -------------------------------------------------------------- frequencies
def test_quarter_car_frequencies_match_the_two_mass_closed_form():
    ms, mu, ks, kt = QC.sprung_mass, QC.unsprung_mass, QC.spring_stiffness, QC.tyre_stiffness
    # ms*mu*w^4 - (ms*(ks+kt) + mu*ks) w^2 + ks*kt = 0
    w2 = np.roots([ms * mu, -(ms * (ks + kt) + mu * ks), ks * kt])
    expected = np.sort(np.sqrt(w2)) / (2 * np.pi)
    got = [m.frequency_hz for m in modes(QC).undamped]
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    assert [m.name for m in modes(QC).undamped] == ["heave", "wheel hop"]


def test_invariant_point_of_the_quarter_car():
    sys = quarter_car(QC)
    siso = sys[sys.output_labels.index("heave_acc"), sys.input_labels.index("force")]
    zeros = control.zeros(control.minreal(siso, verbose=False))
    w_hop = np.sqrt(QC.tyre_stiffness / QC.unsprung_mass)
    assert np.min(np.abs(zeros - 1j * w_hop)) < 1e-6 * w_hop
    assert np.min(np.abs(zeros + 1j * w_hop)) < 1e-6 * w_hop
    # ... and the force cannot change heave_acc per road input there: |G(j w_hop)| = 0
    mag = abs(control.evalfr(siso, 1j * w_hop))
    assert mag < 1e-9 * abs(control.evalfr(siso, 1j * 0.5 * w_hop))


def test_velocity_form_is_the_displacement_form_times_s(preset):
    disp = plant(preset.params, "displacement")
    vel = plant(preset.params, "velocity")
    common = [o for o in vel.output_labels if o in disp.output_labels]
    assert "travel" in " ".join(common)
    for w in (0.7, 6.0, 40.0):
        s = 1j * w
        Gd = disp(s)
        Gv = vel(s)
        n_road = len(road_inputs_of(disp.input_labels))
        for o in common:
            i, j = disp.output_labels.index(o), vel.output_labels.index(o)
            np.testing.assert_allclose(Gv[j, :n_road] * s, Gd[i, :n_road], rtol=1e-8, atol=1e-12)
            np.testing.assert_allclose(Gv[j, n_road:], Gd[i, n_road:], rtol=1e-8, atol=1e-14)


def test_tyre_damping_outputs_need_the_velocity_form():
    car = dataclasses.replace(QC, tyre_damping=300.0)
    disp, vel = quarter_car(car), quarter_car(car, road="velocity")
    assert "tyre_force" not in disp.output_labels  # improper with a displacement input
    assert "wheel_acc" not in disp.output_labels
    assert {"tyre_force", "wheel_acc"} <= set(vel.output_labels)
    assert "wheel_vel_shifted" in disp.state_labels


def test_bad_road_form_is_a_clear_error():
    with pytest.raises(ValueError, match="road = 'vel'"):
        quarter_car(QC, road="vel")
    with pytest.raises(TypeError, match="expected suspctl.params.QuarterCar"):
        quarter_car(presets.get("study003").params)


def test_full_car_has_seat_and_absorber_signals():
    sys = full_car(presets.get("study000_absorber").params)
    for name in ("seat", "seat_acc", "absorber", "absorber_acc", "heave_acc", "roll_acc",
                 "travel_rr", "tyre_force_fl", "wheel_acc_rl"):
        assert name in sys.output_labels
    assert sys.input_labels == ["road_fl", "road_fr", "road_rl", "road_rr",
                                "force_fl", "force_fr", "force_rl", "force_rr"]
    assert sys.nstates == 18


def test_quarter_car_signal_names_are_the_contract():
    sys = quarter_car(QC)
    assert sys.input_labels == ["road", "force"]
    for name in ("heave", "heave_vel", "heave_acc", "travel", "tyre_defl", "tyre_force",
                 "wheel", "wheel_acc"):
        assert name in sys.output_labels


def test_velocity_full_car_has_the_uncontrollable_warp_integrator():
    sys = full_car(_symmetric_full_car(), road="velocity")
    eig = np.linalg.eigvals(sys.A)
    assert np.sum(np.abs(eig) < 1e-8) == 1  # one mode at s = 0: road warp integrated
    assert np.all(eig.real < 1e-8)


# ------------------------------------------------------------------ hypothesis
positive = st.floats(min_value=0.05, max_value=20.0)


@st.composite
def corners(draw):
    return Corner(unsprung_mass=20 + 60 * draw(positive) / 20,
                  spring_stiffness=5e3 + 1e5 * draw(positive) / 20,
                  damping=50 + 5e3 * draw(positive) / 20,
                  tyre_stiffness=5e4 + 4e5 * draw(positive) / 20,
                  tyre_damping=draw(st.sampled_from([0.0, 200.0])))


@st.composite
def full_cars(draw):
    seat = draw(st.sampled_from([None, params.Seat(mass=80, stiffness=4e4, damping=800, x=0.3, y=0.4)]))
    absorber = draw(st.sampled_from([None, params.Absorber(mass=5, stiffness=900, damping=20, x=0.2, y=-0.3)]))
    return FullCar(sprung_mass=500 + 100 * draw(positive), pitch_inertia=500 + 200 * draw(positive),
                   roll_inertia=100 + 50 * draw(positive), front_distance=0.5 + draw(positive) / 10,
                   rear_distance=0.5 + draw(positive) / 10, left_distance=0.4 + draw(positive) / 40,
                   right_distance=0.4 + draw(positive) / 40, fl=draw(corners()), fr=draw(corners()),
                   rl=draw(corners()), rr=draw(corners()), seat=seat, absorber=absorber)


@st.composite
def any_car(draw):
    kind = draw(st.sampled_from(["quarter", "pitch", "roll", "beam", "full"]))
    c1, c2 = draw(corners()), draw(corners())
    if kind == "quarter":
        return QuarterCar(sprung_mass=c1.unsprung_mass * (2 + draw(positive)),
                          unsprung_mass=c1.unsprung_mass, spring_stiffness=c1.spring_stiffness,
                          damping=c1.damping, tyre_stiffness=c1.tyre_stiffness,
                          tyre_damping=c1.tyre_damping)
    if kind == "pitch":
        return HalfCarPitch(sprung_mass=300 + 100 * draw(positive),
                            pitch_inertia=200 + 100 * draw(positive),
                            front_distance=0.5 + draw(positive) / 10,
                            rear_distance=0.5 + draw(positive) / 10, front=c1, rear=c2)
    if kind in ("roll", "beam"):
        return HalfCarRoll(sprung_mass=300 + 50 * draw(positive),
                           roll_inertia=50 + 20 * draw(positive),
                           track_width=1.0 + draw(positive) / 20, left=c1, right=c2,
                           axle="beam" if kind == "beam" else "independent",
                           axle_roll_inertia=30.0 + draw(positive),
                           spring_track=0.8 + draw(positive) / 40)
    return draw(full_cars())


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(any_car())
def test_every_passive_model_is_asymptotically_stable(car):
    A = np.asarray(plant(car).A)
    assert np.linalg.eigvals(A).real.max() < 0


def test_absorber_on_a_heavy_body_rings_at_its_tuning_frequency():
    """A light absorber on a body far heavier than it: its mode is sqrt(k/m)/2π and its
    shape is almost pure absorber motion (pins the absorber's mass/spring/mount wiring)."""
    base = _symmetric_full_car()
    ab = params.Absorber(mass=2.0, stiffness=800.0, damping=0.0, x=0.3, y=-0.2)
    car = dataclasses.replace(base, absorber=ab)
    mode = modes(car).find("absorber", which="undamped")
    assert mode.frequency_hz == pytest.approx(ab.tuning_frequency_hz, rel=2e-3)
    assert mode.energy["absorber"] > 0.99
    # and it feels the body at its mount: lifting the roads lifts it by the same 1 m
    assert _dc(full_car(car), ["absorber"], ["road_fl", "road_fr", "road_rl", "road_rr"])[0] == \
        pytest.approx(1.0)
