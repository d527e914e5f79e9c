"""Nominal, robust (polytopic) and load-scheduled H-infinity state feedback of study
002's quarter car over a sprung-mass range, each with its certified bound and its
worst achieved norm on a dense grid.

    python benchmarks/bench_robust_hinf.py [--points 81]

Range: the seed's 210 kg per corner is taken as the nominal (driver aboard); curb
(empty, -10 %, 189 kg) to gross (+30 %, 273 kg): a passenger car's gross vehicle mass
is about 1.35-1.45 times its curb mass, and almost all of the payload is sprung, so
the sprung mass spans about 1.44x.  The scheduled gain is affine in theta =
1/sprung_mass; "relative" minimises its worst ratio to each load's own optimum,
"worst" its worst-case bound.  Performance: z = [heave_acc; 1e-3 force] per unit
road velocity (the benchmarks' standard channel).  The plant is affine in
theta = 1/sprung_mass, so the robust and the scheduled certificates hold for every
mass in the range; the dense grid checks them.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np

from suspctl import presets
from suspctl.design import hinf_scheduled, hinf_state_feedback, invariant_point_bound
from suspctl.plants import plant
from suspctl.robust import norms_over

RANGE = (-0.10, +0.30)  # relative sprung-mass range, curb to gross
PERF = {"heave_acc": 1.0, "force": 1e-3}
DIST = ["road_vel"]


def quarter_at(params, mass):
    return plant(dataclasses.replace(params, sprung_mass=float(mass)), road="velocity")


def run(points: int = 81):
    q = presets.get("study002").params
    lo, hi = ((1 + r) * q.sprung_mass for r in RANGE)
    masses = np.linspace(lo, hi, points)
    grid = [quarter_at(q, m) for m in masses]
    t0 = time.perf_counter()
    optimum = np.array([hinf_state_feedback(p, DIST, PERF).gamma_achieved for p in grid])
    t_opt = time.perf_counter() - t0
    ends = [quarter_at(q, hi), quarter_at(q, lo)]  # increasing theta = 1/mass
    rows = []
    t0 = time.perf_counter()
    nominal = hinf_state_feedback(quarter_at(q, q.sprung_mass), DIST, PERF, name="hinf_nominal")
    rows.append(("nominal (210 kg)", float("nan"), norms_over(nominal, grid),
                 time.perf_counter() - t0))
    t0 = time.perf_counter()
    robust = hinf_state_feedback(ends, DIST, PERF, name="hinf_robust")
    rows.append(("robust (polytope)", robust.gamma_lmi, norms_over(robust, grid),
                 time.perf_counter() - t0))
    t0 = time.perf_counter()
    sched = hinf_scheduled(ends, [1 / hi, 1 / lo], DIST, PERF)
    rows.append(("scheduled, relative", sched.gamma_lmi, sched.norms_at(grid, 1 / masses),
                 time.perf_counter() - t0))
    t0 = time.perf_counter()
    worst = hinf_scheduled(ends, [1 / hi, 1 / lo], DIST, PERF, objective="worst")
    rows.append(("scheduled, worst", worst.gamma_lmi, worst.norms_at(grid, 1 / masses),
                 time.perf_counter() - t0))
    print(f"study002 quarter car, sprung mass {lo:.0f}-{hi:.0f} kg ({RANGE[0]:+.0%} to "
          f"{RANGE[1]:+.0%} of {q.sprung_mass:g} kg), z = [heave_acc; 1e-3 force] / road_vel, "
          f"{points}-point grid")
    print(f"pointwise optimum over the range: {optimum.min():.5g} (gross) to "
          f"{optimum.max():.5g} (curb) ({t_opt:.1f} s for {points} designs); no controller "
          f"beats the invariant point at curb mass, "
          f"{invariant_point_bound(dataclasses.replace(q, sprung_mass=lo))['bound']:.5g}, "
          "so the worst case sits at the light end of the range by physics")
    head = (f"{'design':<20}{'certified':>11}{'worst on grid':>15}{'at m_s kg':>11}"
            f"{'worst/opt.':>12}{'time s':>8}")
    print(head)
    print("-" * len(head))
    print("(worst/opt.: the largest ratio, over the grid, of the design's norm to that "
          "mass's own optimal gamma)")
    for label, bound, norms, dt in rows:
        k = int(np.argmax(norms))
        cert = "-" if np.isnan(bound) else f"{bound:.5g}"
        print(f"{label:<20}{cert:>11}{norms.max():>15.5g}{masses[k]:>11.1f}"
              f"{np.max(norms / optimum):>12.5f}{dt:>8.2f}")
        if not np.isnan(bound) and norms.max() > bound * (1 + 1e-6):
            print(f"    !! worst achieved {norms.max():.6g} exceeds the certified bound")
    return rows


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=81, help="masses in the dense grid")
    run(ap.parse_args().points)
