"""Preview: what seeing the road ahead buys -- preview LQR (look-ahead sensor and
wheelbase-only) and constrained MPC against passive and LQR, on the 002 quarter car
and the 001 full car, over a bump, a pothole and an ISO 8608 road.

Every active design has the same sampled LQ cost (weights on body accelerations,
travel 1e3 /m², tyre deflection 1e4 /m², force 1e-6 /N²) and the same sample time
(10 ms quarter car, 20 ms full car): ``lqr`` is the discrete LQR (no preview),
``preview`` adds 0.3 s of look-ahead at every wheel, ``wheelbase_preview`` (full car)
previews only the rear wheels from the front, ``mpc`` is the look-ahead MPC of
:mod:`suspctl.design.preview.mpc` holding the limit set (hard force and force rate, soft
travel and tyre load).  Not tuned per family to the limit set (the comparison's
``tune_to_limits`` is not applied): ``within_limits`` says which design meets it.
"""

from __future__ import annotations

import numpy as np

from suspctl import presets, roads, simulate
from suspctl.design.preview import preview_lqr_design
from suspctl.design.preview.mpc import MpcLimits, PreviewMpc, preview_mpc
from suspctl.model import car_model
from suspctl.nonlinear import Limits, Stop
from suspctl.nonlinear import simulate as nonlinear_simulate
from suspctl.plants import static_tyre_loads
from suspctl.report import Report
from suspctl.sim import time_vector

STUDY = "preview"
SEED = 3
SPEED = 15.0  # m/s (quarter car); the full car at wheelbase / 0.16 s (14.94 m/s)
PREVIEW = 0.3  # s of look-ahead
HORIZON = 0.5  # s, MPC horizon
FORCE, RATE, TRAVEL, TYRE = 1500.0, 1e5, 0.04, 0.9  # the limit set
LIMITS = MpcLimits(force=FORCE, force_rate=RATE, travel=TRAVEL, tyre_load_ratio=TYRE)
# the MPC's real-time set-up (as benchmarks/bench_mpc.py): OSQP tolerance 1e-3, at most
# 200 iterations (more: a recorded event), soft limits at steps 1-5 and every fifth
REALTIME = {"eps": 1e-3, "soft_dense": 5, "soft_stride": 5, "max_iter": 200}
FORCE_WEIGHT = 1e-6
ROADS = {"bump": roads.CosineBump(0.05, 2.0, at=5.0),
         "pothole": roads.CosineBump(-0.05, 1.0, at=5.0),
         "rough": roads.ISO8608("C", seed=SEED, fade_in=5.0)}
SWEEP = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
HOLDS = 0.05  # nonlinear peak within 5 % of the linear one: the linear verdict holds


def weights(label: str) -> dict:
    if label == "quarter":
        return {"heave_acc": 1.0, "travel": 1e3, "tyre_defl": 1e4}
    corners = ("fl", "fr", "rl", "rr")
    return {"heave_acc": 1.0, "pitch_acc": 1.0, "roll_acc": 1.0,
            **{f"travel_{c}": 1e3 for c in corners}, **{f"tyre_defl_{c}": 1e4 for c in corners}}


def setup(label: str, fast: bool) -> dict:
    """Car, sample time, road keywords and durations of one car."""
    params = presets.get("study002" if label == "quarter" else "study001").params
    dt = 0.01 if label == "quarter" else 0.02
    if label == "quarter":
        kw = {"speed": SPEED}
    else:
        kw = {"speed": params.wheelbase / 0.16, "delay": 0.16}
    duration = {"bump": 2.0, "pothole": 2.0, "rough": 4.0 if fast else 10.0}
    return {"params": params, "model": car_model(params), "dt": dt, "road_kw": kw,
            "duration": duration, "weights": weights(label)}


def designs(label: str, s: dict) -> dict:
    """``{design: object}``: None (passive), a PreviewDesign or a PreviewMpc."""
    m, W, dt, kw = s["model"], s["weights"], s["dt"], s["road_kw"]
    out = {"passive": None,
           "lqr": preview_lqr_design(m, W, FORCE_WEIGHT, dt, preview_time=0.0, name="lqr"),
           "preview": preview_lqr_design(m, W, FORCE_WEIGHT, dt, preview_time=PREVIEW)}
    if label == "full":
        out["wheelbase_preview"] = preview_lqr_design(m, W, FORCE_WEIGHT, dt, mode="wheelbase",
                                                      speed=kw["speed"])
    out["mpc"] = preview_mpc(m, W, FORCE_WEIGHT, dt, HORIZON, LIMITS, preview_time=PREVIEW,
                             **REALTIME)
    return out


def corner_signals(res, params, R, dt) -> dict:
    """Travel, force and dynamic tyre-load ratio of every corner from a response."""
    corners = list(params.corners)
    loads = static_tyre_loads(params)  # the car's own equilibrium, not the lever rule
    out = {"travel": [], "ratio": [], "force": []}
    for j, c in enumerate(corners):
        sfx = f"_{c}" if c else ""
        corner = params.corners[c]
        rdot = np.gradient(R[j], dt)
        tyre = -(corner.tyre_stiffness * res[f"tyre_defl{sfx}"]
                 + corner.tyre_damping * (res[f"wheel_vel{sfx}"] - rdot))
        out["travel"].append(res[f"travel{sfx}"])
        out["ratio"].append(tyre / loads[c])
        f = f"force{sfx}"
        out["force"].append(res[f] if f in res else np.zeros_like(res.t))
    return {k: np.array(v) for k, v in out.items()}


def metrics(res, params, R, dt) -> dict:
    sig = corner_signals(res, params, R, dt)
    acc = np.asarray(res["heave_acc"])
    out = {"rms_heave_acc": float(np.sqrt(np.mean(acc ** 2))),
           "peak_heave_acc": float(np.abs(acc).max()),
           "peak_travel": float(np.abs(sig["travel"]).max()),
           "peak_force": float(np.abs(sig["force"]).max()),
           "peak_tyre_load_ratio": float(np.abs(sig["ratio"]).max())}
    out["within_limits"] = float(out["peak_travel"] <= TRAVEL * 1.005
                                 and out["peak_force"] <= FORCE * (1 + 1e-9)
                                 and out["peak_tyre_load_ratio"] < 1.0)
    return out


def wheel_roads(label, s, road, t) -> np.ndarray:
    """Heights under every wheel (nr, T + extra) [m] as the discrete designs see them."""
    d = preview_lqr_design(s["model"], s["weights"], FORCE_WEIGHT, s["dt"], preview_time=PREVIEW)
    return d.road_samples(road, t, **s["road_kw"])


def run(label, s, name, design, road, t):
    """The linear response of one design on one road."""
    if design is None:
        return simulate(s["model"].plant, road, t, **s["road_kw"])
    return design.simulate(road, t, **s["road_kw"])


def nonlinear_limits(params) -> Limits:
    k = min(c.spring_stiffness for c in params.corners.values())
    return Limits(lift_off=True, compression_stop=Stop(0.06, 10 * k),
                  rebound_stop=Stop(0.06, 10 * k))


def nonlinear_peak(label, s, name, design, road, t) -> tuple[float, float]:
    """Peak |heave_acc| on the nonlinear car and on the linear car, same sampling."""
    params, kw = s["params"], s["road_kw"]
    lim = nonlinear_limits(params)
    if design is None:
        tf = time_vector(t[-1] - t[0], 1e-3)
        nl = nonlinear_simulate(params, road, tf, limits=lim, **kw)
        lin = simulate(s["model"].plant, road, tf, **kw)
        return float(np.abs(nl["heave_acc"]).max()), float(np.abs(lin["heave_acc"]).max())
    mpc = design if isinstance(design, PreviewMpc) else \
        PreviewMpc(design, max(HORIZON, design.info["preview_time_s"]), MpcLimits(force=1e9))
    nl = mpc.simulate_nonlinear(params, road, t, lim, **kw)
    lin = mpc.simulate(road, t, **kw)
    return float(np.abs(nl["heave_acc"]).max()), float(np.abs(lin["heave_acc"]).max())


def main(out_dir="reports", fast: bool = False):
    rep = Report(STUDY, "Preview control and constrained MPC: what seeing the road buys",
                 "suspctl study of issue 23 (no published figures)", seed=SEED, summary=[
                     "Passive, discrete LQR, preview LQR (0.3 s look-ahead; wheelbase-only on "
                     "the full car) and the constrained preview MPC on the 002 quarter car "
                     "and the 001 full car, over a 50 mm bump, a 50 mm pothole and an ISO "
                     "8608 class C road; the preview swept from 0 to 0.5 s; verdicts on the "
                     "nonlinear car; the MPC's per-step solve times."])
    rep.add_assumptions([
        f"Limit set: |force| <= {FORCE:g} N, |force rate| <= {RATE:g} N/s (hard, MPC), "
        f"|travel| <= {TRAVEL} m and dynamic tyre load <= {TYRE} x static (soft in the MPC, "
        "quadratic penalty 1e6); within_limits checks travel, force and tyre ratio < 1.",
        "Roads: 50 mm x 2 m cosine bump and 50 mm x 1 m cosine pothole at 5 m, ISO 8608 "
        f"class C (seed {SEED}, 5 m fade-in); quarter car at {SPEED:g} m/s, full car at "
        "wheelbase / 0.16 s (rear delay 8 samples of 20 ms), both tracks the same.",
        "Nonlinear car: tyre lift-off and 60 mm stops (10 x the softest spring); the "
        f"linear verdict holds when the nonlinear peak body acceleration is within "
        f"{HOLDS:.0%} of the linear one.  Discrete designs run on it through the MPC's "
        "co-simulation (LQR and preview LQR: the MPC with no active limit, which equals "
        "them), ten substeps per sample.",
    ])
    for label in ("quarter", "full"):
        s = setup(label, fast)
        ds = designs(label, s)
        rep.section(f"{label} car")
        rows = []
        solve = []
        for road_name, road in ROADS.items():
            t = time_vector(s["duration"][road_name], s["dt"])
            R = wheel_roads(label, s, road, t)[:, :t.size]
            for name, d in ds.items():
                res = run(label, s, name, d, road, t)
                if name == "mpc":
                    solve.append(res.solve_times)
                    if res.events:
                        rep.text(f"{label} {road_name}: {len(res.events)} MPC steps unsolved "
                                 f"(first at t = {res.events[0]['t']:.3f} s: "
                                 f"{res.events[0]['fallback']}).")
                vals = metrics(res, s["params"], R, s["dt"])
                nl, lin = nonlinear_peak(label, s, name, d, road, t)
                vals["nonlinear.linear_holds"] = float(abs(nl - lin) <= HOLDS * lin)
                base = f"{label}.{road_name}.{name}"
                units = {"rms_heave_acc": "m/s²", "peak_heave_acc": "m/s²", "peak_travel": "m",
                         "peak_force": "N", "peak_tyre_load_ratio": "-", "within_limits": "-",
                         "nonlinear.linear_holds": "-"}
                for key, v in vals.items():
                    rep.compare(f"{base}.{key}", f"{label} car, {road_name}, {name}: {key}",
                                units[key], v, None)
                rows.append((road_name, name, *(round(vals[k], 4) for k in units)))
        rep.table(["road", "design", "RMS heave acc [m/s²]", "peak heave acc [m/s²]",
                   "peak travel [m]", "peak force [N]", "peak tyre ratio [-]", "within limits",
                   "nonlinear holds"], rows, caption=f"{label} car: every design on every road.")
        st = np.concatenate(solve)
        rep.compare(f"{label}.mpc.solve_median_wall_s", f"{label} car MPC: median solve time",
                    "s", float(np.median(st)), None)
        rep.compare(f"{label}.mpc.solve_p99_wall_s", f"{label} car MPC: 99th percentile solve "
                    "time", "s", float(np.percentile(st, 99)), None)
        # the preview sweep: expected cost under white road slope, and the bump's peak
        sweep = []
        t = time_vector(2.0, s["dt"])
        for Tp in SWEEP:
            d = preview_lqr_design(s["model"], s["weights"], FORCE_WEIGHT, s["dt"],
                                   preview_time=Tp)
            r = d.simulate(ROADS["bump"], t, **s["road_kw"])
            sweep.append((Tp, round(d.expected_cost(), 5), round(float(np.abs(r["heave_acc"]).max()), 4),
                          round(max(float(np.abs(r[f]).max()) for f in d.actuators), 1)))
        tau = ds["lqr"].info["slowest_time_constant_s"]
        rep.table(["preview [s]", "expected cost per sample (unit slope variance)",
                   "bump peak heave acc [m/s²]", "bump peak force [N]"], sweep,
                  caption=f"{label} car: the cost never rises with preview and levels off "
                          f"after a few time constants of the slowest closed-loop mode "
                          f"(τ = {tau:.3f} s): sample i's gain decays as ρ^i.")
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
