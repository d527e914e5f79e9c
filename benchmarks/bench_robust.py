"""Samples per second of a Monte Carlo robustness analysis: in-process, 1 and 2 Dask workers.

The run: study 002's quarter car with an ideal skyhook (c_sky = 2000 N·s/m), sprung
mass from curb to gross (+112.5 kg), tyre stiffness ±10 %, damping ±15 % and speed
10-30 m/s; per sample the closed loop is built (batched), its poles checked and the
RMS body acceleration (plain and ISO 2631 Wk), travel, tyre-load ratio and force on
an ISO 8608 class C road computed by the Lyapunov route.

Targets (issue 14): 100 000 samples in < 10 s on this 2-core machine; 2 workers >= 1.6x
one worker; memory bounded by the chunk size (the traced peak grows with N only by the
per-sample results, ~15 floats per sample).  Cluster start-up is not timed; each
configuration is warmed up once (imports on the workers) before the timed run, and
results are checked identical to the in-process run.  CPU seconds are printed next
to wall time: on a shared machine the wall-clock rates measure the share of the cores
this run got, the samples per CPU-second what the code costs.

Run:  PYTHONPATH=src python3 benchmarks/bench_robust.py [--samples 100000] [--chunk 4096]
"""

from __future__ import annotations

import argparse
import os
import time
import tracemalloc

import numpy as np

from suspctl import presets
from suspctl.design import skyhook_design
from suspctl.plants import plant
from suspctl.robustness import Analysis, analyse
from suspctl.uncertain import Range, UncertainCar


def setup():
    q = presets.get("study002").params
    car = UncertainCar(q, [Range("sprung_mass", q.sprung_mass, q.sprung_mass + 112.5),
                           Range.tolerance("tyre_stiffness", 0.10),
                           Range.tolerance("damping", 0.15), Range("speed", 10.0, 30.0)])
    return skyhook_design(plant(q), {"force": 2000.0}), car, Analysis(groups=("rms",))


def timed(design, car, analysis, n, chunk, executor=None):
    t0 = time.perf_counter()
    res = analyse(design, car, n, "random", seed=1, chunk_size=chunk, analysis=analysis,
                  executor=executor, progress=False)
    return time.perf_counter() - t0, res


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--chunk", type=int, default=4096)
    args = ap.parse_args()
    design, car, analysis = setup()
    n, chunk = args.samples, args.chunk
    print(f"cores: {os.cpu_count()}, load average {os.getloadavg()[0]:.1f} (shared machine)")
    timed(design, car, analysis, chunk, chunk)  # warm-up
    c0 = time.process_time()
    t_in, ref = timed(design, car, analysis, n, chunk)
    cpu_in = time.process_time() - c0
    print(f"in-process : {n} samples in {t_in:6.2f} s = {n / t_in:9.0f} samples/s "
          f"(CPU {cpu_in:.2f} s: {n / cpu_in:.0f} samples per CPU-second)")
    # memory: traced peak for N and 4N samples at the same chunk size
    peaks = {}
    for m in (n // 4, n):
        tracemalloc.start()
        timed(design, car, analysis, m, chunk)
        peaks[m] = tracemalloc.get_traced_memory()[1] / 1e6
        tracemalloc.stop()
    per_sample = (peaks[n] - peaks[n // 4]) / (n - n // 4) * 1e6
    print(f"memory     : traced peak {peaks[n // 4]:.1f} MB at N = {n // 4}, {peaks[n]:.1f} MB "
          f"at N = {n}: {per_sample:.0f} B per extra sample (results only), chunk {chunk}")
    from distributed import Client, LocalCluster

    rates = {}
    for workers in (1, 2):
        with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                          host="127.0.0.1", dashboard_address=None) as cluster, \
                Client(cluster, set_as_default=False) as client:
            client.wait_for_workers(workers, timeout=60)
            timed(design, car, analysis, workers * chunk, chunk, client)  # warm-up
            cpu0 = sum(client.run(time.process_time).values())
            t, res = timed(design, car, analysis, n, chunk, client)
            cpu = sum(client.run(time.process_time).values()) - cpu0
            same = all(np.array_equal(res.metrics[k], ref.metrics[k], equal_nan=True)
                       for k in ref.metrics)
            rates[workers] = n / t
            print(f"{workers} worker{'s' if workers > 1 else ' '}  : {n} samples in {t:6.2f} s = "
                  f"{n / t:9.0f} samples/s (workers' CPU {cpu:.2f} s: {n / cpu:.0f} samples "
                  f"per CPU-second; identical to in-process: {same})")
    print(f"speed-up 2 workers / 1 worker: {rates[2] / rates[1]:.2f}x (target >= 1.6x); "
          f"100 000 samples in-process: {100_000 / (n / t_in):.1f} s (target < 10 s)")


if __name__ == "__main__":
    main()
