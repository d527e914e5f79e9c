"""The ISO 8608 and Lyapunov checks with their figures (the tests assert the same).

    python benchmarks/check_random_road.py

1. PSD of generated class-C profiles (3 seeds, 3000 m each) against the class PSD,
   averaged per octave band over 0.05-2 cycles/m.
2. Stationary RMS of the pitch-plane half car (study 003, velocity form) on a class-C
   road at 20 m/s by the Lyapunov equation (Padé wheelbase delay) against a 200 s
   simulation on a generated profile.
"""

import itertools

import numpy as np
import scipy.signal

from suspctl import presets, roads
from suspctl.analysis import rms
from suspctl.covariance import iso8608_rms
from suspctl.plants import plant
from suspctl.sim import simulate, time_vector


def psd_check():
    dx = 0.1
    x = np.arange(0, 3000, dx)
    est = []
    for seed in range(3):
        n, G = scipy.signal.welch(roads.ISO8608("C", seed=seed).height(x), fs=1 / dx,
                                  nperseg=4096, detrend="linear")
        est.append(G)
    G = np.mean(est, axis=0)
    print("ISO 8608 class C: generated / standard PSD, octave averages")
    edges = 0.05 * 2.0 ** np.arange(0, 6)
    for lo, hi in itertools.pairwise(edges):
        sel = (n >= lo) & (n < hi)
        ratio = np.mean(G[sel] / roads.ISO8608("C").psd(n[sel]))
        print(f"  {lo:5.2f}-{hi:5.2f} cycles/m: {ratio:.3f}  ({100 * (ratio - 1):+.1f} %)")


def lyapunov_check():
    car = presets.get("study003").params
    sys = plant(car, road="velocity")
    v = 20.0
    closed = iso8608_rms(sys, "C", v, wheelbase=car.wheelbase)
    t = time_vector(200.0, 2e-3)
    res = simulate(sys, roads.ISO8608("C", seed=3, dn=0.005), t, speed=v, wheelbase=car.wheelbase)
    print("Lyapunov RMS against a 200 s simulation (class C, 20 m/s)")
    for out in ("travel_front", "travel_rear", "heave_acc", "pitch_acc", "heave_vel"):
        s = rms(t, res[out], (10.0, 200.0))
        print(f"  {out:<13} Lyapunov {closed[out]:.5g}  simulation {s:.5g}  "
              f"({100 * (s / closed[out] - 1):+.2f} %)")


if __name__ == "__main__":
    psd_check()
    lyapunov_check()
