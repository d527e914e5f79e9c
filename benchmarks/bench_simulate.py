"""Per-design simulation time: suspctl.simulate_batch against a loop of
control.forced_response, in the same run.

    python benchmarks/bench_simulate.py            # N = 1000, 5 s at 1 ms
    python benchmarks/bench_simulate.py --n 200 --loop 50

Both compute every output of every design (and, as a second figure, only the three
outputs an optimiser typically reads).  The forced_response loop is timed on ``--loop``
designs and reported per design; the batch on all ``--n``.  Each is run once untimed
first (first-touch memory and caches), then timed as the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import resource
import time

import control
import numpy as np

from suspctl import presets, roads
from suspctl.plants import plant_batch
from suspctl.sim import simulate_batch, time_vector


def _best(fn, repeat):
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def run(name, field, n, n_loop, repeat, subset):
    car = presets.get(name).params
    base = eval(f"car.{field}")  # noqa: S307 - attribute path from this script only
    values = base * np.linspace(0.5, 1.5, n)
    batch = plant_batch(car, fields={field: values})
    t = time_vector(5.0, 1e-3)
    u = np.zeros((len(batch.inputs), t.size))
    u[0] = roads.HalfSineBump(0.05, 1.0, at=5.0).height(10.0 * t)  # 50 mm bump at 10 m/s
    systems = [batch.system(k) for k in range(n_loop)]

    def loop():
        for s in systems:
            control.forced_response(s, t, u)

    t_loop = _best(loop, max(1, repeat - 1)) / n_loop
    t_batch = _best(lambda: simulate_batch(batch, t, u), repeat) / n
    t_sub = _best(lambda: simulate_batch(batch, t, u, outputs=subset), repeat) / n
    print(f"{name:10s} states {batch.nstates:2d} outputs {len(batch.outputs):2d} "
          f"N {n}: forced_response {1e3 * t_loop:7.3f} ms/design | simulate_batch "
          f"{1e3 * t_batch:6.3f} ms/design (x{t_loop / t_batch:5.1f}) | "
          f"{len(subset)} outputs {1e3 * t_sub:6.3f} ms/design (x{t_loop / t_sub:5.1f})")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="designs in the batch")
    ap.add_argument("--loop", type=int, default=100, help="designs timed in the loop")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    run("study002", "damping", args.n, args.loop, args.repeat,
        ["heave_acc", "travel", "tyre_force"])
    run("study001", "fl.damping", args.n, args.loop, args.repeat,
        ["heave_acc", "travel_fl", "seat_acc"])
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak resident memory {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
