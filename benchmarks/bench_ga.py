"""Study 002's Pareto run (NSGA-II, population 100, 100 generations): suspctl's batched
exact-RMS evaluation against the same problem as a pymoo *elementwise* problem that
simulates each design with control.forced_response, in the same run.

    python benchmarks/bench_ga.py             # the forced_response run: 3 generations,
    python benchmarks/bench_ga.py --loop-gens 5   # extrapolated to 100

Objectives: RMS body acceleration and RMS body-minus-road displacement over 0-2 s
after the thesis' bump (0.1 m half-sine, 1 m long, 10 km/h); variables m2, k1, c1 with
m1 = 10 m2 and k2 = 12 k1 (bounds as in designs/study002.py).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import control
import numpy as np

from suspctl import presets, roads
from suspctl.design import Bump, Objective, optimise_passive
from suspctl.model import car_model
from suspctl.plants import quarter_car
from suspctl.sim import time_vector

VARS = {"unsprung_mass": (15.0, 35.0), "spring_stiffness": (8000.0, 20000.0),
        "damping": (500.0, 2500.0)}
TIES = {"sprung_mass": ("unsprung_mass", 10.0), "tyre_stiffness": ("spring_stiffness", 12.0)}
BUMP = roads.HalfSineBump(0.1, 1.0)
SPEED = 50 / 18


def batched(seed: int = 1):
    bump = Bump(BUMP, t_end=2.0, speed=SPEED)
    objs = [Objective("RC", "heave_acc", bump),
            Objective("RH", {"travel": 1.0, "tyre_defl": 1.0}, bump)]
    return optimise_passive(car_model(presets.get("study002").params), VARS, objs, ties=TIES,
                            pop_size=100, generations=100, seed=seed, progress=False)


def elementwise(generations: int, seed: int = 1):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import ElementwiseProblem
    from pymoo.optimize import minimize

    car = presets.get("study002").params
    t = time_vector(2.0, 1e-3)
    road = BUMP.height(SPEED * t)
    u = np.vstack([road, np.zeros_like(road)])
    names = list(VARS)

    class P(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=3, n_obj=2, xl=np.array([VARS[v][0] for v in names]),
                             xu=np.array([VARS[v][1] for v in names]))

        def _evaluate(self, x, out, *args, **kwargs):
            p = dataclasses.replace(car, unsprung_mass=x[0], sprung_mass=10 * x[0],
                                    spring_stiffness=x[1], tyre_stiffness=12 * x[1],
                                    damping=x[2])
            sys = quarter_car(p)
            y = control.forced_response(sys, t, u).outputs
            acc = y[sys.output_labels.index("heave_acc")]
            rel = y[sys.output_labels.index("travel")] + y[sys.output_labels.index("tyre_defl")]
            out["F"] = [np.sqrt(np.trapezoid(acc**2, t) / 2.0),
                        np.sqrt(np.trapezoid(rel**2, t) / 2.0)]

    t0 = time.perf_counter()
    res = minimize(P(), NSGA2(pop_size=100), ("n_gen", generations), seed=seed, verbose=False)
    return time.perf_counter() - t0, res.algorithm.evaluator.n_eval


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--loop-gens", type=int, default=3)
    args = ap.parse_args()
    batched(seed=0)  # warm-up (imports, first-touch memory)
    t0 = time.perf_counter()
    res = batched()
    wall = time.perf_counter() - t0
    print(f"suspctl batched exact RMS : {res.evaluations} evaluations in {wall:.2f} s "
          f"({res.evaluations / wall:,.0f} evaluations/s), front of {len(res.F)}")
    t_loop, n_loop = elementwise(args.loop_gens)
    per_eval = t_loop / n_loop
    print(f"elementwise forced_response: {n_loop} evaluations in {t_loop:.2f} s "
          f"({1 / per_eval:,.0f} evaluations/s) -> 100 generations ~ {per_eval * 1e4:.0f} s")
    print(f"ratio (evaluations/s): x{(res.evaluations / wall) * per_eval:.0f}")


if __name__ == "__main__":
    main()
