"""H-infinity on problems the studies never meet (issue 19, section 2), each figure
with the command that prints it:

* MATLAB's "Robust Control of an Active Suspension" benchmark through suspctl's API
  (:func:`suspctl.design.active_suspension_benchmark`) at beta = 0.01, 0.5, 0.99:
  the LMI's γ, the achieved norm, the two-Riccati optimum and the solver attempts;
* ``robust.worst_norm`` of a robust state feedback (quarter car 973/114 kg, vertices
  800 and 1300 kg) over 41 masses, on displacement and velocity-form plants;
* :func:`suspctl.design.hinf_limited` on a mid-size SUV full car (2100 kg, not a
  preset) in both road forms, with seat and absorber, and for a left-side bump.

    python benchmarks/bench_any_car_hinf.py [--skip-suv]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from suspctl import robust
from suspctl.design import (
    active_suspension_benchmark,
    hinf_limited,
    hinf_output_feedback,
    hinf_state_feedback,
)
from suspctl.design.hinf.checks import riccati_gamma_output
from suspctl.model import car_model
from suspctl.params import QuarterCar

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from test_any_car_hinf import suv


def matlab_benchmark() -> None:
    print("MATLAB active-suspension benchmark (hinf_output_feedback)")
    for beta in (0.01, 0.5, 0.99):
        problem = active_suspension_benchmark(beta)
        t0 = time.perf_counter()
        d = hinf_output_feedback(**problem.kwargs())
        wall = time.perf_counter() - t0
        ric = riccati_gamma_output(problem.generalised())
        print(f"  beta {beta:4.2f}: gamma LMI {d.gamma_lmi:.5f}, achieved "
              f"{d.gamma_achieved:.5f}, two-Riccati {ric:.5f}, {wall:.1f} s")
        print("    first pass: " + d.info["solver_attempts"][0])


def worst_norm_grid() -> None:
    print("robust.worst_norm, quarter car 973/114 kg, vertices 800/1300 kg, 41 masses")
    m = car_model(QuarterCar(sprung_mass=973.0, unsprung_mass=114.0, spring_stiffness=42e3,
                             damping=3e3, tyre_stiffness=380e3))
    vertices = [m.replace(sprung_mass=x).plant for x in (800.0, 1300.0)]
    d = hinf_state_feedback(vertices, ["road"], {"heave_acc": 1.0, "force": 1e-3})
    print(f"  bound {d.gamma_lmi:.5f}, vertices {d.vertex_gammas[0]:.5f} / "
          f"{d.vertex_gammas[1]:.5f}, largest gain {np.abs(d.gains['K']).max():.3g}")
    for road in ("displacement", "velocity"):
        grid = [m.with_road(road).replace(sprung_mass=x).plant
                for x in np.linspace(800.0, 1300.0, 41)]
        print(f"  {road:12s} plants: worst over 41 masses {robust.worst_norm(d, grid):.5f}")


def suv_limited() -> None:
    print("hinf_limited on the SUV (stroke 0.08 m, force 2500 N, tyre-load ratio 1)")
    cases = [("full car, displacement form", suv(), "displacement", None),
             ("full car, velocity form", suv(), "velocity", None),
             ("with seat and absorber, velocity", suv(True, True), "velocity", None),
             ("left-side bump, velocity form", suv(), "velocity", ["road_vel_fl",
                                                                    "road_vel_rl"])]
    for label, params, road, dist in cases:
        t0 = time.perf_counter()
        d = hinf_limited(car_model(params, road=road), stroke=0.08, force_max=2500.0,
                         disturbances=dist)
        worst = max(p["worst_case"] / p["limit"] for p in d.peaks.values())
        print(f"  {label}: gamma bound {d.gamma_lmi:.5f}, achieved {d.gamma_achieved:.5f}; "
              f"E {d.info['energy']:.4g} of E_max {d.info['energy_max']:.4g} m²/s; "
              f"worst peak/limit {worst:.3f}; {time.perf_counter() - t0:.0f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--skip-suv", action="store_true", help="skip the (slow) SUV designs")
    args = ap.parse_args()
    matlab_benchmark()
    worst_norm_grid()
    if not args.skip_suv:
        suv_limited()


if __name__ == "__main__":
    main()
