"""Second routes of the robustness study's yields and worst cases, typed here.

Every sample is closed one by one (``design.close`` on the sample's own plant, not the
batched ``close_batch``), and each metric is recomputed by other code than the
analysis':

* stability: numpy eigenvalues of the closed loop;
* random-road RMS: the output spectrum integrated over frequency, the ISO 8608 class C
  road typed here (``Gd(n0) = 256e-6 m³``, cut-on 0.011 cycles/m) and the rear wheels'
  delay exact, ``exp(-jωL/v)`` (the analysis: a lagged-covariance Lyapunov route); the
  ISO 2631 Wk weighting as its gain ``|W(jω)|``;
* bump peaks: ``control.forced_response`` at 1 ms on the continuous half-sine typed
  here (the analysis: ``simulate_batch`` on the sampled bump at the study's step);
  static wheel loads by the lever rule typed here.

A yield is recounted on the study's own Latin-hypercube rows (tolerance: samples that
lie within the two routes' difference of a limit may flip, see ``YIELD_ATOL``), and
checked as an estimate against an independent Monte Carlo -- uniform samples from
numpy's generator with another seed -- within a binomial tolerance stated from the two
sample sizes.  A worst case is re-evaluated at the worst parameters the study's search
reports, at every vertex of the box and at every study sample, and the largest is the
route's figure.
"""

from __future__ import annotations

import itertools

import control
import numpy as np

from suspctl.analysis.comfort import weighting
from suspctl.plants import plant

__all__ = ["metrics_at", "yield_of", "passes", "independent_rows", "vertex_rows", "YIELD_ATOL",
           "BUMP_YIELD_ATOL",
           "binomial_tolerance"]

GD_C, N0, N_C, G = 256e-6, 0.1, 0.011, 9.81
#: A recounted yield may differ by this many samples' worth [%] per 64 samples: a
#: sample within the two routes' difference (a bump simulated at 5 ms against 1 ms
#: here) of a limit may fall on either side of it.
YIELD_ATOL_SAMPLES = 2
YIELD_ATOL = 100.0 * YIELD_ATOL_SAMPLES / 64
#: The same for the bump specs (peak tyre load, peak force): fast mode's 5 ms bump step
#: moves the half car's H-infinity peaks by up to 7 % against 1 ms here, which put 3-4
#: of 64 samples on the other side of the tyre-load limit (measured).
BUMP_YIELD_ATOL = 100.0 * 5 / 64


def binomial_tolerance(p1, n1, p2, n2, z=4.0) -> float:
    """|p1 - p2| allowed between two independent yield estimates [fraction]: ``z``
    standard errors of the difference (pooled p, floored at one sample) plus half a
    sample of each for the discreteness."""
    p = (p1 * n1 + p2 * n2) / (n1 + n2)
    p = min(max(p, 1.0 / (n1 + n2)), 1 - 1.0 / (n1 + n2))
    return z * np.sqrt(p * (1 - p) * (1 / n1 + 1 / n2)) + 0.5 / n1 + 0.5 / n2


def _loop(design, params):
    velocity = (any(i.startswith("road_vel") for i in design.plant.input_labels)
                if getattr(design, "plant", None) is not None
                else any(d.startswith("road_vel") for d in design.info["disturbances"]))
    q = plant(params, road="velocity" if velocity else "displacement")
    if hasattr(design, "close_at"):  # scheduled: the gain at this sample's mass
        return design.close_at(q, 1 / params.sprung_mass).closed_loop, velocity
    return design.close(q), velocity


_GRIDS: dict = {}  # points -> (frequencies [rad/s], |Wk(jω)|)


def _grid(points):
    if points not in _GRIDS:
        lin, log = points
        w = np.concatenate([np.linspace(0.0, 300.0, lin)[1:], np.geomspace(300.0, 1e5, log)[1:]])
        _GRIDS[points] = (w, np.abs(control.ss(weighting("Wk"))(1j * w)).ravel())
    return _GRIDS[points]


def exact_delay_rms(loop, outputs, speed, wheelbase, velocity=None, points=(8001, 801)):
    """RMS of ``outputs`` (and ``"wk"``: the Wk-weighted first output) on the ISO 8608
    class C road by the frequency integral of the spectrum, with the exact rear delay
    exp(-jωL/v) (both wheels of one track on the same road); ``velocity`` (default: from
    the input names) says whether the road inputs are velocities; ``points`` the
    linear (to 300 rad/s) and log (to 1e5 rad/s) grid sizes."""
    w, wk = _grid(points)
    a = 2 * np.pi * N_C * speed
    q = 2 * np.pi**2 * GD_C * N0**2 * speed  # two-sided intensity of w [m²/s]
    ins = [k for k, nm in enumerate(loop.input_labels) if nm.startswith("road")]
    names = [loop.input_labels[k] for k in ins]
    if velocity is None:
        velocity = names[0].startswith("road_vel")
    A, B, C, D = (np.asarray(x, float) for x in (loop.A, loop.B, loop.C, loop.D))
    rows = [loop.output_labels.index(o) for o in outputs]
    M = 1j * w[:, None, None] * np.eye(A.shape[0])[None] - A[None]
    H = C[rows][None] @ np.linalg.solve(M, B[:, ins][None]) + D[rows][:, ins][None]
    delay = np.array([np.exp(-1j * w * wheelbase / speed) if nm.endswith("rear") else
                      np.ones_like(w) for nm in names]).T
    Hs = (H * delay[:, None, :]).sum(axis=2)  # (F, p): one track under both wheels
    S = q / (w**2 + a**2) * (w**2 if velocity else 1.0)
    f = np.abs(np.column_stack([Hs, Hs[:, 0] * wk])) ** 2 * S[:, None]
    out = []
    for k in range(f.shape[1]):  # trapezoid plus a power-law tail beyond the grid
        g = f[:, k]
        p = -np.log(g[-1] / g[-2]) / np.log(w[-1] / w[-2]) if g[-2] > 0 else 2.0
        tail = g[-1] * w[-1] / (p - 1) if p > 1.05 else 0.0
        out.append(np.sqrt((np.trapezoid(g, w) + tail) / np.pi))
    return dict(zip(list(outputs) + ["wk"], out))


def _bump(loop, velocity, speed, wheelbase, outputs, height=0.05, length=2.0, at=1.0,
          duration=3.0, dt=1e-3):
    t = np.arange(0.0, duration + dt / 2, dt)
    u = np.zeros((loop.ninputs, t.size))
    for k, nm in enumerate(loop.input_labels):
        if not nm.startswith("road"):
            continue
        s = speed * t - at - (wheelbase if nm.endswith("rear") else 0.0)
        inside = (s >= 0) & (s <= length)
        u[k] = np.where(inside, (height * np.pi / length * np.cos(np.pi * s / length) * speed
                                 if velocity else height * np.sin(np.pi * s / length)), 0.0)
    y = np.atleast_2d(control.forced_response(loop, T=t, U=u).outputs)
    return {o: float(np.abs(y[loop.output_labels.index(o)]).max()) for o in outputs}


def metrics_at(design, car, row) -> dict:
    """Every metric of the study's yield at one sample row, by this module's routes
    (``inf`` for an unstable loop)."""
    params = car.params_at(row)
    speed = float(row[car.names.index("speed")])
    loop, velocity = _loop(design, params)
    if np.linalg.eigvals(np.asarray(loop.A)).real.max() >= 0:
        return {m: np.inf for m in ("rms_heave_acc", "rms_heave_acc_wk", "rms_travel",
                                    "rms_tyre_load_ratio", "peak_tyre_load_ratio",
                                    "peak_force")} | {"stable": 0.0}
    half = hasattr(params, "wheelbase")
    corners = ("_front", "_rear") if half else ("",)
    L = params.wheelbase if half else 0.0
    if half:
        lf, lr = params.front_distance, params.rear_distance
        loads = {"_front": G * (params.sprung_mass * lr / (lf + lr) + params.front.unsprung_mass),
                 "_rear": G * (params.sprung_mass * lf / (lf + lr) + params.rear.unsprung_mass)}
    else:
        loads = {"": G * (params.sprung_mass + params.unsprung_mass)}
    forces = [o for o in loop.output_labels if o.startswith("force")]
    outs = ["heave_acc"] + [f"travel{c}" for c in corners] + [f"tyre_force{c}" for c in corners]
    r = exact_delay_rms(loop, outs, speed, L, velocity=velocity)
    b = _bump(loop, velocity, speed, L, [f"tyre_force{c}" for c in corners] + forces)
    return {
        "stable": 1.0,
        "rms_heave_acc": r["heave_acc"], "rms_heave_acc_wk": r["wk"],
        "rms_travel": max(r[f"travel{c}"] for c in corners),
        "rms_tyre_load_ratio": max(r[f"tyre_force{c}"] / loads[c] for c in corners),
        "peak_tyre_load_ratio": max(b[f"tyre_force{c}"] / loads[c] for c in corners),
        "peak_force": max((b[f] for f in forces), default=0.0),
    }


def passes(req, value) -> bool:
    """A requirement met (NaN and inf fail), typed from its metric, sense and limit."""
    if not np.isfinite(value):
        return False
    return value <= req.limit if req.sense == "<=" else value >= req.limit


def yield_of(metrics: list, reqs: dict, key: str) -> float:
    """Share of samples [%] meeting spec ``key`` (``"yield"``: all of them)."""
    chosen = reqs.values() if key == "yield" else [reqs[key.removeprefix("yield_")]]
    ok = [all(passes(r, m[r.metric]) for r in chosen) for m in metrics]
    return 100.0 * float(np.mean(ok))


def independent_rows(car, n: int, seed: int) -> np.ndarray:
    """``n`` uniform samples of the car's box from numpy's generator (not the study's
    Latin hypercube)."""
    rng = np.random.default_rng(seed)
    lo = np.array([d.low for d in car.dims])
    hi = np.array([d.high for d in car.dims])
    return lo + rng.random((n, len(car.dims))) * (hi - lo)


def vertex_rows(car) -> np.ndarray:
    return np.array(list(itertools.product(*[(d.low, d.high) for d in car.dims])))
