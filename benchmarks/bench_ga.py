"""Study 002's Pareto run (NSGA-II, population 100, 100 generations): suspctl's batched
exact-RMS evaluation against the same problem as a pymoo *elementwise* problem that
simulates each design with control.forced_response, in the same run.

    python benchmarks/bench_ga.py             # the forced_response run: 3 generations,
    python benchmarks/bench_ga.py --loop-gens 5   # extrapolated to 100

Objectives: RMS body acceleration and RMS body-minus-road displacement over 0-2 s
after the thesis' bump (0.1 m half-sine, 1 m long, 10 km/h); variables m2, k1, c1 with
m1 = 10 m2 and k2 = 12 k1: the problem of ``suspctl.design.study002_ga()``, the one
designs/study002.py runs.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import control
import numpy as np

from suspctl.design import study002_ga
from suspctl.plants import quarter_car
from suspctl.sim import time_vector

PROBLEM = study002_ga()


def batched(seed: int = 1):
    return PROBLEM.optimise(pop_size=100, generations=100, seed=seed, progress=False)


def elementwise(generations: int, seed: int = 1):
    """The same problem, each design simulated by control.forced_response."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import ElementwiseProblem
    from pymoo.optimize import minimize

    car, names, ties = PROBLEM.template, list(PROBLEM.variables), PROBLEM.ties
    bump = PROBLEM.objectives[0].road
    t_end = bump.t_end
    t = time_vector(t_end, 1e-3)
    road = bump.profile.height(bump.speed * t)
    u = np.vstack([road, np.zeros_like(road)])
    outputs = [o.output for o in PROBLEM.objectives]  # "heave_acc", {"travel": 1, ...}

    class P(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=len(names), n_obj=len(outputs),
                             xl=np.array([PROBLEM.variables[v][0] for v in names]),
                             xu=np.array([PROBLEM.variables[v][1] for v in names]))

        def _evaluate(self, x, out, *args, **kwargs):
            fields = dict(zip(names, x))
            fields.update({f: factor * fields[v] for f, (v, factor) in ties.items()})
            sys = quarter_car(dataclasses.replace(car, **fields))
            y = control.forced_response(sys, t, u).outputs
            rows = []
            for o in outputs:
                combo = {o: 1.0} if isinstance(o, str) else o
                rows.append(sum(w * y[sys.output_labels.index(n)] for n, w in combo.items()))
            out["F"] = [np.sqrt(np.trapezoid(r**2, t) / t_end) for r in rows]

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
