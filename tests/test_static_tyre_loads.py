"""One static tyre load everywhere: the car's own equilibrium under gravity.

The reference (:mod:`statics_by_hand`) is typed from the parameters by hand (rigid
body, series springs and tyres, anti-roll bars, seat and absorber) and solved with
numpy; it does not read suspctl's element list, mechanics or GRAVITY.
"""

import warnings
from dataclasses import replace

import numpy as np
import pytest
from cars import P001, P003, P004, QC, suv
from statics_by_hand import CORNERS, G
from statics_by_hand import full_car_tyre_loads as _reference_full

from suspctl.design import rules
from suspctl.errors import LiftOffAtRestError, VehicleRangeWarning
from suspctl.params import Absorber, Seat
from suspctl.plants import mechanics, plant, static_tyre_deflections, static_tyre_loads
from suspctl.signals import signal_name


def _weight(car) -> float:
    mounted = sum(m.mass for m in (car.seat, car.absorber) if m is not None)
    return G * (car.sprung_mass + mounted + sum(c.unsprung_mass for c in car.corners.values()))


def _moments(car, loads) -> tuple:
    """Moments about the CG [N·m] of the tyre loads minus the weights off the CG."""
    mx = sum(loads[c] * car.corner_position(c)[0] for c in CORNERS)
    my = sum(loads[c] * car.corner_position(c)[1] for c in CORNERS)
    for c in CORNERS:
        x, y = car.corner_position(c)
        mx -= G * car.corners[c].unsprung_mass * x
        my -= G * car.corners[c].unsprung_mass * y
    for m in (car.seat, car.absorber):
        if m is not None:
            mx -= G * m.mass * m.x
            my -= G * m.mass * m.y
    return mx, my


def _mirror(car, **kw):
    """A left-right mirror-symmetric car: the left corners on the right, CG and
    mounted masses on the centre line."""
    return replace(car, fr=car.fl, rr=car.rl, right_distance=car.left_distance,
                   seat=None if car.seat is None else replace(car.seat, y=0.0),
                   absorber=None if car.absorber is None else replace(car.absorber, y=0.0), **kw)


# ------------------------------------------------------------------ the physics
@pytest.mark.parametrize("car", [P001, suv(), suv(absorber=True), suv(seat=False)],
                         ids=["study001", "suv", "suv_absorber", "suv_no_seat"])
def test_the_loads_are_the_equilibrium_typed_by_hand(car):
    loads = static_tyre_loads(car)
    ref = _reference_full(car)
    for c in CORNERS:
        assert loads[c] == pytest.approx(ref[c], rel=1e-10)
    assert sum(loads.values()) == pytest.approx(_weight(car), rel=1e-12)
    mx, my = _moments(car, loads)
    assert abs(mx) < 1e-9 * _weight(car) and abs(my) < 1e-9 * _weight(car)


def test_velocity_form_tyre_force_at_rest_is_the_load_per_corner():
    car = suv(absorber=True)
    m = mechanics(car)
    sys = plant(car, road="velocity")
    vertical = np.array([u == "m" for u in m.dof_units], float)
    q = np.linalg.solve(m.stiffness, -G * m.mass @ vertical)
    x = np.concatenate([m.deflection_map @ q, np.zeros(len(m.dofs))])
    C = np.asarray(sys.C)
    loads = static_tyre_loads(car)
    for c in CORNERS:
        assert C[sys.output_labels.index(signal_name("tyre_force", c))] @ x == \
            pytest.approx(loads[c], rel=1e-10)


@pytest.mark.parametrize("car", [QC, P003, P004, replace(P004, axle="beam", axle_roll_inertia=40.0)],
                         ids=["quarter", "pitch", "roll", "roll_beam"])
@pytest.mark.parametrize("factor", [0.5, 1.0, 3.0])
def test_one_or_two_tyres_are_determinate_the_lever_rule_whatever_the_stiffness(car, factor):
    corners = car.corners
    first = next(iter(corners))
    if first == "":
        soft = replace(car, spring_stiffness=car.spring_stiffness * factor)
    else:
        c = corners[first]
        soft = replace(car, **{first: replace(c, spring_stiffness=c.spring_stiffness * factor,
                                              tyre_stiffness=c.tyre_stiffness / factor)})
    loads, lever = static_tyre_loads(soft), soft.static_wheel_loads()
    assert loads == pytest.approx(lever, rel=1e-10)


# -------------------------------------------------- the lever rule against it
@pytest.mark.parametrize("bars", [(0.0, 0.0), (2.0e4, 0.0), (1.5e4, 6.0e3)])
def test_lever_rule_is_the_equilibrium_where_the_car_is_alike_left_and_right(bars):
    for base in (P001, suv(absorber=True)):
        sym = _mirror(base, front_anti_roll_bar=bars[0], rear_anti_roll_bar=bars[1])
        assert static_tyre_loads(sym) == pytest.approx(sym.static_wheel_loads(), rel=1e-10)


def test_study001_lever_rule_misplaces_the_weight_its_unequal_rear_springs_carry():
    loads, lever = static_tyre_loads(P001), P001.static_wheel_loads()
    ref = _reference_full(P001)
    # the softer rear-right spring carries less than the lever rule puts on it, the
    # diagonally opposite front-right more: a statically indeterminate split
    assert P001.rr.spring_stiffness < P001.rl.spring_stiffness
    assert loads["rr"] == pytest.approx(ref["rr"], rel=1e-10)
    assert (lever["rr"] - loads["rr"]) / loads["rr"] > 0.03
    assert loads["fr"] > lever["fr"] and loads["rl"] > lever["rl"] and loads["fl"] < lever["fl"]
    # the lever rule's loss is a pure warp: same total, same moments
    assert sum(lever.values()) == pytest.approx(sum(loads.values()), rel=1e-12)
    warp = {c: lever[c] - loads[c] for c in CORNERS}
    assert warp["fl"] == pytest.approx(-warp["fr"], rel=1e-9)
    assert warp["rr"] == pytest.approx(-warp["rl"], rel=1e-9)


@pytest.mark.parametrize("factor", np.geomspace(0.4, 2.5, 7))
def test_a_range_of_corner_asymmetries(factor):
    """Scale the rear-right spring of the SUV: the equilibrium follows the hand
    reference, the softer the corner the less it carries, the lever rule never moves."""
    car = suv(absorber=True)
    soft = replace(car, rr=replace(car.rr, spring_stiffness=car.rr.spring_stiffness * factor))
    loads, ref = static_tyre_loads(soft), _reference_full(soft)
    for c in CORNERS:
        assert loads[c] == pytest.approx(ref[c], rel=1e-10)
    assert soft.static_wheel_loads() == pytest.approx(car.static_wheel_loads(), rel=1e-12)
    assert sum(loads.values()) == pytest.approx(_weight(soft), rel=1e-12)
    base = static_tyre_loads(car)
    if factor < 1:
        assert loads["rr"] < base["rr"]
    elif factor > 1:
        assert loads["rr"] > base["rr"]


def test_an_anti_roll_bar_moves_the_split_of_an_asymmetric_car():
    car = replace(P001, front_anti_roll_bar=0.0)
    stiff = replace(P001, front_anti_roll_bar=3.0e4)
    a, b = static_tyre_loads(car), static_tyre_loads(stiff)
    assert b["fr"] != pytest.approx(a["fr"], rel=1e-4)  # the bar carries part of the warp
    assert b == pytest.approx(_reference_full(stiff), rel=1e-10)
    assert stiff.static_wheel_loads() == pytest.approx(car.static_wheel_loads(), rel=1e-12)


def test_motion_ratios_enter_through_the_wheel_rate():
    car = suv()
    mr = replace(car, rr=replace(car.rr, spring_stiffness=car.rr.spring_stiffness / 0.8 ** 2,
                                 spring_motion_ratio=0.8))
    assert static_tyre_loads(mr) == pytest.approx(static_tyre_loads(car), rel=1e-10)
    half = replace(car, rr=replace(car.rr, spring_motion_ratio=0.7))
    assert static_tyre_loads(half) == pytest.approx(_reference_full(half), rel=1e-10)


# --------------------------------------------------------- every user of it
def test_bryson_weights_and_tyre_deflections_use_the_equilibrium():
    car = suv(absorber=True)
    ref = _reference_full(car)
    lever = car.static_wheel_loads()
    w = rules.bryson_weights(car, stroke=0.08)
    defl = static_tyre_deflections(car)
    for c in CORNERS:
        kt = car.corners[c].tyre_stiffness
        assert defl[c] == pytest.approx(ref[c] / kt, rel=1e-10)
        assert rules.static_tyre_deflections(car)[c] == pytest.approx(ref[c] / kt, rel=1e-10)
        assert w[signal_name("tyre_defl", c)] == pytest.approx((kt / ref[c]) ** 2, rel=1e-9)
    assert any(abs(lever[c] - ref[c]) > 1e-3 * ref[c] for c in CORNERS)  # the test can tell


def test_nonlinear_lift_off_uses_the_same_loads():
    from suspctl.nonlinear import static_tyre_loads as nonlinear_loads

    for car in (P001, suv(absorber=True), QC):
        model = mechanics(car)
        from suspctl.plants import SecondOrderModel

        batched = nonlinear_loads(SecondOrderModel.stack([model]))[0]
        assert list(batched) == pytest.approx(list(static_tyre_loads(car).values()), rel=1e-13)


def test_robustness_samples_carry_their_own_equilibrium():
    from suspctl.robustness.analysis import _static_loads
    from suspctl.uncertain import Range, UncertainCar

    car = UncertainCar(P001, [Range("rr.spring_stiffness", 2.0e4, 4.5e4),
                              Range("sprung_mass", 900.0, 1200.0)])
    values = np.array([[2.1e4, 950.0], [4.4e4, 1150.0], [3.2e4, 1000.0]])
    loads = _static_loads(car, values)
    fields = car.fields_of(values)
    for i in range(values.shape[0]):
        one = replace(P001, sprung_mass=float(fields["sprung_mass"][i]),
                      rr=replace(P001.rr, spring_stiffness=float(fields["rr.spring_stiffness"][i])))
        ref = _reference_full(one)
        for c in CORNERS:
            assert loads[c][i] == pytest.approx(ref[c], rel=1e-9)


# ----------------------------------------------------------- lift-off at rest
def test_a_car_that_lifts_a_wheel_at_rest_is_an_error_naming_it():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", VehicleRangeWarning)
        tail_heavy = replace(suv(seat=False), absorber=Absorber(mass=2500.0, stiffness=5e6,
                                                                damping=0.0, x=-4.0, y=0.0))
        leaning = replace(suv(), seat=Seat(mass=2500.0, stiffness=5e6, damping=100.0,
                                           x=0.0, y=2.5))
    with pytest.raises(LiftOffAtRestError, match=r"corner 'f[lr]'.*off the ground at rest"):
        static_tyre_loads(tail_heavy)
    with pytest.raises(LiftOffAtRestError, match=r"corner '[fr]r'"):
        static_tyre_loads(leaning)
    with pytest.raises(LiftOffAtRestError, match="off the ground"):
        rules.bryson_weights(tail_heavy, stroke=0.08)
    from suspctl.nonlinear import assemble  # noqa: F401 -- same function, same error
    from suspctl.nonlinear import static_tyre_loads as nonlinear_loads
    from suspctl.plants import SecondOrderModel

    with pytest.raises(LiftOffAtRestError):
        nonlinear_loads(SecondOrderModel.stack([mechanics(tail_heavy)]))


def test_four_identical_corners_need_the_cg_centred_one_way_for_the_lever_rule():
    """Four alike corners: the body loads are planar in (x, y); the lever rule's
    product of levers is planar only when the CG is centred in x or in y."""
    car = suv(seat=False)
    same = replace(car, rl=car.fl, rr=car.fl)
    centred = replace(same, right_distance=same.left_distance)
    assert static_tyre_loads(centred) == pytest.approx(centred.static_wheel_loads(), rel=1e-10)
    off = replace(same, left_distance=0.95, right_distance=0.67)  # and a != b already
    loads, lever = static_tyre_loads(off), off.static_wheel_loads()
    assert loads == pytest.approx(_reference_full(off), rel=1e-10)
    assert max(abs(loads[c] - lever[c]) / loads[c] for c in CORNERS) > 1e-3
