"""PD tuning by minimum RMS of the indicial (step) response (study 004).

Tuning (:func:`tune_pd`) minimises the RMS of the response ``response`` to a step of
``step_height`` on ``step_input`` over a stated window, subject to overshoot and
settling-time limits on that response (classical step metrics by
:func:`control.step_info`, via :func:`suspctl.analysis.step_metrics`, with the final
value from each loop's DC gain and the library's one settling rule) and, optionally,
limits on the peak actuator force and force rate of the same response, enforced as
constraints of :func:`scipy.optimize.differential_evolution`, whose whole population
is simulated at once (:func:`suspctl.closedloop.closed_loop_batch`,
:func:`suspctl.simulate_batch`).  No feasible gains -> :class:`SpecNotMetError`
naming the failing spec and the best value reached.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from ...errors import IncompatibleModelError, SpecNotMetError, unknown
from ...model import as_plant
from ..result import DesignResult, finish
from .controller import pid_controller
from .step import _Batch, _Evaluator, _step_test

__all__ = ["tune_pd", "ON_BOUND_REL", "LIMIT_MARGIN"]


def _polish(x0, objective, constraints, upper, lo, hi) -> np.ndarray:
    """SLSQP from the evolution's best point on the log gains; returns the better of
    the two feasible points (the start when the refinement fails or is infeasible)."""
    from scipy.optimize import minimize

    scale = np.asarray(upper, dtype=float)
    f0 = float(objective(x0)[0])

    def slack(x):  # >= 0 where feasible, scaled by each limit
        return 1.0 - constraints(x)[:, 0] / scale

    def target(x):  # SLSQP meets its constraints to ~1e-6: aim a little inside
        return slack(x) - LIMIT_MARGIN

    def feasible(x):
        return bool(np.all(slack(x) >= -1e-9))

    try:
        res = minimize(lambda x: float(objective(x)[0]) / f0, x0, method="SLSQP",
                       bounds=list(zip(lo, hi)), constraints=[{"type": "ineq", "fun": target}],
                       options={"maxiter": 50, "ftol": 1e-10, "eps": 1e-6})
    except (ValueError, FloatingPointError):  # pragma: no cover - keep the DE point
        return x0
    x = np.clip(res.x, lo, hi)
    if np.all(np.isfinite(x)) and feasible(x) and float(objective(x)[0]) < f0:
        return x
    return x0


ON_BOUND_REL = 0.01
"""A tuned gain within this fraction of a search bound is reported as on the bound."""

LIMIT_MARGIN = 1e-6
"""Relative margin by which :func:`tune_pd` stays inside each limit it is given."""


def _bound_side(value: float, lo: float, hi: float) -> str | None:
    if abs(value - lo) <= ON_BOUND_REL * lo:
        return "lower"
    if abs(value - hi) <= ON_BOUND_REL * hi:
        return "upper"
    return None


def _check_signals(plant, measurement, response, actuators, step_input) -> None:
    """Refuse, by name, signals the plant does not have (before any simulation)."""
    outputs, inputs = list(plant.output_labels), list(plant.input_labels)
    for what, name in (("measurement", measurement), ("response", response)):
        if name not in outputs:
            if name in ("heave", "pitch", "roll") and any(
                    n.startswith("road_vel") for n in inputs):
                raise IncompatibleModelError(
                    f"the PD's {what} {name!r} is an absolute position, which a "
                    "velocity-form plant does not output: use the displacement form "
                    "(car_model(params, road='displacement')) or a travel / rate signal")
            raise unknown(f"{what} (plant output)", name, outputs)
    for a in actuators:
        if a not in inputs:
            raise unknown("actuator (plant input)", a, [n for n in inputs if
                                                        n.startswith("force")])
    if step_input.startswith("road_vel"):
        raise IncompatibleModelError(
            f"a road step on {step_input!r} would be a step in road velocity (a ramp in "
            "height), not the step the tuning rule judges: tune on the displacement form "
            "(car_model(params, road='displacement')), whose road inputs are heights")


@_step_test
def tune_pd(model, *, measurement: str, actuators, output_map=None, response: str,
            step_input: str, step_height: float = 0.1, window=(0.0, 3.0),
            overshoot_max: float = 5.0, settling_max: float = 2.0,
            settling_threshold: float = 0.02, force_max: float | None = None,
            force_rate_max: float | None = None, bounds=((1.0, 1e6), (1.0, 1e6)),
            ki: float = 0.0, tau: float = 0.005, dt: float = 1e-3, seed: int = 0,
            maxiter: int = 60, popsize: int = 12, polish: bool = True, progress: bool = True,
            name: str = "pd") -> DesignResult:
    """PD gains minimising the RMS of a step response under overshoot, settling and
    (optionally) actuator-force limits.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, or a bare named plant.
    measurement : str
        Plant output the PD regulates (e.g. ``"roll"``).
    actuators : sequence of str
        Force inputs the PD command drives.
    output_map : array_like, optional
        Actuator force per unit command (default 1 each; see :func:`pid_controller`).
    response : str
        Output whose step response is judged (often the measurement itself).
    {step}
    overshoot_max : float
        Overshoot limit [%] (classical, relative to the final value).
    settling_max : float
        Settling-time limit [s] (band ``settling_threshold`` of the final value, final
        value from the loop's DC gain; a response not settled within the window, with
        the default tail of :func:`suspctl.analysis.metrics.settling`, is infeasible).
    settling_threshold : float
        Settling band as a fraction of the final value.
    force_max : float, optional
        Limit on the peak |actuator force| of the step response [N] (every actuator).
        With an ideal actuator the RMS keeps falling as the gains grow, so without a
        force limit the optimum sits on the search bound.
    force_rate_max : float, optional
        Limit on the peak |d force / dt| of the step response [N/s].
    bounds : ((kp_min, kp_max), (kd_min, kd_max))
        Search ranges (searched on a log scale).
    ki : float
        A fixed integral gain (0: PD).
    tau : float
        Derivative filter time constant [s].
    dt : float
        Simulation step [s].
    seed : int
        Seed of the differential evolution (same seed -> same gains).
    maxiter : int
        Generations of the differential evolution.
    popsize : int
        Its population size multiplier (scipy's ``popsize``).
    polish : bool
        Refine the evolution's best point by SLSQP on the log gains (kept only if it is
        feasible and lowers the RMS), so that an optimum on a bound or on a constraint
        is found to well within 1 % rather than wherever the population stopped.
    progress : bool
        Show a tqdm progress bar (one tick per generation) when stderr is a terminal
        (never in a log or a pipe).
    name : str
        The design's name.

    Returns
    -------
    DesignResult
        ``gains = {"kp", "kd", "ki", "tau"}``; ``info`` holds the objective, the metrics
        (``rms``, ``overshoot_pct``, ``settling_time``, ``final_value``, ``peak_force``,
        ``peak_force_rate``), the limits, ``on_bound`` (True when a gain ends within 1 %
        of a search bound: then it is not an interior optimum), ``bound_active`` (which
        bound per gain), ``active_constraints`` (limits met within 1 %) and the
        evaluation count; ``timings`` the search (``"search_s"``) and the whole
        design (``"wall_s"``).

    Raises
    ------
    SpecNotMetError
        If no gains in the bounds meet the specs; names the spec and the best value.
    IncompatibleModelError
        A velocity-form plant (its road inputs are velocities, it has no absolute
        positions): the message names the displacement form as the fix.
    UnknownNameError
        A measurement, response or actuator the plant does not have.
    """
    t_design = time.perf_counter()
    plant = as_plant(model)
    lo = np.log10([b[0] for b in bounds])
    hi = np.log10([b[1] for b in bounds])
    if np.any(~np.isfinite(lo)) or np.any(~np.isfinite(hi)) or np.any(hi <= lo):
        raise ValueError(f"bounds = {bounds!r}: need 0 < lower < upper, finite")
    for label, lim in (("force_max", force_max), ("force_rate_max", force_rate_max)):
        if lim is not None and not (np.isfinite(lim) and lim > 0):
            raise ValueError(f"{label} = {lim!r}: must be finite and > 0 (or None: no limit)")
    actuators = list(actuators)
    _check_signals(plant, measurement, response, actuators, step_input)
    out_map = np.ones(len(actuators)) if output_map is None else np.asarray(output_map, float)
    ev = _Evaluator(plant, measurement, actuators, out_map, response, step_input, step_height,
                    window, tau, dt, settling_threshold, ki)

    def unpack(x):  # DE passes (2, S) arrays when vectorized
        x = np.asarray(x, dtype=float)
        x = x[:, None] if x.ndim == 1 else x
        return 10.0 ** x[0], 10.0 ** x[1]

    def objective(x):
        r = ev(*unpack(x))
        return np.where(np.isfinite(r.rms), r.rms, 1e6)

    # each limit is aimed at with a relative margin of LIMIT_MARGIN, so that a spec
    # evaluated on the tuned loop by another route (specs.py) passes at an active limit
    limits = [("overshoot", overshoot_max), ("settling", settling_max)]
    if force_max is not None:
        limits.append(("peak_force", float(force_max)))
    if force_rate_max is not None:
        limits.append(("peak_force_rate", float(force_rate_max)))
    limits = [(k, v * (1 - LIMIT_MARGIN)) for k, v in limits]

    def constraint_values(r: _Batch) -> list:
        values = {"overshoot": r.overshoot, "settling": r.settling,
                  "peak_force": r.peak_force, "peak_force_rate": r.peak_force_rate}
        return [values[k] for k, _ in limits]

    def constraints(x):
        return np.minimum(np.vstack(constraint_values(ev(*unpack(x)))), 1e12)

    bar = None
    if progress:
        from tqdm.auto import tqdm

        limit_text = "" if force_max is None else f", peak force <= {force_max:g} N"
        # disable=None: no bar when stderr is not a terminal (a log stays readable)
        bar = tqdm(total=maxiter, desc=f"tune_pd {name}{limit_text}", unit="gen", leave=False,
                   disable=None)

    def tick(intermediate_result):
        if bar is not None:
            bar.update(1)
            bar.set_postfix(rms=f"{intermediate_result.fun:.4g}", refresh=False)

    start = time.perf_counter()
    try:
        res = differential_evolution(
            objective, bounds=list(zip(lo, hi)), seed=seed, maxiter=maxiter, popsize=popsize,
            tol=1e-8, polish=False, vectorized=True, updating="deferred", callback=tick,
            constraints=[NonlinearConstraint(constraints, -np.inf, [v for _, v in limits])],
        )
    finally:
        if bar is not None:
            bar.close()
    x_best = np.asarray(res.x, dtype=float)
    if polish:
        x_best = _polish(x_best, objective, constraints, [v for _, v in limits], lo, hi)
    wall = time.perf_counter() - start
    kp, kd = (float(v) for v in 10.0 ** x_best)
    r = ev(np.array([kp]), np.array([kd]))
    got = {"overshoot": float(r.overshoot[0]), "settling": float(r.settling[0]),
           "peak_force": float(r.peak_force[0]), "peak_force_rate": float(r.peak_force_rate[0])}
    stable = bool(r.stable[0])
    failing_keys = [k for k, v in limits if not got[k] <= v * (1 + 1e-9)]
    if not stable or failing_keys:
        pop = 10.0 ** res.population
        best = dict(zip([k for k, _ in limits], constraint_values(ev(pop[:, 0], pop[:, 1]))))
        words = {"overshoot": ("overshoot <= {:g} %", "lowest reached {:.3g} %"),
                 "settling": ("settling time < {:g} s", "shortest reached {:.3g} s"),
                 "peak_force": ("peak force <= {:g} N", "lowest reached {:.4g} N"),
                 "peak_force_rate": ("peak force rate <= {:g} N/s", "lowest reached {:.4g} N/s")}
        failing = []
        for k in failing_keys:
            lim = dict(limits)[k] / (1 - LIMIT_MARGIN)
            spec, reached = words[k]
            failing.append(f"{spec.format(lim)} ({reached.format(np.nanmin(best[k]))})")
        if not stable:
            failing.append("closed-loop stability")
        raise SpecNotMetError(
            f"no PD gains in {bounds} meet the specs for {response!r} after a "
            f"{step_height:g} m step on {step_input!r}: " + "; ".join(failing)
            + f"; best point kp={kp:.4g}, kd={kd:.4g}")
    controller = pid_controller(kp, ki, kd, tau, measurement, actuators, out_map, name=name)
    at_bound = {"kp": _bound_side(kp, *bounds[0]), "kd": _bound_side(kd, *bounds[1])}
    active = [k for k, v in limits if got[k] >= (1 - ON_BOUND_REL) * v]  # within 1 %
    info = {
        "objective": f"RMS of {response} over {window} s after a {step_height} m step on "
                     f"{step_input}",
        "rms": float(r.rms[0]), "overshoot_pct": got["overshoot"],
        "settling_time": got["settling"], "final_value": float(r.final[0]),
        "peak_force": got["peak_force"], "peak_force_rate": got["peak_force_rate"],
        "overshoot_max": overshoot_max, "settling_max": settling_max,
        "force_max": force_max, "force_rate_max": force_rate_max, "bounds": tuple(bounds),
        "evaluations": ev.evaluations, "seed": seed,
        "on_bound": any(v is not None for v in at_bound.values()),
        "bound_active": at_bound, "active_constraints": active, "measurement": measurement,
        "loop": f"PD on {measurement} -> {actuators} (map {out_map.tolist()})",
    }
    return finish(name, plant, controller, {"kp": kp, "kd": kd, "ki": ki, "tau": tau}, info,
                  start=t_design, timings={"search_s": wall})
