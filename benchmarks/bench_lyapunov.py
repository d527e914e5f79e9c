"""Batched stationary covariance (suspctl.covariance.lyapunov_covariance) against a loop of
scipy.linalg.solve_continuous_lyapunov, per design, in the same run.

    python benchmarks/bench_lyapunov.py               # N = 10 000 full cars (16 states)
    python benchmarks/bench_lyapunov.py --n 2000 --rounds 5

Cases: the full car with seat (study001, 16 states, four road inputs), the quarter car
(4 states) and the pitch-plane half car in velocity form with the Padé wheelbase delay
(the GA's random-road objective, 14 states).  Designs sweep a damping over 0.05-5x
its nominal value.  Rounds are interleaved (loop, batch, loop, batch ...); the ratio is
best loop over best batch and the spread the range of per-round ratios.  Also printed:
the largest error relative to SciPy (per design, relative to that design's largest
entry) and the bytes the batched call allocates at its peak (tracemalloc).
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # see bench_simulate: shared machine

import numpy as np
import scipy.linalg

from suspctl import presets
from suspctl.covariance import delay_rear_inputs, lyapunov_covariance
from suspctl.plants import plant_batch


def _case(case, n):
    if case == "full car + seat":
        car = presets.get("study001").params
        b = plant_batch(car, fields={"fl.damping": car.fl.damping * np.linspace(0.05, 5, n)})
        return b.A, b.B[:, :, :4], np.eye(4)
    if case == "quarter car":
        car = presets.get("study002").params
        b = plant_batch(car, fields={"damping": car.damping * np.linspace(0.05, 5, n)})
        return b.A, b.B[:, :, :1], np.eye(1)
    car = presets.get("study003").params
    b = plant_batch(car, "velocity", fields={"front.damping": car.front.damping
                                             * np.linspace(0.05, 5, n)})
    d = delay_rear_inputs(b, ["road_vel_rear"], car.wheelbase / 20.0, 6)
    return d.A, d.B[:, :, :1], np.eye(1)


def run(case, n, rounds):
    A, B, W = _case(case, n)
    Q = B @ W @ np.swapaxes(B, -1, -2)

    def loop():
        return np.stack([scipy.linalg.solve_continuous_lyapunov(A[i], -Q[i]) for i in range(n)])

    def batch():
        return lyapunov_covariance(A, B, W)

    ref, P = loop(), batch()
    err = (np.abs(P - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))).max()
    tl, tb = [], []
    for _ in range(rounds):
        t0 = time.perf_counter()
        loop()
        tl.append((time.perf_counter() - t0) / n)
        t0 = time.perf_counter()
        batch()
        tb.append((time.perf_counter() - t0) / n)
    tracemalloc.start()
    batch()
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    ratios = [a / b for a, b in zip(tl, tb)]
    print(f"{case:28s} n={A.shape[1]:2d} N={n}: scipy loop {1e6 * min(tl):6.1f} us/design | "
          f"batched {1e6 * min(tb):6.1f} us/design  x{min(tl) / min(tb):5.2f} (per-round "
          f"x{min(ratios):.2f}-{max(ratios):.2f}) | max rel err {err:.1e} | peak allocated "
          f"{peak:.0f} MB")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    for case in ("full car + seat", "quarter car", "half car + Padé delay"):
        run(case, args.n, args.rounds)


if __name__ == "__main__":
    main()
