"""Study 002's quarter car (passive) over a 0.1 m high, 1 m long half-sine bump at
36 km/h: linear, with tyre lift-off, and with lift-off plus a 50 mm compression stop --
each figure from suspctl.nonlinear.simulate (1 ms) and from solve_ivp with
event-located switching (rtol 1e-10), side by side.

    python benchmarks/check_nonlinear_bump.py
"""

from __future__ import annotations

import numpy as np

from suspctl import presets, roads
from suspctl.nonlinear import Limits, Stop, reference_simulate, simulate
from suspctl.plants import plant
from suspctl.sim import simulate as linear_simulate
from suspctl.sim import time_vector

BUMP = roads.HalfSineBump(0.1, 1.0)
SPEED = roads.kmh(36)


def figures(res) -> tuple:
    return (float(np.abs(res["heave_acc"]).max()), float(np.abs(res["travel"]).max()),
            res.airborne_s() if hasattr(res, "airborne_s") else 0.0)


def main():
    car = presets.get("study002").params
    t = time_vector(3.0, 1e-3)
    stop = Stop(0.05, 10 * car.spring_stiffness)
    cases = {"linear": Limits(), "lift-off only": Limits(lift_off=True),
             "lift-off + 50 mm compression stop": Limits(lift_off=True, compression_stop=stop)}
    lin = linear_simulate(plant(car), BUMP, t, speed=SPEED)
    print(f"study002 car {car}; bump 0.1 m x 1 m at 36 km/h; compression stop: 50 mm "
          f"clearance, {stop.stiffness:g} N/m (10 x k1), no damping")
    print(f"{'case':46s} {'peak body acc [m/s²]':>24s} {'peak |travel| [m]':>22s} "
          f"{'airborne [ms]':>18s}")
    la, lt, _ = figures(lin)
    print(f"{'linear suspctl.simulate':46s} {la:24.4f} {lt:22.5f} {'-':>18s}")
    for label, lim in cases.items():
        a = figures(simulate(car, BUMP, t, limits=lim, speed=SPEED))
        b = figures(reference_simulate(car, BUMP, t, limits=lim, speed=SPEED))
        print(f"{label + ' (1 ms)':46s} {a[0]:24.4f} {a[1]:22.5f} {a[2] * 1e3:18.2f}")
        print(f"{label + ' (solve_ivp)':46s} {b[0]:24.4f} {b[1]:22.5f} {b[2] * 1e3:18.2f}")
    fine = figures(simulate(car, BUMP, time_vector(3.0, 1e-4),
                            limits=cases["lift-off + 50 mm compression stop"], speed=SPEED))
    print(f"{'lift-off + stop (0.1 ms)':46s} {fine[0]:24.4f} {fine[1]:22.5f} {fine[2] * 1e3:18.2f}")


if __name__ == "__main__":
    main()
