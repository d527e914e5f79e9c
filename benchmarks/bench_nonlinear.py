"""Per-design time of the nonlinear car: suspctl.nonlinear.simulate_batch against
scipy.integrate.solve_ivp (event-located switching) per design, in the same run.

    python benchmarks/bench_nonlinear.py             # N = 1000, 5 s at 1 ms
    python benchmarks/bench_nonlinear.py --n 200 --loop 2

N quarter cars (study 002, spring and damper spread 0.7-1.3x) over a 0.1 m, 1 m
half-sine bump at 36 km/h with tyre lift-off and 50 mm compression / 80 mm rebound
stops: every car leaves the road and hits its bump stop.  The batch computes every
output of every car; solve_ivp (RK45, rtol 1e-8, atol 1e-10, terminal events at each
switch, whole horizon) is timed on ``--loop`` cars and reported per car.  The batch is
run once untimed first.  The peaks of the cars timed with solve_ivp are compared with
the batch's, so the ratio is of two runs that agree.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from suspctl import presets, roads
from suspctl.nonlinear import Limits, Stop, reference_simulate, simulate_batch
from suspctl.plants.batch import mechanics_batch
from suspctl.sim import time_vector

BUMP = roads.HalfSineBump(0.1, 1.0, at=0.5)
SPEED = roads.kmh(36)


def limits_for(car) -> Limits:
    return Limits(lift_off=True,
                  compression_stop=Stop(0.05, 10 * car.spring_stiffness),
                  rebound_stop=Stop(0.08, 10 * car.spring_stiffness))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=1000)
    ap.add_argument("--loop", type=int, default=3, help="cars integrated by solve_ivp")
    ap.add_argument("--duration", type=float, default=5.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    args = ap.parse_args(argv)
    base = presets.get("study002").params
    rng = np.random.default_rng(0)
    scale = rng.uniform(0.7, 1.3, size=(args.n, 2))
    fields = {"spring_stiffness": base.spring_stiffness * scale[:, 0],
              "damping": base.damping * scale[:, 1]}
    cars = [dataclasses.replace(base, spring_stiffness=k, damping=c)
            for k, c in zip(fields["spring_stiffness"], fields["damping"])]
    t = time_vector(args.duration, args.dt)
    lim = limits_for(base)

    def batch():  # the population as one batched model, as the GA builds it
        return simulate_batch(mechanics_batch(base, fields), BUMP, t, limits=lim, speed=SPEED)

    batch()
    t0 = time.perf_counter()
    res = batch()
    t_batch = time.perf_counter() - t0
    worst = 0.0
    t0 = time.perf_counter()
    refs = []
    for i in range(args.loop):
        refs.append(reference_simulate(cars[i], BUMP, t, limits=lim, speed=SPEED, rtol=1e-8,
                                       atol=1e-10, per_sample=False))
    t_ref = (time.perf_counter() - t0) / args.loop
    for i, ref in enumerate(refs):
        for name in ("heave_acc", "travel", "tyre_force_total"):
            a, b = np.abs(res[name][i]).max(), np.abs(ref[name]).max()
            worst = max(worst, abs(a - b) / b)
    airborne = np.mean([res.member(i).airborne_s() for i in range(min(args.n, 50))])
    contacts = np.mean([res.member(i).stop_contacts() for i in range(min(args.n, 50))])
    per_batch = t_batch / args.n
    print(f"{args.n} quarter cars, {args.duration:g} s at {args.dt * 1e3:g} ms, lift-off + stops "
          f"(first 50: mean airborne {airborne * 1e3:.1f} ms, {contacts:.1f} stop contacts)")
    print(f"  simulate_batch : {t_batch:8.3f} s total, {per_batch * 1e3:8.3f} ms per car")
    print(f"  solve_ivp      : {t_ref:8.3f} s per car (mean of {args.loop})")
    print(f"  ratio          : {t_ref / per_batch:8.0f} x faster per car (target >= 50 x)")
    print(f"  largest peak difference batch vs solve_ivp (heave_acc, travel, tyre force): "
          f"{100 * worst:.3f} %")


if __name__ == "__main__":
    main()
