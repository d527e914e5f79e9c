"""Per-step solve time of the preview MPC (suspctl.design.preview.mpc) against its targets, and
the same hard-force-limit problem through python-control's MPC.

    python benchmarks/bench_mpc.py                 # everything (about a minute)
    python benchmarks/bench_mpc.py --pc-steps 0    # skip python-control

Cars: the 002 quarter car (horizon 0.5 s at 10 ms) and the 001 full car (horizon
0.5 s at 20 ms, four actuators), each with 0.3 s of look-ahead preview, hard force
and force-rate limits and soft travel and tyre-load limits, over a 10 s ISO 8608 class
C road and a 50 mm × 2 m cosine bump at 15 m/s.  The solve time of a step is the wall
time of updating the bounds and solving (``MpcResponse.solve_times``); its median and
99th percentile over both roads are printed against the targets (quarter: < 0.5 ms,
< 2 ms; full car: < 2 ms, < 5 ms), in wall time and in the thread's CPU time (on a
shared machine the wall time also counts other processes).  Real-time set-up
(``REALTIME``): OSQP tolerance 1e-3, at most 200 iterations per step (more is a
recorded event, the previous plan's next move applied), soft limits at the first five
predicted steps and every fifth after.  The QP's matrices are fixed (factorised once
per run); each step updates only the bounds (``update_data_vec`` of the compiled
solver), warm-started from the last solution, termination checked at every iteration
(a step with no limit active stops after one).

python-control: ``control.optimal`` (the optimiser behind ``create_mpc_iosystem``: one
:class:`~control.optimal.OptimalControlProblem` solved by scipy ``minimize`` per step)
on the preview-augmented quarter car with hard force limits only, the same cost (stage
``zᵀQz + 2zᵀNF + FᵀRF`` and the Riccati terminal cost), at a few steps of the bump
where the limit is active.  Its horizon is shorter (``--pc-horizon``, default 0.1 s)
so that the bench runs in about a minute: the ratio per step is then a lower bound of
the ratio at 0.5 s.  Both first moves and both costs are printed, and a third solver
(cvxpy with Clarabel, interior point, on the states-as-variables form) gives the
reference the two are compared with.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from suspctl import presets
from suspctl.design.preview.mpc import MpcLimits, preview_mpc
from suspctl.model import car_model
from suspctl.roads import ISO8608, CosineBump
from suspctl.sim import discretise, time_vector

SPEED = 15.0
BUMP = CosineBump(0.05, 2.0, at=5.0)
ROUGH = ISO8608("C", seed=1, fade_in=5.0)
QW = {"heave_acc": 1.0, "travel": 1e3, "tyre_defl": 1e4}
FULL = ("fl", "fr", "rl", "rr")
FW = {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
      **{f"travel_{c}": 1e3 for c in FULL}, **{f"tyre_defl_{c}": 1e4 for c in FULL}}
TARGETS = {"quarter": (0.5e-3, 2e-3), "full": (2e-3, 5e-3)}
#: the real-time set-up: OSQP tolerance 1e-3, at most 200 iterations (a step that needs
#: more is an event: the previous plan's next move is applied), the soft limits at the
#: first five predicted steps and every fifth after (hard force and rate at every step)
REALTIME = {"eps": 1e-3, "soft_dense": 5, "soft_stride": 5, "max_iter": 200}


def cars():
    qc = car_model(presets.get("study002").params)
    fc = car_model(presets.get("study001").params)
    return {
        "quarter": (qc, QW, 0.01, MpcLimits(force=1500.0, force_rate=1e5, travel=0.04,
                                             tyre_load_ratio=0.9)),
        "full": (fc, FW, 0.02, MpcLimits(force=1500.0, force_rate=1e5, travel=0.04,
                                          tyre_load_ratio=0.9)),
    }


def solve_times(label, duration_rough=10.0):
    model, weights, dt, limits = cars()[label]
    mpc = preview_mpc(model, weights, 1e-6, dt, 0.5, limits, preview_time=0.3,
                      **REALTIME)
    kw = {"speed": SPEED}
    if label == "full":
        kw["wheelbase"] = model.params.wheelbase
    runs = {"rough": mpc.simulate(ROUGH, time_vector(duration_rough, dt), **kw),
            "bump": mpc.simulate(BUMP, time_vector(2.0, dt), **kw)}
    st = np.concatenate([r.solve_times for r in runs.values()])
    ct = np.concatenate([r.cpu_times for r in runs.values()])
    it = np.concatenate([r.iterations for r in runs.values()])
    events = sum(len(r.events) for r in runs.values())
    return mpc, st, ct, it, events


def python_control_comparison(steps: int, horizon: float):
    import control
    import control.optimal as opt
    import cvxpy as cp

    model, weights, dt, _ = cars()["quarter"]
    fmax = 1500.0
    mpc = preview_mpc(model, weights, 1e-6, dt, horizon, MpcLimits(force=fmax),
                      preview_time=min(horizon, 0.3), eps=1e-9, max_iter=100_000)
    pm, P = mpc.design.model, mpc.design.info["riccati"]
    Np = mpc.Np
    Q, R, N = pm.Q_aug, pm.R, pm.N_aug
    sysd = control.ss(pm.A_aug, pm.B_aug, np.eye(pm.A_aug.shape[0]), 0, dt)

    def stage(x, u):
        return float(x @ Q @ x + 2 * x @ N @ u + u @ R @ u)

    # python-control's discrete cost sums the stage cost at every time point, the
    # last one included (with a free last input): its terminal cost is P less what
    # that last stage adds at its optimum
    Pt = P - Q + N @ np.linalg.solve(R, N.T)
    ocp = opt.OptimalControlProblem(
        sysd, dt * np.arange(Np + 1), stage,
        [opt.input_range_constraint(sysd, [-fmax], [fmax])],
        terminal_cost=lambda x, u: float(x @ Pt @ x),
        minimize_options={"ftol": 1e-12, "maxiter": 2000})

    def cost(z, U):
        c = 0.0
        for u in U:
            c += stage(z, u)
            z = pm.A_aug @ z + pm.B_aug @ u
        return c + float(z @ P @ z)

    def reference(z0):  # cvxpy + Clarabel, states as variables: an independent route
        Z = cp.Variable((Np + 1, z0.size))
        U = cp.Variable((Np, 1))
        L = np.linalg.cholesky(np.block([[Q, N], [N.T, R]]) + 1e-12 * np.eye(z0.size + 1))
        obj = sum(cp.sum_squares(L.T @ cp.hstack([Z[j], U[j]])) for j in range(Np))
        Ls = np.linalg.cholesky(P + 1e-12 * np.eye(z0.size))
        obj += cp.sum_squares(Ls.T @ Z[Np])
        cons = [Z[0] == z0, cp.abs(U) <= fmax]
        cons += [Z[j + 1] == pm.A_aug @ Z[j] + pm.B_aug @ U[j] for j in range(Np)]
        cp.Problem(cp.Minimize(obj), cons).solve(solver=cp.CLARABEL)
        return U.value

    plant = mpc.design.plant
    A, B = np.asarray(plant.A), np.asarray(plant.B)
    G = np.linalg.solve(A, B[:, [0]])
    Ad, Bd0, Bd1 = discretise(A, B[:, [0]], dt, "foh")
    _, Bf, _ = discretise(A, B[:, [1]], dt, "zoh")
    t = time_vector(1.0, dt)
    Rd = mpc.design.road_samples(BUMP, t, speed=SPEED)
    x = -G @ Rd[:, 0]
    mpc.reset()
    picked, rows = None, []
    for k in range(t.size):
        z = np.concatenate([x + G @ Rd[:, k], pm.slot_values(Rd, k)])
        F, rec = mpc.step(z[:pm.n], z[pm.n:], Rd[:, k])
        plan = mpc._plan
        if picked is None and np.abs(plan).max() >= fmax * (1 - 1e-6):
            picked = k
        if picked is not None and k >= picked and len(rows) < steps:
            t0 = time.perf_counter()
            res = ocp.compute_trajectory(z, print_summary=False)
            t_pc = time.perf_counter() - t0
            ref = reference(z)
            rows.append({"k": k, "suspctl": float(F[0]), "python_control": float(res.inputs[0, 0]),
                         "reference": float(ref[0, 0]), "t_suspctl": rec["solve_s"],
                         "t_pc": t_pc, "J_suspctl": cost(z, plan),
                         "J_pc": cost(z, res.inputs[:, :Np].T), "J_ref": cost(z, ref),
                         "success": bool(res.success)})
        if len(rows) >= steps:
            break
        x = Ad @ x + Bd0 @ Rd[:, k] + Bd1 @ Rd[:, k + 1] + Bf @ F
    return Np, rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pc-steps", type=int, default=2, help="steps solved by python-control")
    ap.add_argument("--pc-horizon", type=float, default=0.1, help="python-control horizon [s]")
    ap.add_argument("--rough", type=float, default=10.0, help="rough-road duration [s]")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    for label in ("quarter", "full"):
        mpc, st, ct, it, events = solve_times(label, args.rough)
        med, p99 = np.median(st), np.percentile(st, 99)
        tm, tp = TARGETS[label]
        print(f"{label:8s} horizon {mpc.Np} steps at {mpc.dt * 1e3:g} ms, {mpc.nc} force "
              f"variables, {mpc.n_rows} constraint rows, {st.size} steps:")
        print(f"  solve median {med * 1e3:.3f} ms (target < {tm * 1e3:g} ms: "
              f"{'met' if med < tm else 'NOT met'}); p99 {p99 * 1e3:.3f} ms (target < "
              f"{tp * 1e3:g} ms: {'met' if p99 < tp else 'NOT met'}); max {st.max() * 1e3:.3f} ms")
        cm, cp = np.median(ct), np.percentile(ct, 99)
        print(f"  thread CPU time: median {cm * 1e3:.3f} ms ({'met' if cm < tm else 'NOT met'}); "
              f"p99 {cp * 1e3:.3f} ms ({'met' if cp < tp else 'NOT met'}) (the solver's own "
              "time: on a loaded machine the wall time also counts other processes)")
        print(f"  OSQP iterations median {np.median(it):.0f}, p99 {np.percentile(it, 99):.0f}, "
              f"max {it.max()}; events (unsolved steps) {events}")
    if args.pc_steps > 0:
        Np, rows = python_control_comparison(args.pc_steps, args.pc_horizon)
        print(f"python-control (control.optimal, scipy SLSQP) on the quarter car, hard "
              f"force limit only, horizon {Np} steps:")
        for r in rows:
            print(f"  step {r['k']}: first force suspctl {r['suspctl']:.4f} N, python-control "
                  f"{r['python_control']:.4f} N, cvxpy/Clarabel {r['reference']:.4f} N; cost "
                  f"suspctl {r['J_suspctl']:.8g}, python-control {r['J_pc']:.8g}, reference "
                  f"{r['J_ref']:.8g}; time suspctl {r['t_suspctl'] * 1e3:.3f} ms, python-control "
                  f"{r['t_pc']:.2f} s: ratio {r['t_pc'] / r['t_suspctl']:.3g}x "
                  f"(success {r['success']})")


if __name__ == "__main__":
    main()
