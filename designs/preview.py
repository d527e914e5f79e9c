"""Preview: what seeing the road ahead buys -- preview LQR (look-ahead sensor and
wheelbase-only) and constrained MPC against passive and LQR, on the 002 quarter car
and the 001 full car, over a bump, a pothole and an ISO 8608 road.

Every active design has the same kind of LQ cost (weights on body accelerations times
a comfort scale, travel 1e3 /m², tyre deflection 1e4 /m², force 1e-6 /N², integrated
over each sample with the force held, so the car's motion between the samples counts)
and the same sample time (10 ms quarter car, 20 ms full car): ``lqr`` is the
discrete LQR (no preview), ``preview`` adds 0.3 s of look-ahead at every wheel,
``wheelbase_preview`` (full car) previews only the rear wheels from the front, ``mpc``
is the look-ahead MPC of :mod:`suspctl.design.preview.mpc` holding the limit set (hard force
and force rate, soft travel and tyre load).  As the comparison does, each active
family is tuned to one limit set (:func:`suspctl.design.tune_to_limits` over its
comfort scale) on the rough road: the most comfortable member (RMS body acceleration)
whose peak travel, force and tyre-load ratio stay inside the limits there, and the
page says what stopped each tuning.  The bump and the pothole are stress cases, as
the comparison's harsh road: the same designs, checked, not re-tuned (on both, at
15 m/s, even the passive car lifts a wheel).  The controllers are sampled; the
car is integrated at 2 ms on the road itself (so the 1 m pothole, 3 samples of 20 ms,
reaches the wheels as it is, not linear between samples).

Each car's section ends "from design to the car" (issue 22's steps for the discrete
designs): the signals each linear design reads and which a car measures, its all-loop
disk margins at the plant input in discrete time with 0 and :data:`DELAY` samples of
computation delay (:func:`suspctl.implement.disk_margins`), and its rough-road comfort
with that delay (the same gains).  Ids ``<car>.<design>.disk_margin_db``,
``<car>.<design>.delayed_disk_margin_db`` [dB] and
``<car>.<design>.delayed_rms_heave_acc`` [m/s²], ``<design>`` in {``lqr``,
``preview``, ``wheelbase_preview``}; then the same designs fed by a discrete Kalman
filter on a car's sensors (:func:`suspctl.implement.estimated_preview_design`), the
previewed road a known input: ``<car>.<design>.estimated_rms_heave_acc`` [m/s²] on
:data:`ESTIMATED_SET`; and how slowly each may run, redesigned with the same weights at
each rate from the study's down (:func:`suspctl.implement.slowest_redesigned_rate`):
``<car>.<design>.slowest_rate_hz`` and, where the delayed design is within at all,
``<car>.<design>.delayed_slowest_rate_hz`` [Hz].  :func:`export_designs` hands the
linear designs (and their estimated versions) to ``suspctl export`` at their own rate.
"""

from __future__ import annotations

import itertools

import control
import numpy as np

from suspctl import presets, roads, simulate
from suspctl.design import LimitCheck, LimitSet, tune_to_limits
from suspctl.design.preview import preview_lqr_design
from suspctl.design.preview.mpc import MpcLimits, PreviewMpc, preview_mpc
from suspctl.errors import InfeasibleDesignError, UnknownNameError, UnstableSystemError
from suspctl.implement import (
    DEFAULT_PREVIEW_ERROR,
    DISK_MARGIN_THRESHOLD_DB,
    SENSOR_KINDS,
    disk_margins,
    estimated_preview_design,
    input_loop,
    sensor_set,
    slowest_redesigned_rate,
)
from suspctl.model import car_model
from suspctl.nonlinear import Limits, Stop
from suspctl.nonlinear import simulate as nonlinear_simulate
from suspctl.plants import static_tyre_loads
from suspctl.report import Report
from suspctl.signals import base_of
from suspctl.sim import time_vector

STUDY = "preview"
#: About how long the full run takes on one core [s] (preview LQR and MPC tuned on two cars).
RUN_SECONDS = 20
SEED = 3
SPEED = 15.0  # m/s (quarter car); the full car at wheelbase / 0.16 s (14.94 m/s)
PREVIEW = 0.3  # s of look-ahead
HORIZON = 0.5  # s, MPC horizon
FORCE, RATE, TRAVEL, TYRE = 1500.0, 1e5, 0.04, 0.9  # the limit set (TYRE: the MPC's margin)
#: the limit set every design is tuned to (on TUNING_ROAD) and checked against
LIMITS = LimitSet(stroke=TRAVEL, force=FORCE, tyre_load_ratio=1.0)
#: the MPC holds the force hard and its soft limits inside the limit set (the soft
#: penalty lets a limit be exceeded a little: 5 % travel and 10 % tyre-load margin)
MPC_LIMITS = MpcLimits(force=FORCE, force_rate=RATE, travel=0.95 * TRAVEL,
                       tyre_load_ratio=TYRE)
# the MPC's real-time set-up (as benchmarks/bench_mpc.py): OSQP tolerance 1e-3, at most
# 200 iterations (more: a recorded event), soft limits at steps 1-5 and every fifth
REALTIME = {"eps": 1e-3, "soft_dense": 5, "soft_stride": 5, "max_iter": 200}
FORCE_WEIGHT = 1e-6
PLANT_STEP = 2e-3  # s, the car's integration step (controllers sampled at dt)
TUNING_ROAD = "rough"
ROADS = {"bump": roads.CosineBump(0.05, 2.0, at=5.0),
         "pothole": roads.CosineBump(-0.05, 1.0, at=5.0),
         "rough": roads.ISO8608("C", seed=SEED, fade_in=5.0)}
SWEEP = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5)
HOLDS = 0.05  # nonlinear peak within 5 % of the linear one: the linear verdict holds
STOP_CLEARANCE = 0.06  # m, travel to the bump and rebound stops of the nonlinear car
#: the comfort scale's search range of every active family (scale 1: the weights above)
BOUNDS = (1e-3, 1e4)
ACTIVE = ("lqr", "preview", "wheelbase_preview", "mpc")
LINEAR = ("lqr", "preview", "wheelbase_preview")  # the designs with a linear loop
DELAY = 1  # samples of computation delay in the implementation section
#: the sensor sets the estimated designs are fed by (suspctl.implement.SENSOR_SETS)
ESTIMATOR_SETS = ("body_acc+travel", "accelerometers", "all")
#: the set of the ``<car>.<design>.estimated_rms_heave_acc`` ids
ESTIMATED_SET = "body_acc+travel"
#: the rate grid of the redesigns, from the study's rate down: dt = RATE_BASE / D for
#: every whole D from the study's rate's (16 quarter, 8 full car) down to 2 (RATE_BASE the
#: full car's wheelbase delay, which its wheelbase preview needs a whole number of
#: samples of; 12.5 Hz the slowest)
RATE_BASE = 0.16
#: the figures no redesign may worsen by more than RATE_TOLERANCE against the study's
#: design (larger is worse for each)
RATE_FIGURES = ("rms_heave_acc", "peak_travel", "peak_force", "peak_tyre_load_ratio")
RATE_TOLERANCE = 0.05


def weights(label: str, comfort: float = 1.0) -> dict:
    """The LQ output weights, ``comfort`` on every body acceleration [1/(m/s²)²]."""
    if label == "quarter":
        return {"heave_acc": comfort, "travel": 1e3, "tyre_defl": 1e4}
    corners = ("fl", "fr", "rl", "rr")
    return {"heave_acc": comfort, "pitch_acc": comfort, "roll_acc": comfort,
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
            "duration": duration, "substeps": round(dt / PLANT_STEP), "fast": fast}


def at_rate(s: dict, dt: float) -> dict:
    """The set-up ``s`` with the controllers at ``dt`` [s] (the car still integrated at
    steps of at most :data:`PLANT_STEP`)."""
    return {**s, "dt": dt, "substeps": max(1, int(np.ceil(dt / PLANT_STEP - 1e-9)))}


def build(label: str, s: dict, name: str, scale: float):
    """One member of a family at comfort scale ``scale``: a PreviewDesign or a PreviewMpc."""
    m, dt, kw = s["model"], s["dt"], s["road_kw"]
    W = weights(label, scale)
    if name == "lqr":
        return preview_lqr_design(m, W, FORCE_WEIGHT, dt, preview_time=0.0, name="lqr")
    if name == "preview":
        return preview_lqr_design(m, W, FORCE_WEIGHT, dt, preview_time=PREVIEW)
    if name == "wheelbase_preview":
        return preview_lqr_design(m, W, FORCE_WEIGHT, dt, mode="wheelbase", speed=kw["speed"])
    if name == "mpc":
        return preview_mpc(m, W, FORCE_WEIGHT, dt, HORIZON, MPC_LIMITS, preview_time=PREVIEW,
                           **REALTIME)
    raise KeyError(name)


class Member:
    """A family member as :func:`~suspctl.design.tune_to_limits` takes it: ``controller``,
    ``closed_loop`` and ``close`` of the preview LQR (the MPC's: of its terminal preview
    LQR); :attr:`design` is what the study runs."""

    def __init__(self, design):
        self.design = design
        base = design.design if isinstance(design, PreviewMpc) else design
        self.controller, self.closed_loop, self.close = (base.controller, base.closed_loop,
                                                         base.close)


class OnTuningRoad:
    """:data:`LIMITS` checked on :data:`TUNING_ROAD` (the sampled design on the car
    integrated at :data:`PLANT_STEP`); ``check`` is what
    :func:`~suspctl.design.tune_to_limits` calls."""

    def __init__(self, s: dict):
        self.s = s

    def check(self, member, scenario=None, static_loads=None) -> LimitCheck:
        res, R, _t = run(self.s, member.design, TUNING_ROAD)
        return limit_check(metrics(res, R, self.s["params"]))


def limit_check(v: dict) -> LimitCheck:
    """A :class:`LimitCheck` from one road's metrics (LimitSet's rules: travel <= stroke,
    tyre-load ratio < its limit, force <= its limit)."""
    pt, pr, pf = v["peak_travel"], v["peak_tyre_load_ratio"], v["peak_force"]
    failing = tuple(k for k, bad in (("travel", pt > LIMITS.stroke),
                                     ("tyre_load_ratio", pr >= LIMITS.tyre_load_ratio),
                                     ("force", pf > LIMITS.force * (1 + 1e-9))) if bad)
    worst = max(pt / LIMITS.stroke, pr / LIMITS.tyre_load_ratio, pf / LIMITS.force)
    return LimitCheck(pt, pr, pf, v["rms_heave_acc"], not failing, failing, worst)


def tune_family(label: str, s: dict, name: str):
    """One active family tuned to :data:`LIMITS` on :data:`TUNING_ROAD`: the tuning
    (its ``design.design`` the member kept)."""
    grid, refine = (5, 3) if s["fast"] else (9, 6)
    return tune_to_limits(lambda c: Member(build(label, s, name, c)), OnTuningRoad(s), None,
                          {}, bounds=BOUNDS, grid=grid, refine=refine,
                          no_design=(InfeasibleDesignError,))


def tuned_designs(label: str, s: dict) -> dict:
    """``{design: (object, tuned or None)}``: passive (None, not tuned) and every active
    family tuned to :data:`LIMITS` on :data:`TUNING_ROAD`."""
    out = {"passive": (None, None)}
    for name in ACTIVE:
        if name == "wheelbase_preview" and label == "quarter":
            continue
        tuned = tune_family(label, s, name)
        out[name] = (tuned.design.design, tuned)
    return out


def export_designs(fast: bool = False, names=None) -> dict:
    """The hook of ``suspctl export``: each car's linear designs by their results name,
    ``<car>.<design>`` (``quarter.preview``, ``full.wheelbase_preview`` ...), tuned as
    :func:`main` tunes them, and each fed by its Kalman filter on :data:`ESTIMATED_SET`,
    ``<car>.<design>.estimated``.  They are made in discrete time: ``suspctl export``
    takes them at their own sample time (10 ms quarter, 20 ms full car).

    ``names`` (optional) limits the work to those designs; an unknown one raises
    UnknownNameError listing the valid ones."""
    from suspctl.errors import unknown

    cars = {"quarter": [n for n in LINEAR if n != "wheelbase_preview"], "full": list(LINEAR)}
    valid = [f"{label}.{n}{sfx}" for label, ns in cars.items() for n in ns
             for sfx in ("", ".estimated")]
    for n in names or ():
        if n not in valid:
            raise unknown("design", n, valid)
    out = {}
    for label, family in cars.items():
        s = None
        for name in family:
            want = [f"{label}.{name}{sfx}" for sfx in ("", ".estimated")
                    if names is None or f"{label}.{name}{sfx}" in names]
            if not want:
                continue
            s = s or setup(label, fast)
            d = tune_family(label, s, name).design.design
            for key in want:
                out[key] = (d if not key.endswith(".estimated") else
                            estimated_preview_design(d, sensor_set(d.plant, ESTIMATED_SET)))
    return out


def stop_text(tuned) -> str:
    """What stopped one family's tuning, in words."""
    if tuned is None:
        return "not tuned (no parameter)"
    return tuned.reason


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


def metrics(res, R, params) -> dict:
    """The study's metrics of one response (at the car's integration steps); ``R`` the
    heights under the wheels there."""
    sig = corner_signals(res, params, R, res.t[1] - res.t[0])
    acc = np.asarray(res["heave_acc"])
    out = {"rms_heave_acc": float(np.sqrt(np.mean(acc ** 2))),
           "peak_heave_acc": max(float(np.abs(acc).max()), peak_before_update(res)),
           "peak_travel": float(np.abs(sig["travel"]).max()),
           "peak_force": float(np.abs(sig["force"]).max()),
           "peak_tyre_load_ratio": float(np.abs(sig["ratio"]).max())}
    out["within_limits"] = float(limit_check(out).within)
    return out


#: how much finer the step of the peak-accuracy check is than the car's own
FINER = 16


def peak_step_error(s, ds) -> tuple:
    """Largest relative difference of the peak body acceleration between the car's steps
    and steps :data:`FINER` times finer, over the tuned linear sampled designs on the bump
    and the pothole: ``(difference, "design on road")``."""
    worst, where = 0.0, ""
    for name, (d, _tuned) in ds.items():
        if d is None or name == "mpc":
            continue
        for road_name in ("bump", "pothole"):
            t = time_vector(s["duration"][road_name], s["dt"])
            peaks = []
            for n in (s["substeps"], s["substeps"] * FINER):
                res = d.simulate(ROADS[road_name], t, substeps=n, **s["road_kw"])
                peaks.append(max(float(np.abs(res["heave_acc"]).max()),
                                 peak_before_update(res)))
            err = abs(peaks[0] / peaks[1] - 1.0)
            if err > worst:
                worst, where = err, f"{name} on the {road_name}"
    return worst, where


def peak_before_update(res, name: str = "heave_acc") -> float:
    """Peak |output| just before the force updates (the held force steps at every sample,
    so an acceleration jumps there: its left limits are peaks the steps alone miss)."""
    Yb = getattr(res, "before_update", np.zeros((0, 0)))
    if Yb.size == 0:
        return 0.0
    return float(np.abs(Yb[res.output_names.index(name), 1:]).max())


def run(s, design, road_name, delay: int = 0):
    """The linear response of one design on one road at the car's integration step
    (controllers sampled at ``dt``, the force acting ``delay`` samples after it is
    computed), the heights under the wheels there and the sample times."""
    road = ROADS[road_name]
    t = time_vector(s["duration"][road_name], s["dt"])
    if design is None:
        tf = time_vector(s["duration"][road_name], s["dt"] / s["substeps"])
        res = simulate(s["model"].plant, road, tf, **s["road_kw"])
        names = [n for n in res.input_names if n.startswith("road")]
        R = np.array([res.inputs[res.input_names.index(n)] for n in names])
        return res, R, t
    late = {"computation_delay": delay} if delay else {}  # (the MPC runs without one)
    res = design.simulate(road, t, substeps=s["substeps"], **late, **s["road_kw"])
    return res, res.inputs, t


def sensors_text(design) -> str:
    """The signals a design reads, and which of them a car measures."""
    reads = list(design.sensors)
    measured = [n for n in reads if base_of(n) in SENSOR_KINDS]
    return (", ".join(reads) + "; measured on a car: "
            + (", ".join(measured) if measured else "none"))


#: the band of the margin "away from the static loop": from this frequency to Nyquist
DYNAMIC_FROM_HZ = 0.5


def margin_cell(design, delay: int, dynamic: bool = False):
    """The :class:`~suspctl.implement.DiskMargins` of a design at the plant input with
    ``delay`` samples of computation delay (``dynamic``: over
    :data:`DYNAMIC_FROM_HZ` to Nyquist only), or None when the delay destabilises."""
    omega = None
    if dynamic:
        omega = np.geomspace(2 * np.pi * DYNAMIC_FROM_HZ, np.pi / design.dt, 400)
    try:
        return disk_margins(design, delay=delay, omega=omega, static=not dynamic)
    except UnstableSystemError:
        return None


def away_text(m) -> str:
    """The margin over :data:`DYNAMIC_FROM_HZ` to Nyquist in words; a peak on the band's
    lower edge is the static loop's flank, not a peak of its own."""
    if m is None:
        return "unstable"
    at = m.all_loops["frequency_hz"]
    if at <= DYNAMIC_FROM_HZ * 1.001:
        return (f"{m.all_loops['gain_margin_db']:.3g} dB at the band's edge: no peak of "
                "its own, the margin shrinks all the way down to 0 Hz")
    return f"{m.all_loops['gain_margin_db']:.3g} dB at {at:.3g} Hz"


def static_return_difference(design) -> float:
    """The smallest |1 + λ| over the eigenvalues λ of the static loop ``L(z = 1)`` at the
    plant input (1: the controller leaves the car's static stiffness alone; near 0: it
    cancels it)."""
    L = input_loop(design)
    L0 = np.asarray(L.frequency_response([0.0]).complex).reshape(L.noutputs, L.ninputs)
    return float(np.abs(1.0 + np.linalg.eigvals(L0)).min())


def add_implementation(rep, label, s, ds, ideal_rms) -> None:
    """The section "From design to the car" of one car: the sensors each linear design
    reads, its disk margins at the plant input with 0 and :data:`DELAY` samples of
    computation delay, and its rough-road comfort with that delay."""
    rows, static = [], []
    dt_ms = s["dt"] * 1e3
    for name in LINEAR:
        if name not in ds:
            continue
        d = ds[name][0]
        res, R, _t = run(s, d, "rough", delay=DELAY)
        late = metrics(res, R, s["params"])
        ideal = ideal_rms[name]
        rep.compare(f"{label}.{name}.delayed_rms_heave_acc",
                    f"{label} car, rough road, {name} with {DELAY} sample ({DELAY * dt_ms:g} "
                    "ms) of computation delay: RMS heave acc", "m/s²", late["rms_heave_acc"],
                    None)
        cells = []
        undelayed = None
        for delay in (0, DELAY):
            m = margin_cell(d, delay)
            undelayed = m if delay == 0 else undelayed
            key = "disk_margin_db" if delay == 0 else "delayed_disk_margin_db"
            if m is None:
                cells += ["unstable", "—"]
                continue
            gm, pm = m.all_loops["gain_margin_db"], m.all_loops["phase_margin_deg"]
            rep.compare(f"{label}.{name}.{key}",
                        f"{label} car, {name}: all-loop disk-based gain margin at the plant "
                        f"input, {delay} sample(s) of delay", "dB", gm, None,
                        note=(f"below {DISK_MARGIN_THRESHOLD_DB:g} dB" if m.below_threshold
                              else ""))
            cells += [f"{gm:.3g}" + (" (low)" if m.below_threshold else ""),
                      f"{pm:.3g} at {m.all_loops['frequency_hz']:.3g} Hz"]
        if undelayed is not None and undelayed.all_loops["frequency_hz"] < 0.01:
            away = margin_cell(d, 0, dynamic=True)
            static.append((name, static_return_difference(d),
                           10 ** (undelayed.all_loops["gain_margin_db"] / 20) - 1, away))
        rows.append((name, sensors_text(d), round(ideal, 4), round(late["rms_heave_acc"], 4),
                     f"{late['rms_heave_acc'] / ideal - 1:+.1%}", *cells))
    rep.table(["design", "reads (the car's states)", "RMS heave acc, rough [m/s²]",
               f"with {DELAY} sample of delay [m/s²]", "loss", "disk gain margin [dB]",
               "disk phase margin [deg]", f"with {DELAY} sample of delay: gain [dB]",
               "phase [deg]"], rows,
              caption=f"{label} car, from design to the car: each linear design (the MPC "
                      "has no linear loop) with the force acting at once and "
                      f"{DELAY} sample ({DELAY * dt_ms:g} ms) later, the same gains (not "
                      "redesigned for the delay). The disk margins are at the plant input, "
                      "every actuator perturbed at once (diagonal, balanced disk), in "
                      f"discrete time at {dt_ms:g} ms with the force held "
                      "(suspctl.implement.disk_margins); below "
                      f"{DISK_MARGIN_THRESHOLD_DB:g} dB is marked low. A margin measures "
                      "robustness to actuator gain and phase, not comfort: the loss column "
                      "is the delay's cost in comfort, the margins its cost in robustness "
                      "(none where the margin is set at 0 Hz, where a delay changes "
                      "nothing).")
    if static:
        rep.text(f"{label} car: the margins of " + ", ".join(v[0] for v in static)
                 + " are smallest at 0 Hz, in the static loop: the smallest return "
                 "difference |1 + λ(L(0))| at the actuators is "
                 + ", ".join(f"{v[1]:.3g} ({v[0]})" for v in static) + ". These designs "
                 "cancel most of the suspension's static stiffness: a static force offset "
                 "at the actuators in that eigenvalue's direction deflects the suspension "
                 "1/|1 + λ| = " + ", ".join(f"{1 / v[1]:.3g}" for v in static) + " times as "
                 "far as on the passive car (a load on the body, which the tyre deflection "
                 "fed back also sees, by a similar factor), and a gain error on the actuators "
                 "of " + ", ".join(f"{100 * v[2]:.2g} %" for v in static) + " (the disk "
                 "gain margin) can make the car statically unstable. The limit set checks "
                 "the road's peaks, not this; travel feedback to the static position "
                 "(levelling) or a larger travel weight would lift this limit. What it "
                 f"would leave, the all-loop disk gain margin from {DYNAMIC_FROM_HZ:g} Hz "
                 "to Nyquist: " + "; ".join(f"{v[0]} {away_text(v[3])}" for v in static)
                 + ".")
    add_estimation(rep, label, s, ds, ideal_rms)
    add_rates(rep, label, s, ds)


def stable_with_delay(design, delay: int) -> bool:
    """The discrete loop of ``design`` with ``delay`` samples of computation delay has
    every pole inside the unit circle."""
    L = input_loop(design, delay=delay)
    loop = control.feedback(L, np.eye(L.ninputs))
    return bool(np.abs(np.linalg.eigvals(np.asarray(loop.A))).max() < 1.0)


def rate_figures(label, s, name, scale, delay: int = 0):
    """``(build, evaluate)`` of one family member for
    :func:`suspctl.implement.slowest_redesigned_rate`: the member redesigned at ``dt``
    (same weights), and its :data:`RATE_FIGURES` on the rough road with ``delay``
    samples of computation delay (an unstable delayed loop raises)."""
    def make(dt):
        return build(label, at_rate(s, dt), name, scale)

    def evaluate(d):
        if delay and not stable_with_delay(d, delay):
            raise UnstableSystemError(f"{name} at {1 / d.dt:g} Hz with {delay} sample(s) of "
                                      "delay")
        res, R, _t = run(at_rate(s, d.dt), d, "rough", delay=delay)
        v = metrics(res, R, s["params"])
        return {k: v[k] for k in RATE_FIGURES}
    return make, evaluate


def stop_words(result) -> str:
    """What ended a redesign walk, in words."""
    st = result["stopped_by"]
    if st["reason"] == "end of grid":
        return "the end of the grid"
    rate = f"{1 / st['dt_s']:.4g} Hz"
    if st["reason"] == "worse":
        return f"{st['figure']} {st['excess']:.1%} worse at {rate}"
    if st["reason"] == "unstable":
        return f"unstable at {rate}"
    return f"the design refuses {rate} ({st['message'].split(';')[0]})"


def add_rates(rep, label, s, ds) -> None:
    """How slowly each linear design may run: redesigned (same weights) at every rate of
    the grid, with and without :data:`DELAY` samples of delay; ids
    ``<car>.<design>.slowest_rate_hz`` and ``<car>.<design>.delayed_slowest_rate_hz``."""
    first = round(RATE_BASE / s["dt"])
    assert abs(RATE_BASE / first / s["dt"] - 1) < 1e-9, "the study's rate is on the grid"
    dts = [RATE_BASE / D for D in range(first, 1, -1)]
    rows = []
    for name in LINEAR:
        if name not in ds:
            continue
        d, tuned = ds[name]
        evaluate = rate_figures(label, s, name, tuned.scale)[1]
        reference = evaluate(d)  # the study's design at its rate: the ideal figures
        cells = [name]
        for delay, key in ((0, "slowest_rate_hz"), (DELAY, "delayed_slowest_rate_hz")):
            mk, ev = rate_figures(label, s, name, tuned.scale, delay)
            r = slowest_redesigned_rate(mk, ev, dts, reference, RATE_TOLERANCE)
            edge = ""
            if r["dt_s"] == dts[0] and r["stopped_by"]["dt_s"] is not None:
                edge = (f"; the study's rate, the grid's first: the slowest rate within lies "
                        f"between it and {1 / r['stopped_by']['dt_s']:.4g} Hz")
            if r["rate_hz"] is not None:
                rep.compare(f"{label}.{name}.{key}",
                            f"{label} car, {name} redesigned at each rate, {delay} sample(s) "
                            f"of delay: slowest rate no figure {RATE_TOLERANCE:.0%} worse "
                            "than the study's design", "Hz", r["rate_hz"], None,
                            note=f"stopped by: {stop_words(r)}{edge}")
            cells += [f"{r['rate_hz']:.4g}" if r["rate_hz"] else "none (already at the "
                      "study's rate)", stop_words(r)]
        rows.append(cells)
    rep.table(["design", "slowest rate within [Hz]", "stopped by",
               f"with {DELAY} sample of delay: slowest rate [Hz]", "stopped by"], rows,
              caption=f"{label} car, how slowly each linear design may run: a design made in "
                      "discrete time has no continuous law to sample, so at each rate it is "
                      "redesigned with the same weights (suspctl.implement."
                      "slowest_redesigned_rate), from the study's rate down: "
                      + ", ".join(f"{1 / dt:.4g}" for dt in dts)
                      + f" Hz (dt = {RATE_BASE:g} s / D, D whole: the wheelbase preview needs "
                      "its delay in whole samples). The slowest rate is the last down to "
                      f"which no figure ({', '.join(RATE_FIGURES)}, rough road; larger is "
                      f"worse for each) is more than {RATE_TOLERANCE:.0%} worse than the "
                      f"study's design at its {1 / s['dt']:g} Hz without delay; 'stopped "
                      "by' is what happened at the next rate. With the delay the same "
                      "gains run one sample late (none: already worse at the study's rate, "
                      "as the delay's loss above says). Faster rates are not tried: the "
                      "question is how much slower than the study's rate its design may "
                      "run. The preview "
                      "LQR refuses a rate with fewer than four samples per period "
                      "of the car's fastest "
                      "mode.")


def add_estimation(rep, label, s, ds, ideal_rms) -> None:
    """Each linear design fed by a discrete Kalman filter on the sensor sets of
    :data:`ESTIMATOR_SETS` (:func:`suspctl.implement.estimated_preview_design`): its
    rough-road figures beside the ideal's; the id
    ``<car>.<design>.estimated_rms_heave_acc`` on :data:`ESTIMATED_SET`."""
    rows, unmeasurable, road_states = [], {}, {}
    for name in LINEAR:
        if name not in ds:
            continue
        d = ds[name][0]
        cells, limits = [], ["—"] * 4
        for set_name in ESTIMATOR_SETS:
            try:
                e = estimated_preview_design(d, sensor_set(d.plant, set_name))
            except UnknownNameError as err:
                unmeasurable[set_name] = str(err).split(":")[0]
                cells.append("not measurable")
                continue
            res, R, _t = run(s, e, "rough")
            v = metrics(res, R, s["params"])
            cells.append(f"{v['rms_heave_acc']:.4f} "
                         f"({v['rms_heave_acc'] / ideal_rms[name] - 1:+.1%})")
            if set_name == ESTIMATED_SET:
                road_states[name] = e.info["estimator"]["road_states"]
                rep.compare(f"{label}.{name}.estimated_rms_heave_acc",
                            f"{label} car, rough road, {name} fed by a Kalman filter on "
                            f"{set_name}: RMS heave acc", "m/s²", v["rms_heave_acc"], None)
                limits = [round(v["peak_travel"], 4), round(v["peak_tyre_load_ratio"], 3),
                          round(v["peak_force"], 1),
                          "within" if v["within_limits"] else "outside"]
        row = [name, round(ideal_rms[name], 4), *cells, *limits]
        rows.append(row)
    rep.table(["design", "ideal: RMS heave acc [m/s²]",
               *(f"estimated on {n}: RMS heave acc [m/s²] (loss)" for n in ESTIMATOR_SETS),
               f"on {ESTIMATED_SET}: peak travel [m]", "peak tyre ratio [-]", "peak force [N]",
               "limit set"], rows,
              caption=f"{label} car, designs fed by what a car measures, on the rough road: "
                      "each linear design's state feedback fed by a steady-state discrete "
                      "Kalman filter at its own sample time (suspctl.implement."
                      "estimated_preview_design; current estimate). The heights and "
                      "slopes a design previews are its own road record, taken as known; "
                      + ("the LQR knows no road, and on " + ESTIMATED_SET + " its filter "
                         f"adds {road_states['lqr']} random-walk state(s) for the static "
                         "road height its travel sensors see (the warp). "
                         if road_states.get("lqr") else
                         "the LQR knows no road (no sensor of " + ESTIMATED_SET + " sees a "
                         "static road height on this car). ")
                      + "The filter expects the unknown slopes "
                      "(the front wheels' in wheelbase mode, every wheel's for the LQR) "
                      "of an ISO 8608 class C road at 20 m/s and, on a previewed slope, an "
                      "error of "
                      f"{DEFAULT_PREVIEW_ERROR:.0%} of the road's (an assumption); sensor "
                      "noise suspctl.implement.DEFAULT_NOISE in the filter, none on the "
                      "road (the loss is the estimator's dynamics, not its noise). The "
                      "same gains as the ideal design, not re-tuned.")
    if unmeasurable:
        damped = any(c.tyre_damping > 0 for c in s["params"].corners.values())
        rep.text(f"{label} car, sensor sets {', '.join(unmeasurable)}: "
                 + "; ".join(sorted(set(unmeasurable.values())))
                 + (" (the tyres are damped, so the wheel's acceleration depends on the "
                    "road's velocity, which this displacement-input model does not give)."
                    if damped else "."))


def nonlinear_limits(params) -> Limits:
    k = min(c.spring_stiffness for c in params.corners.values())
    return Limits(lift_off=True, compression_stop=Stop(STOP_CLEARANCE, 10 * k),
                  rebound_stop=Stop(STOP_CLEARANCE, 10 * k))


def travel_note(key: str, value: float) -> str:
    """The note on a linear peak travel past the stops (the car cannot reach it)."""
    if key != "peak_travel" or value <= STOP_CLEARANCE:
        return ""
    return (f"linear travel {value:.3g} m is past the {STOP_CLEARANCE * 1e3:g} mm stops: "
            "the car cannot reach it (the stops hold it); see nonlinear.linear_holds, "
            "the same design on the nonlinear car with its stops")


def nonlinear_peak(s, design, road_name, linear) -> float:
    """Peak |heave_acc| on the nonlinear car at the same steps as ``linear``."""
    params, kw, road = s["params"], s["road_kw"], ROADS[road_name]
    lim = nonlinear_limits(params)
    if design is None:
        nl = nonlinear_simulate(params, road, linear.t, limits=lim, **kw)
        return float(np.abs(nl["heave_acc"]).max())
    mpc = design if isinstance(design, PreviewMpc) else \
        PreviewMpc(design, max(HORIZON, design.info["preview_time_s"]), MpcLimits(force=1e9))
    t = time_vector(s["duration"][road_name], s["dt"])
    nl = mpc.simulate_nonlinear(params, road, t, lim, substeps=s["substeps"], fine=True, **kw)
    return float(np.abs(nl["heave_acc"]).max())


UNITS = {"rms_heave_acc": "m/s²", "peak_heave_acc": "m/s²", "peak_travel": "m",
         "peak_force": "N", "peak_tyre_load_ratio": "-", "within_limits": "-",
         "nonlinear.linear_holds": "-"}


def main(out_dir="reports", fast: bool = False):
    rep = Report(STUDY, "Preview control and constrained MPC: what seeing the road buys",
                 "suspctl study of issue 23 (no published figures)", seed=SEED, summary=[
                     "Passive, discrete LQR, preview LQR (0.3 s look-ahead; wheelbase-only on "
                     "the full car) and the constrained preview MPC on the 002 quarter car "
                     "and the 001 full car, over a 50 mm bump, a 50 mm pothole and an ISO "
                     "8608 class C road, each active family tuned to one limit set; the "
                     "preview swept from 0 to 0.5 s; verdicts on the nonlinear car; the "
                     "MPC's per-step solve times."])
    rep.add_assumptions([
        f"Limit set (every design, peaks on the road): |travel| <= {TRAVEL} m, "
        f"|force| <= {FORCE:g} N, dynamic tyre load < static (ratio < 1). The MPC holds "
        f"|force| <= {FORCE:g} N and |force rate| <= {RATE:g} N/s hard and keeps travel "
        f"<= {0.95 * TRAVEL:g} m and tyre load <= {TYRE} x static soft (quadratic penalty "
        "1e6; the margins leave room for the soft excess).",
        "Tuning, as the comparison's: each active family is one-parameter, its comfort "
        "scale (the weight on every body acceleration, 1/(m/s²)², range "
        f"{BOUNDS[0]:g}-{BOUNDS[1]:g}), tuned by suspctl.design.tune_to_limits (log grid, "
        "bisection next to the first infeasible member, or narrowing an interior comfort "
        "optimum between its neighbours) on the rough road; the member "
        "kept is the most comfortable (RMS body acceleration) whose peaks there meet the "
        "limit set. Passive has nothing to tune. The bump and the pothole are stress "
        "cases (the same designs, checked, not re-tuned): at 15 m/s both lift a wheel of "
        "the passive car, so no tuning could meet the limit set on them.",
        "Roads: 50 mm x 2 m cosine bump and 50 mm x 1 m cosine pothole at 5 m, ISO 8608 "
        f"class C (seed {SEED}, 5 m fade-in); quarter car at {SPEED:g} m/s, full car at "
        "wheelbase / 0.16 s (rear delay 8 samples of 20 ms), both tracks the same.",
        "Cost: each discrete design minimises the continuous cost integrated over every "
        "sample with the force held and the road linear within the sample "
        "(suspctl.design.preview.model.sample_cost, Van Loan's method, as MATLAB's "
        "lqrd, with the road's slope added); weighting the outputs at the sample instants "
        "alone let a comfort-weighted design null the body acceleration at the samples and "
        "leave it between them. A previewed road's slope within the current sample is "
        "known, so its cross terms with the state and the force shape the preview gains. "
        "A family whose comfort still improves at the top of its comfort range "
        "('the family's reach' below) is held there by its sample time and structure, not "
        "by the limit set.",
        f"Sampling: the controllers run at 10 ms (quarter) and 20 ms (full car); the car is "
        f"integrated exactly at {PLANT_STEP * 1e3:g} ms on the road itself (the pothole "
        "lasts 67 ms: 33 steps), so every figure is at the car's steps, not only at the "
        "controller's samples; a peak body acceleration also counts each sample's value "
        "just before the held force steps (the acceleration jumps there); each car's section "
        "gives how far that peak is from a run at a 16 times finer step.",
        f"Nonlinear car: tyre lift-off and {STOP_CLEARANCE * 1e3:g} mm stops (10 x the "
        "softest spring); the "
        f"linear verdict holds when the nonlinear peak body acceleration is within "
        f"{HOLDS:.0%} of the linear one.  Discrete designs run on it through the MPC's "
        "co-simulation (LQR and preview LQR: the MPC with no active limit, which equals "
        f"them), at the same {PLANT_STEP * 1e3:g} ms steps.",
    ])
    for label in ("quarter", "full"):
        s = setup(label, fast)
        ds = tuned_designs(label, s)
        rep.section(f"{label} car")
        rows, tuning = [], []
        solve, ideal_rms = [], {}
        for name, (_d, tuned) in ds.items():
            if tuned is not None:
                rep.compare(f"{label}.{name}.limit_scale", f"{label} car, {name}: tuned "
                            "comfort scale", "-", tuned.scale,
                            note=("on a search bound; " if tuned.on_bound else "")
                            + f"stopped by: {stop_text(tuned)}")
            c = tuned.check if tuned is not None else None
            tuning.append((name, "—" if tuned is None else tuned.scale, stop_text(tuned),
                           "—" if tuned is None else len(tuned.history),
                           "—" if tuned is None else ("within" if tuned.within else
                                                      "outside: " + ", ".join(c.failing))))
        for road_name in ROADS:
            for name, (d, _tuned) in ds.items():
                res, R, _t = run(s, d, road_name)
                if name == "mpc":
                    solve.append(res.solve_times)
                    if res.events:
                        rep.text(f"{label} {road_name}: {len(res.events)} MPC steps unsolved "
                                 f"(first at t = {res.events[0]['t']:.3f} s: "
                                 f"{res.events[0]['fallback']}).")
                vals = metrics(res, R, s["params"])
                lin = float(np.abs(res["heave_acc"]).max())  # at the steps, as the nonlinear
                nl = nonlinear_peak(s, d, road_name, res)
                vals["nonlinear.linear_holds"] = float(abs(nl - lin) <= HOLDS * lin)
                base = f"{label}.{road_name}.{name}"
                for key, v in vals.items():
                    rep.compare(f"{base}.{key}", f"{label} car, {road_name}, {name}: {key}",
                                UNITS[key], v, None, note=travel_note(key, v))
                rows.append((road_name, name, *(round(vals[k], 4) for k in UNITS)))
                if road_name == "rough":
                    ideal_rms[name] = vals["rms_heave_acc"]
        rep.table(["design", "tuned comfort scale [-]", "tuning stopped by", "members tried",
                   f"limits ({TUNING_ROAD} road)"], tuning,
                  caption=f"{label} car: each active family tuned to the limit set (travel "
                          f"{TRAVEL} m, force {FORCE:g} N, tyre-load ratio < 1) on the "
                          f"{TUNING_ROAD} road; 'stopped by' says why its search ended: a limit the nearest "
                          "member tried beside it breaks, an interior comfort optimum, or "
                          "the end of the comfort range.")
        rep.table(["road", "design", "RMS heave acc [m/s²]", "peak heave acc [m/s²]",
                   "peak travel [m]", "peak force [N]", "peak tyre ratio [-]", "within limits",
                   "nonlinear holds"], rows, caption=f"{label} car: every tuned design on "
                                                    "every road. A peak travel above "
                                                    f"{STOP_CLEARANCE:g} m is past the "
                                                    "stops: the linear car only, which "
                                                    "the real one cannot reach ("
                                                    "'nonlinear holds' has it on the "
                                                    "car with its stops).")
        worst, where = peak_step_error(s, ds)
        rep.text(f"{label} car: the peak body accelerations above, at the car's "
                 f"{PLANT_STEP * 1e3:g} ms steps with the left limits before each force "
                 f"update, are within {worst:.2%} of the same runs at "
                 f"{PLANT_STEP / FINER * 1e3:g} ms (largest: {where}; the linear sampled "
                 "designs on the bump and the pothole).")
        st = np.concatenate(solve)
        rep.compare(f"{label}.mpc.solve_median_wall_s", f"{label} car MPC: median solve time",
                    "s", float(np.median(st)), None)
        rep.compare(f"{label}.mpc.solve_p99_wall_s", f"{label} car MPC: 99th percentile solve "
                    "time", "s", float(np.percentile(st, 99)), None)
        # the preview sweep at the tuned preview LQR's comfort scale: expected cost under
        # white road slope, and the bump's peaks (at the car's steps)
        scale = ds["preview"][1].scale
        sweep = []
        for Tp in SWEEP:
            d = preview_lqr_design(s["model"], weights(label, scale), FORCE_WEIGHT, s["dt"],
                                   preview_time=Tp)
            r, _R, _t = run(s, d, "bump")
            sweep.append((Tp, round(d.expected_cost(), 5),
                          round(float(np.abs(r["heave_acc"]).max()), 4),
                          round(max(float(np.abs(r[f]).max()) for f in d.actuators), 1)))
        d0 = preview_lqr_design(s["model"], weights(label, scale), FORCE_WEIGHT, s["dt"],
                                preview_time=0.0)
        tau = d0.info["slowest_time_constant_s"]
        costs = [row[1] for row in sweep]
        rises = any(b > a * (1 + 1e-9) for a, b in itertools.pairwise(costs))
        last = 1 - costs[-1] / costs[-2]
        rep.table(["preview [s]", "expected cost per sample (unit slope variance)",
                   "bump peak heave acc [m/s²]", "bump peak force [N]"], sweep,
                  caption=f"{label} car, the preview LQR at its tuned comfort scale "
                          f"{scale:.3g}: the expected cost "
                          + ("rises somewhere" if rises else "never rises") + " with preview;"
                          f" from {SWEEP[-2]:g} to {SWEEP[-1]:g} s it falls by {last:.2%}. "
                          f"Sample i's gain decays as ρ^i, ρ the closed loop's spectral "
                          f"radius (slowest time constant τ = {tau:.3f} s): the cost levels "
                          "off once the preview is a few τ long.")
        add_implementation(rep, label, s, ds, ideal_rms)
    return rep.write(out_dir)


if __name__ == "__main__":
    main()
