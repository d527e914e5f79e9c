import dataclasses

import numpy as np
import pytest

from suspctl import presets, roads
from suspctl.design import Constraint, Objective, TimeRoad, knee_point, optimise_passive
from suspctl.errors import UnknownNameError
from suspctl.plants import plant_batch
from suspctl.rms import bump_energy
from suspctl.roads import road_inputs
from suspctl.sim import simulate_batch, time_vector

GA = presets.study002_ga()  # study 002's GA: the one problem designs/study002.py runs
CAR, TIES, VARS, OBJ = GA.template, GA.ties, GA.variables, list(GA.objectives)
BUMP = OBJ[0].road


@pytest.mark.parametrize("road, profile, speed", [
    ("displacement", roads.HalfSineBump(0.1, 1.0, at=0.3), 50 / 18),
    ("velocity", roads.CosineBump(0.08, 4.0, at=0.5), 12.0),
])
def test_exact_bump_rms_matches_simulation(road, profile, speed):
    b = plant_batch(CAR, road, fields={"damping": [700.0, 1400.0, 2800.0]})
    exact = bump_energy(b, profile, ["heave_acc", "travel", "tyre_defl"], 2.5, speed=speed)
    t = time_vector(2.5, 2e-5)
    u = np.zeros((len(b.inputs), t.size))
    for name, y in road_inputs(b, t, profile, speed=speed).items():
        u[b.inputs.index(name)] = y
    res = simulate_batch(b, t, u, outputs=["heave_acc", "travel", "tyre_defl"])
    simulated = np.trapezoid(res.outputs**2, t, axis=-1)
    np.testing.assert_allclose(exact, simulated, rtol=1e-6)


def test_single_objective_ga_finds_the_grid_minimum():
    # 2-D: damping and spring of the quarter car, minimise RMS body acceleration plus
    # a travel penalty (an interior optimum)
    bump = BUMP
    obj = [Objective("J", {"heave_acc": 1.0, "travel": 200.0}, bump)]
    vars2 = {"spring_stiffness": (8000.0, 20000.0), "damping": (300.0, 4000.0)}
    res = optimise_passive(CAR, vars2, obj, pop_size=40, generations=40, seed=3, progress=False)
    k = np.linspace(8000, 20000, 121)
    c = np.linspace(300, 4000, 371)
    K, Cg = np.meshgrid(k, c)
    b = plant_batch(CAR, fields={"spring_stiffness": K.ravel(), "damping": Cg.ravel()})
    b = b.with_combinations({"J": {"heave_acc": 1.0, "travel": 200.0}})
    grid = np.sqrt(bump_energy(b, bump.profile, ["J"], 2.0, speed=bump.speed)[:, 0] / 2.0)
    assert res.F[0, 0] == pytest.approx(grid.min(), rel=0.01)
    assert res.F[0, 0] <= grid.min() * 1.01


def test_same_seed_same_front_and_ties_honoured():
    a = optimise_passive(CAR, VARS, OBJ, ties=TIES, pop_size=30, generations=15, seed=7, progress=False)
    b = optimise_passive(CAR, VARS, OBJ, ties=TIES, pop_size=30, generations=15, seed=7, progress=False)
    np.testing.assert_array_equal(a.X, b.X)
    np.testing.assert_array_equal(a.F, b.F)
    for p in a.params:
        assert p.sprung_mass == pytest.approx(10 * p.unsprung_mass, rel=1e-12)
        assert p.tyre_stiffness == pytest.approx(12 * p.spring_stiffness, rel=1e-12)
    assert a.evaluations == 30 * 15 and len(a.history) == 15


def test_different_seeds_find_the_same_front():
    fronts = [optimise_passive(CAR, VARS, OBJ, ties=TIES, pop_size=60, generations=60, seed=s,
                               progress=False) for s in (1, 2)]
    # compare the fronts as RH(RC) curves over their common RC range
    lo = max(f.F[:, 0].min() for f in fronts)
    hi = min(f.F[:, 0].max() for f in fronts)
    grid = np.linspace(lo, hi, 20)
    curves = [np.interp(grid, f.F[:, 0], f.F[:, 1]) for f in fronts]
    np.testing.assert_allclose(curves[0], curves[1], rtol=0.03)


def test_constraints_are_respected_by_every_returned_design():
    con = [Constraint("travel", "travel", BUMP, limit=0.02)]
    res = optimise_passive(CAR, VARS, OBJ, ties=TIES, constraints=con, pop_size=40,
                           generations=25, seed=4, progress=False)
    assert np.all(res.G <= 1e-12)
    b = plant_batch(CAR, fields={"unsprung_mass": res.X[:, 0],
                                 "sprung_mass": 10 * res.X[:, 0],
                                 "spring_stiffness": res.X[:, 1],
                                 "tyre_stiffness": 12 * res.X[:, 1], "damping": res.X[:, 2]})
    travel = np.sqrt(bump_energy(b, BUMP.profile, ["travel"], 2.0, speed=BUMP.speed)[:, 0] / 2.0)
    assert np.all(travel <= 0.02 + 1e-12)


def test_time_simulated_objectives_on_a_full_car():
    car = presets.get("study000_absorber").params
    road = TimeRoad(roads.ISO8608("C", seed=1, fade_in=5.0), duration=3.0, dt=2e-3, speed=roads.kmh(80),
                    wheelbase=car.wheelbase, right=roads.ISO8608("C", seed=2, fade_in=5.0))
    res = optimise_passive(car, {"absorber.mass": (1, 10), "absorber.stiffness": (5, 100),
                                 "absorber.damping": (2, 80)},
                           [Objective("roll", "roll", road, metric="peak"),
                            Objective("roll acc", "roll_acc", road)],
                           pop_size=12, generations=3, seed=0, progress=False)
    assert res.F.shape[1] == 2 and np.all(np.isfinite(res.F))
    for p in res.params:
        assert 1 <= p.absorber.mass <= 10


def test_bad_bounds_and_unknown_fields_are_clear_errors():
    with pytest.raises(ValueError, match="lower bound 30.0 > upper bound 20.0"):
        optimise_passive(CAR, {"damping": (30.0, 20.0)}, OBJ[:1], progress=False)
    with pytest.raises(ValueError, match="finite"):
        optimise_passive(CAR, {"damping": (0.0, np.inf)}, OBJ[:1], progress=False)
    with pytest.raises(UnknownNameError, match="dampng"):
        optimise_passive(CAR, {"dampng": (1.0, 2.0)}, OBJ[:1], progress=False)
    with pytest.raises(ValueError, match="QuarterCar.unsprung_mass"):
        optimise_passive(CAR, {"unsprung_mass": (-1.0, 2.0)}, OBJ[:1], progress=False)


def test_knee_point_of_a_known_front():
    x = np.linspace(0, 1, 101)
    F = np.column_stack([x, (1 - np.sqrt(x)) ** 2])  # convex front, knee at x = 0.25
    k = knee_point(F)
    assert F[k, 0] == pytest.approx(0.25, abs=0.02)


def test_random_road_objectives_are_batched_lyapunov_rms():
    from suspctl.design import RandomRoad, evaluate_objectives
    from suspctl.plants import plant
    from suspctl.rms import iso8608_rms

    road = RandomRoad("C", 20.0)
    cars = [dataclasses.replace(CAR, damping=c) for c in (700.0, 1400.0, 2800.0)]
    got = evaluate_objectives(cars, [Objective("acc", "heave_acc", road),
                                     Objective("travel", "travel", road)])
    for k, car in enumerate(cars):
        ref = iso8608_rms(plant(car, road="velocity"), "C", 20.0)
        assert got[k, 0] == pytest.approx(ref["heave_acc"], rel=1e-9)
        assert got[k, 1] == pytest.approx(ref["travel"], rel=1e-9)
    half = presets.get("study003").params  # rear wheels: per-design Padé delay path
    val = evaluate_objectives([half], [Objective("acc", "heave_acc",
                                                 RandomRoad("C", 20.0, wheelbase=half.wheelbase))])
    ref = iso8608_rms(plant(half, road="velocity"), "C", 20.0, wheelbase=half.wheelbase)
    assert val[0, 0] == pytest.approx(ref["heave_acc"], rel=1e-9)


def test_exact_bump_rms_refuses_plants_with_rear_wheels():
    # the exact route has no wheelbase delay: it must not silently drive the rear with the front
    b = plant_batch([presets.get("study003").params])
    with pytest.raises(ValueError, match="wheelbase later"):
        bump_energy(b, roads.HalfSineBump(0.05, 1.0), ["heave_acc"], 2.0, speed=10.0)
