"""PID/PD control with a filtered derivative, parametric studies and tuning by minimum
RMS of the indicial (step) response (study 004).

The controller acts on one measured signal ``e`` (regulated to zero):

    command = -(Kp e + Ki ∫e dt + Kd s/(τ s + 1) e)

and the command is distributed to the actuators by a fixed vector (``output_map``),
e.g. ``[1]`` for the quarter car's ``force`` or the roll column of the
input-decoupling transformation ``[1/T, -1/T]`` when the command is a roll torque.
The derivative is filtered by a first-order lag of time constant ``tau`` [s] (004's
lead-lag block), which also keeps the loop proper.

Tuning (:func:`tune_pd`) minimises the RMS of the response ``response`` to a step of
``step_height`` on ``step_input`` over a stated window, subject to overshoot and
settling-time limits on that response (classical step metrics by
:func:`control.step_info`, via :func:`suspctl.analysis.step_metrics`), enforced as
constraints of :func:`scipy.optimize.differential_evolution`, whose whole population
is simulated at once (:func:`suspctl.closedloop.closed_loop_batch`,
:func:`suspctl.simulate_batch`).  No feasible gains -> :class:`SpecNotMetError`
naming the failing spec and the best value reached.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from ..analysis.metrics import rms as rms_metric
from ..analysis.metrics import step_metrics
from ..closedloop import closed_loop_batch
from ..errors import SpecNotMetError, unknown
from ..sim import simulate_batch, time_vector
from .result import DesignResult, finish

__all__ = ["pid_controller", "pid_matrices", "PidStudy", "pid_sweep", "tune_pd", "step_response_metrics"]


def _check_gain(name: str, value: float) -> float:
    v = float(value)
    if not (np.isfinite(v) and v >= 0):
        raise ValueError(f"{name} = {value!r}: must be finite and >= 0")
    return v


def pid_matrices(kp, ki, kd, tau: float):
    """Stacked state-space matrices of ``-(kp + ki/s + kd s/(tau s + 1))`` for arrays
    of gains (the same structure for all: an integrator state when any ki > 0, a
    filter state when any kd > 0).  Returns (A, B, C, D) with shapes (N, q, q) ...
    (N, 1, 1)."""
    kp, ki, kd = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (kp, ki, kd))
    N = max(kp.size, ki.size, kd.size)
    kp, ki, kd = (np.broadcast_to(x, (N,)) for x in (kp, ki, kd))
    has_i, has_d = bool(np.any(ki > 0)), bool(np.any(kd > 0))
    q = int(has_i) + int(has_d)
    A = np.zeros((N, q, q))
    B = np.zeros((N, q, 1))
    C = np.zeros((N, 1, q))
    D = np.zeros((N, 1, 1))
    D[:, 0, 0] = -kp
    k = 0
    if has_i:  # x_i' = e ; command -= ki x_i
        B[:, k, 0] = 1.0
        C[:, 0, k] = -ki
        k += 1
    if has_d:  # x_d' = (e - x_d)/tau ; derivative estimate (e - x_d)/tau
        A[:, k, k] = -1.0 / tau
        B[:, k, 0] = 1.0 / tau
        C[:, 0, k] = kd / tau
        D[:, 0, 0] -= kd / tau
    return A, B, C, D


def pid_controller(kp: float, ki: float = 0.0, kd: float = 0.0, tau: float = 0.005,
                   measurement: str = "travel", actuators=("force",), output_map=None,
                   name: str = "pid") -> control.StateSpace:
    """PID controller with filtered derivative as a named state space.

    Parameters
    ----------
    kp, ki, kd : float
        Gains in actuator units per measurement unit (e.g. N/m, N/(m·s), N·s/m for a
        travel measurement and a force, or N·m/rad ... for a roll-torque command).
    tau : float
        Derivative filter time constant [s].
    measurement : str
        Plant output regulated to zero.
    actuators : sequence of str
        Plant force inputs driven.
    output_map : array_like, optional
        Actuator force per unit command (default: 1 for each actuator).
    """
    kp, ki, kd = (_check_gain(n, v) for n, v in (("kp", kp), ("ki", ki), ("kd", kd)))
    if not (np.isfinite(tau) and tau > 0):
        raise ValueError(f"tau = {tau!r}: must be finite and > 0 [s]")
    actuators = list(actuators)
    m = np.ones(len(actuators)) if output_map is None else np.asarray(output_map, dtype=float)
    if m.shape != (len(actuators),):
        raise ValueError(f"output_map must have one entry per actuator {actuators}")
    A, B, C, D = (x[0] for x in pid_matrices(kp, ki, kd, tau))
    states = (["integral"] if ki > 0 else []) + (["derivative_filter"] if kd > 0 else [])
    return control.ss(A, B, m[:, None] @ C, m[:, None] @ D, inputs=[measurement],
                      outputs=actuators, states=states, name=name)


def _step_inputs(plant, step_input: str, height: float, t: np.ndarray) -> np.ndarray:
    roads = [n for n in plant.input_labels if n.startswith("road")]
    if step_input not in roads:
        raise unknown("road input", step_input, roads)
    u = np.zeros((len(roads), t.size))
    u[roads.index(step_input)] = height
    return u


def step_response_metrics(t, y, window, settling_threshold=0.02):
    """RMS over ``window``, overshoot [%] and settling time [s] of each row of y
    (a response to a step at t = 0); non-settling responses get inf."""
    y = np.atleast_2d(y)
    rms = np.atleast_1d(rms_metric(t, y, window))
    over = np.full(y.shape[0], np.inf)
    settle = np.full(y.shape[0], np.inf)
    for k in range(y.shape[0]):
        if not np.all(np.isfinite(y[k])):
            continue
        try:
            with np.errstate(invalid="ignore", divide="ignore"):
                m = step_metrics(t, y[k], settling_threshold=settling_threshold)
        except ValueError:
            continue
        over[k], settle[k] = m.overshoot_pct, m.settling_time
    return rms, over, settle


class _Evaluator:
    """Batched closed-loop step responses for arrays of gains (cached per batch)."""

    def __init__(self, plant, measurement, actuators, output_map, response, step_input,
                 height, window, tau, dt, settling_threshold, ki):
        self.plant, self.measurement = plant, measurement
        self.actuators, self.map = list(actuators), np.asarray(output_map, dtype=float)
        self.response, self.tau = response, tau
        self.window, self.threshold, self.ki = window, settling_threshold, ki
        self.t = time_vector(window[1], dt)
        self.u = _step_inputs(plant, step_input, height, self.t)
        self.evaluations = 0
        self._key, self._val = None, None

    def __call__(self, kp, kd, ki=None):
        ki = self.ki if ki is None else ki
        key = (np.asarray(kp).tobytes(), np.asarray(kd).tobytes(), np.asarray(ki).tobytes())
        if key == self._key:
            return self._val
        if np.size(kp) == 0:  # differential_evolution may ask for an empty population
            empty = np.zeros(0)
            return empty, empty, empty, np.zeros(0, bool)
        A, B, C, D = pid_matrices(kp, ki, kd, self.tau)
        Cm = self.map[None, :, None] * C  # (N, a, q)
        Dm = self.map[None, :, None] * D
        batch = closed_loop_batch(self.plant, A, B, Cm, Dm, [self.measurement], self.actuators)
        stable = np.linalg.eigvals(batch.A).real.max(axis=1) < 0
        y = simulate_batch(batch, self.t, self.u, outputs=[self.response])[self.response]
        y = np.where(stable[:, None] & np.isfinite(y), y, 0.0)  # unstable: judged below
        rms, over, settle = step_response_metrics(self.t, y, self.window, self.threshold)
        rms, over, settle = (np.where(stable, v, np.inf) for v in (rms, over, settle))
        self.evaluations += len(stable)
        self._key, self._val = key, (rms, over, settle, stable)
        return self._val


@dataclass(frozen=True)
class PidStudy:
    """Parametric study of one gain (004 figs. 10-12).

    Attributes
    ----------
    gain : str
        "kp", "ki" or "kd".
    values : ndarray
    rms, overshoot_pct, settling_time : ndarray
        Of the step response, per value (inf where unstable or never settled).
    stable : ndarray of bool
    base : dict
        The other gains, held fixed.
    """

    gain: str
    values: np.ndarray
    rms: np.ndarray
    overshoot_pct: np.ndarray
    settling_time: np.ndarray
    stable: np.ndarray
    base: dict


def pid_sweep(plant, gain: str, values, *, measurement: str, actuators, output_map=None,
              response: str, step_input: str, step_height: float = 0.1,
              window=(0.0, 3.0), base=None, tau: float = 0.005, dt: float = 1e-3,
              settling_threshold: float = 0.02) -> PidStudy:
    """Sweep one gain (others at ``base``, default 0) and record the step metrics."""
    if gain not in ("kp", "ki", "kd"):
        raise ValueError(f"gain = {gain!r}: must be 'kp', 'ki' or 'kd'")
    base = {"kp": 0.0, "ki": 0.0, "kd": 0.0, **(base or {})}
    values = np.asarray(values, dtype=float)
    gains = {k: np.full(values.size, v) for k, v in base.items()}
    gains[gain] = values
    out_map = np.ones(len(actuators)) if output_map is None else output_map
    ev = _Evaluator(plant, measurement, actuators, out_map, response, step_input, step_height,
                    window, tau, dt, settling_threshold, 0.0)
    rms, over, settle, stable = ev(gains["kp"], gains["kd"], gains["ki"])
    return PidStudy(gain, values, rms, over, settle, stable,
                    {k: v for k, v in base.items() if k != gain})


def tune_pd(plant, *, measurement: str, actuators, output_map=None, response: str,
            step_input: str, step_height: float = 0.1, window=(0.0, 3.0),
            overshoot_max: float = 5.0, settling_max: float = 2.0,
            settling_threshold: float = 0.02, bounds=((1.0, 1e6), (1.0, 1e6)),
            ki: float = 0.0, tau: float = 0.005, dt: float = 1e-3, seed: int = 0,
            maxiter: int = 60, popsize: int = 12, name: str = "pd") -> DesignResult:
    """PD gains minimising the RMS of a step response under overshoot/settling limits.

    Parameters
    ----------
    plant : control.StateSpace
    measurement : str
        Plant output the PD regulates (e.g. ``"roll"``).
    actuators, output_map
        Where the PD command goes (see :func:`pid_controller`).
    response : str
        Output whose step response is judged (often the measurement itself).
    step_input : str
        Road input stepped by ``step_height`` [m] at t = 0.
    window : (float, float)
        Simulation and RMS window [s].
    overshoot_max : float
        Overshoot limit [%] (classical, relative to the final value).
    settling_max : float
        Settling-time limit [s] (band ``settling_threshold`` of the final value).
    bounds : ((kp_min, kp_max), (kd_min, kd_max))
        Search ranges (searched on a log scale).
    ki : float
        A fixed integral gain (0: PD).
    seed : int
        Seed of the differential evolution (same seed -> same gains).

    Returns
    -------
    DesignResult
        ``gains = {"kp", "kd", "ki", "tau"}``; ``info`` holds the objective, the metrics,
        the evaluation count, wall time and whether a bound is active.

    Raises
    ------
    SpecNotMetError
        If no gains in the bounds meet the specs; names the spec and the best value.
    """
    lo = np.log10([b[0] for b in bounds])
    hi = np.log10([b[1] for b in bounds])
    if np.any(~np.isfinite(lo)) or np.any(~np.isfinite(hi)) or np.any(hi <= lo):
        raise ValueError(f"bounds = {bounds!r}: need 0 < lower < upper, finite")
    actuators = list(actuators)
    out_map = np.ones(len(actuators)) if output_map is None else np.asarray(output_map, float)
    ev = _Evaluator(plant, measurement, actuators, out_map, response, step_input, step_height,
                    window, tau, dt, settling_threshold, ki)

    def unpack(x):  # DE passes (2, S) arrays when vectorized
        x = np.asarray(x, dtype=float)
        x = x[:, None] if x.ndim == 1 else x
        return 10.0 ** x[0], 10.0 ** x[1]

    def objective(x):
        kp, kd = unpack(x)
        rms = ev(kp, kd)[0]
        return np.where(np.isfinite(rms), rms, 1e6)

    def constraints(x):
        kp, kd = unpack(x)
        _, over, settle, _ = ev(kp, kd)
        return np.vstack([np.minimum(over, 1e6), np.minimum(settle, 1e6)])

    start = time.perf_counter()
    res = differential_evolution(
        objective, bounds=list(zip(lo, hi)), seed=seed, maxiter=maxiter, popsize=popsize,
        tol=1e-8, polish=False, vectorized=True, updating="deferred",
        # "settling < settling_max" is strict: settling times sit on the sample grid
        constraints=[NonlinearConstraint(constraints, [-np.inf, -np.inf],
                                         [overshoot_max, settling_max - 0.5 * dt])],
    )
    wall = time.perf_counter() - start
    kp, kd = (float(v) for v in 10.0 ** res.x)
    r_, o_, s_, st_ = ev(np.array([kp]), np.array([kd]))
    rms, over, settle, stable = float(r_[0]), float(o_[0]), float(s_[0]), bool(st_[0])
    feasible = stable and over <= overshoot_max + 1e-9 and settle < settling_max
    if not feasible:
        failing = []
        pop = 10.0 ** res.population
        _, pov, pst, _ = ev(pop[:, 0], pop[:, 1])
        if over > overshoot_max:
            failing.append(f"overshoot <= {overshoot_max:g} % (lowest reached "
                           f"{np.nanmin(pov):.3g} %)")
        if settle >= settling_max:
            failing.append(f"settling time < {settling_max:g} s (shortest reached "
                           f"{np.nanmin(pst):.3g} s)")
        if not stable:
            failing.append("closed-loop stability")
        raise SpecNotMetError(
            f"no PD gains in {bounds} meet the specs for {response!r} after a "
            f"{step_height:g} m step on {step_input!r}: " + "; ".join(failing)
            + f"; best point kp={kp:.4g}, kd={kd:.4g}")
    controller = pid_controller(kp, ki, kd, tau, measurement, actuators, out_map, name=name)
    at_bound = {
        "kp": "lower" if np.isclose(res.x[0], lo[0], atol=1e-3) else
              "upper" if np.isclose(res.x[0], hi[0], atol=1e-3) else None,
        "kd": "lower" if np.isclose(res.x[1], lo[1], atol=1e-3) else
              "upper" if np.isclose(res.x[1], hi[1], atol=1e-3) else None,
    }
    info = {
        "objective": f"RMS of {response} over {window} s after a {step_height} m step on "
                     f"{step_input}",
        "rms": rms, "overshoot_pct": over, "settling_time": settle,
        "evaluations": ev.evaluations, "wall_s": wall, "seed": seed,
        "bound_active": at_bound, "measurement": measurement,
        "loop": f"PD on {measurement} -> {actuators} (map {out_map.tolist()})",
    }
    return finish(name, plant, controller, {"kp": kp, "kd": kd, "ki": ki, "tau": tau}, info)
