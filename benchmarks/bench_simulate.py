"""Per-design simulation time: suspctl.simulate_batch against a loop of
control.forced_response, in the same run, and the streaming-metrics path.

    python benchmarks/bench_simulate.py                 # N = 1000, 5 s at 1 ms
    python benchmarks/bench_simulate.py --n 200 --loop 20 --stream-n 2000
    python benchmarks/bench_simulate.py --only stream   # N = 10 000 full cars, reduce=

Every variant computes every output of every design (and, as a second figure, only the
three outputs an optimiser typically reads): with the numba kernel and with pure numpy,
into fresh memory and into a reused ``out=`` buffer.  The machine is shared, so the
rounds are interleaved (loop, then each batch variant, ``--rounds`` times); the ratio is
the best loop time over the best batch time, and the spread is the range of the
per-round ratios; the same ratio of CPU times (process_time, less sensitive to
other engineers' jobs taking the cores) is printed beside it.  The forced_response loop is timed on ``--loop`` designs and reported
per design.  Memory: the bytes the call itself allocates at its peak (tracemalloc,
numpy's allocations included) and the process's peak resident set.

BLAS runs single-threaded (``OPENBLAS_NUM_THREADS=1`` unless already set): on this
shared 2-core machine a multi-threaded OpenBLAS made small-matrix work (``expm``,
``forced_response`` itself) up to 40x slower under load, which would distort both
sides of every ratio.

The streaming figure (``stream``) runs in a fresh process per path so that each peak
resident set is its own: RMS and peak of three outputs of N = 10 000 full cars with
``reduce=``, against the unreduced path (outputs of the three, then
``analysis.metrics.rms``/``peak``); both per design, and their largest difference.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import control
import numpy as np

from suspctl import presets, roads
from suspctl.plants import plant_batch
from suspctl.sim import simulate_batch, time_vector

CASES = {
    "quarter": ("study002", "damping", ["heave_acc", "travel", "tyre_force"]),
    "full": ("study001", "fl.damping", ["heave_acc", "travel_fl", "seat_acc"]),
    # the studies' own workload (issue 24 section 3): the full car with seat (study 000's,
    # 45 outputs) on an ISO 8608 class B road under all four wheels (left and right tracks
    # their own, rear wheels delayed by the wheelbase), as the comparison simulates it;
    # the designs differ in every corner's damping
    "road4": ("study000", "fl.damping", ["heave_acc", "travel_fl", "seat_acc"]),
}


def _setup(case, n):
    name, field, subset = CASES[case]
    car = presets.get(name).params
    obj = car
    for part in field.split("."):
        obj = getattr(obj, part)
    t = time_vector(5.0, 1e-3)
    if case == "road4":
        scale = np.linspace(0.5, 1.5, n)
        fields = {}
        for c in car.corners:
            obj = car
            for part in f"{c}.damping".split("."):
                obj = getattr(obj, part)
            fields[f"{c}.damping"] = float(obj) * scale
        batch = plant_batch(car, fields=fields)
        sig = roads.road_inputs([i for i in batch.inputs if i.startswith("road")], t,
                                roads.ISO8608("B", seed=7, fade_in=5.0), speed=20.0,
                                wheelbase=car.wheelbase,
                                right=roads.ISO8608("B", seed=8, fade_in=5.0))
        u = np.zeros((len(batch.inputs), t.size))
        for k, name in enumerate(batch.inputs):
            if name in sig:
                u[k] = sig[name]
        return batch, t, u, subset
    batch = plant_batch(car, fields={field: float(obj) * np.linspace(0.5, 1.5, n)})
    u = np.zeros((len(batch.inputs), t.size))
    u[0] = roads.HalfSineBump(0.05, 1.0, at=5.0).height(10.0 * t)  # 50 mm bump at 10 m/s
    return batch, t, u, subset


def _timed(fn):
    """(wall, CPU) seconds of one call."""
    t0, c0 = time.perf_counter(), time.process_time()
    fn()
    return time.perf_counter() - t0, time.process_time() - c0


def _peak_alloc(fn) -> float:
    tracemalloc.start()
    fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


# issue 13 section 1: (case, variant without the engine, least ratio asked for)
TARGETS = [("quarter", "all outputs out=", 100), ("quarter", "all outputs", 100),
           ("full", "all outputs out=", 50), ("full", "all outputs", 50),
           ("full", "3 outputs out=", 100), ("full", "3 outputs", 100),
           ("road4", "all outputs out=", 50), ("road4", "all outputs", 50)]


def run(case, n, n_loop, rounds, engines):
    """Time one case; returns {variant: (best ratio, least and largest per-round ratio,
    CPU-time ratio)} and prints the table."""
    batch, t, u, subset = _setup(case, n)
    systems = [batch.system(k) for k in range(n_loop)]
    p = len(batch.outputs)
    bufs = {"all": np.empty((n, p, t.size)), "3": np.empty((n, len(subset), t.size))}
    for b in bufs.values():
        b.fill(0.0)  # touch the pages once: out= then measures reuse
    variants = {}
    for eng in engines:
        variants[f"{eng} all outputs"] = lambda e=eng: simulate_batch(batch, t, u, engine=e)
        variants[f"{eng} all outputs out="] = lambda e=eng: simulate_batch(
            batch, t, u, engine=e, out=bufs["all"])
        variants[f"{eng} 3 outputs"] = lambda e=eng: simulate_batch(batch, t, u, engine=e,
                                                                   outputs=subset)
        variants[f"{eng} 3 outputs out="] = lambda e=eng: simulate_batch(
            batch, t, u, engine=e, outputs=subset, out=bufs["3"])

    def loop():
        for s in systems:
            control.forced_response(s, t, u)

    # exactness on the timed problem, every output, against forced_response
    ref = np.stack([control.forced_response(s, t, u).outputs for s in systems[:5]])
    for eng in engines:
        y = simulate_batch(batch, t, u, engine=eng).outputs[:5]
        scale = np.maximum(np.abs(ref).max(axis=-1, keepdims=True), 1e-300)
        err = np.where(np.abs(ref).max(axis=-1, keepdims=True) < 1e-14, np.abs(y - ref),
                       np.abs(y - ref) / scale).max()
        print(f"{case}: {eng} max relative error vs forced_response (5 designs, every "
              f"output) {err:.1e}")
    for fn in variants.values():  # warm-up: compile, caches
        fn()
    loop_t, var_t, loop_c, var_c = [], {k: [] for k in variants}, [], {k: [] for k in variants}
    for _ in range(rounds):
        w, c = _timed(loop)
        loop_t.append(w / n_loop)
        loop_c.append(c / n_loop)
        for k, fn in variants.items():
            w, c = _timed(fn)
            var_t[k].append(w / n)
            var_c[k].append(c / n)
    print(f"{case}: states {batch.nstates} outputs {p} N {n} T {t.size}; forced_response "
          f"{1e3 * min(loop_t):.3f} ms/design (rounds {', '.join(f'{1e3 * x:.2f}' for x in loop_t)}"
          f"; CPU {1e3 * min(loop_c):.3f})")
    summary = {}
    for k, ts in var_t.items():
        ratios = [lt / bt for lt, bt in zip(loop_t, ts)]
        summary[k] = (min(loop_t) / min(ts), min(ratios), max(ratios), min(loop_c) / min(var_c[k]))
        print(f"  {k:26s} {1e3 * min(ts):7.3f} ms/design  x{min(loop_t) / min(ts):6.1f} "
              f"(per-round x{min(ratios):.0f}-{max(ratios):.0f}) | CPU time "
              f"{1e3 * min(var_c[k]):.3f} ms, x{min(loop_c) / min(var_c[k]):.1f}")
    for k in (f"{engines[0]} all outputs", f"{engines[0]} all outputs out="):
        print(f"  peak allocated by '{k}': {_peak_alloc(variants[k]):.0f} MB "
              f"(output array {bufs['all'].nbytes / 2**20:.0f} MB)")
    return summary


def _load() -> str:
    return "load average " + ", ".join(f"{x:.2f}" for x in os.getloadavg()) + " (2 cores)"


def _peak_rss_mb() -> float:
    """Peak resident set of this process [MB]: VmHWM (reset by exec, unlike
    ru_maxrss, which a child started from a large parent inherits)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def stream(n, path):
    """One streaming measurement in this process: prints a JSON line."""
    from suspctl.analysis.metrics import peak, rms
    from suspctl.streaming import Peak, Rms

    batch, t, u, subset = _setup("full", n)
    base = _peak_rss_mb()
    t0 = time.perf_counter()
    if path == "reduce":
        res = simulate_batch(batch, t, u, reduce=[Rms(o) for o in subset] + [Peak(o) for o in subset])
        vals = np.column_stack([res[f"rms_{o}"] for o in subset] + [res[f"peak_{o}"] for o in subset])
    else:
        y = simulate_batch(batch, t, u, outputs=subset).outputs
        vals = np.column_stack([rms(t, y[:, k]) for k in range(len(subset))]
                               + [peak(t, y[:, k])[0] for k in range(len(subset))])
    dt = time.perf_counter() - t0
    np.save(_stream_file(path), vals)
    print(json.dumps({"path": path, "ms_per_design": 1e3 * dt / n, "base_mb": base,
                      "peak_mb": _peak_rss_mb()}))


def _stream_file(path: str) -> str:
    """Where a streaming child leaves its metrics for the parent to compare."""
    import tempfile

    return str(Path(tempfile.gettempdir()) / f"suspctl_bench_stream_{path}.npy")


def run_stream(n, rounds):
    res = {"reduce": [], "unreduced": []}
    for _ in range(rounds):
        for path in ("reduce", "unreduced"):
            cp = subprocess.run([sys.executable, __file__, "--stream-child", path, "--stream-n",
                                 str(n)], capture_output=True, text=True, check=True)
            res[path].append(json.loads(cp.stdout.strip().splitlines()[-1]))
    a, b = np.load(_stream_file("reduce")), np.load(_stream_file("unreduced"))
    rel = np.abs(a - b).max() / np.abs(b).max()
    print(f"stream: full car N {n}, 5 s at 1 ms, RMS + peak of 3 outputs")
    for path, rs in res.items():
        ms = [r["ms_per_design"] for r in rs]
        print(f"  {path:9s} {min(ms):6.3f} ms/design (rounds {', '.join(f'{x:.3f}' for x in ms)}) "
              f"peak resident {max(r['peak_mb'] for r in rs):.0f} MB (after imports and "
              f"building the batch {max(r['base_mb'] for r in rs):.0f} MB)")
    print(f"  reduce vs unreduced: max difference / max value {rel:.1e}; per-design time "
          f"ratio unreduced/reduce x{min(r['ms_per_design'] for r in res['unreduced']) / min(r['ms_per_design'] for r in res['reduce']):.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="designs in the batch")
    ap.add_argument("--loop", type=int, default=50, help="designs timed in the loop")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--engines", default="numba,numpy")
    ap.add_argument("--only", choices=["quarter", "full", "road4", "stream"], action="append")
    ap.add_argument("--stream-n", type=int, default=10000)
    ap.add_argument("--stream-child", choices=["reduce", "unreduced"], help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.stream_child:
        stream(args.stream_n, args.stream_child)
        return
    todo = args.only or ["quarter", "full", "road4", "stream"]
    print(f"start: {_load()}")
    if "stream" in todo:
        run_stream(args.stream_n, args.rounds)
    engines = args.engines.split(",")
    summary = {}
    for case in ("quarter", "full", "road4"):
        if case in todo:
            summary[case] = run(case, args.n, args.loop, args.rounds, engines)
    print(f"end: {_load()}")
    if summary:
        print(f"issue 13 section 1 and issue 24 section 3 (road4: every road input), N {args.n}, 5 s at 1 ms, best of {args.rounds} against the "
              "forced_response loop of the same run (per-round range; CPU-time ratio):")
    for case, variant, target in TARGETS:
        for eng in engines:
            if case in summary:
                best, lo, hi, cpu = summary[case][f"{eng} {variant}"]
                print(f"  {case:7s} {eng:5s} {variant:17s} x{best:6.1f} (x{lo:.0f}-{hi:.0f}; CPU "
                      f"x{cpu:.0f})  target >= {target}x: {'met' if best >= target else 'NOT met'}")
    print(f"peak resident memory of this process {_peak_rss_mb():.0f} MB")


if __name__ == "__main__":
    main()
