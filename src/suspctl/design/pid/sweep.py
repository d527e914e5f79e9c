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
from dataclasses import dataclass, field

import control
import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution

from ...analysis.metrics import rms as rms_metric
from ...analysis.metrics import step_metrics
from ...closedloop import close_loop, closed_loop_batch
from ...docstrings import fill_doc
from ...errors import IncompatibleModelError, SpecNotMetError, UnstableSystemError, unknown
from ...model import as_plant
from ...plants.silent import silent_modes
from ...signals import road_inputs_of
from ...sim import simulate_batch, time_vector
from ..result import DesignResult, finish

__all__ = ["pid_controller", "pid_matrices", "PidStudy", "pid_sweep", "tune_pd", "step_response_metrics",
           "ON_BOUND_REL", "LIMIT_MARGIN"]


def _check_gain(name: str, value: float) -> float:
    v = float(value)
    if not (np.isfinite(v) and v >= 0):
        raise ValueError(f"{name} = {value!r}: must be finite and >= 0")
    return v


def pid_matrices(kp, ki, kd, tau: float):
    """Stacked state-space matrices of ``-(kp + ki/s + kd s/(tau s + 1))`` for arrays
    of gains (the same structure for all: an integrator state when any ki > 0, a
    filter state when any kd > 0).

    Parameters
    ----------
    kp : array_like
        Proportional gains (actuator unit per measurement unit, e.g. N/m).
    ki : array_like
        Integral gains (e.g. N/(m·s)).
    kd : array_like
        Derivative gains (e.g. N·s/m).
    tau : float
        Derivative filter time constant [s].

    Returns
    -------
    A, B, C, D : ndarray
        Shapes (N, q, q), (N, q, 1), (N, 1, q), (N, 1, 1).
    """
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
    name : str
        The controller's system name.

    Returns
    -------
    control.StateSpace
        Input ``measurement``; outputs ``actuators``.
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
    roads = road_inputs_of(plant.input_labels)
    if step_input not in roads:
        raise unknown("road input", step_input, roads)
    u = np.zeros((len(roads), t.size))
    u[roads.index(step_input)] = height
    return u


def step_response_metrics(t, y, window, settling_threshold=0.02, final=None, tail=None):
    """RMS over ``window``, overshoot [%] and settling time [s] of each row of y
    (a response to a step at t = 0), by :func:`suspctl.analysis.step_metrics`.

    Rows that have not settled (see :func:`suspctl.analysis.metrics.settling`,
    ``tail``) or have no final value get inf.

    Parameters
    ----------
    t : ndarray
        Times [s].
    y : ndarray, shape (N, len(t)) or (len(t),)
        Responses, one per row.
    window : (float, float)
        RMS window [s].
    settling_threshold : float
        Settling band as a fraction of the final value.
    final : array_like, optional
        Each row's final value from the model (the loop's DC gain times the step);
        without it the last sample is used.
    tail : float, optional
        Passed to :func:`suspctl.analysis.step_metrics`.

    Returns
    -------
    rms, overshoot_pct, settling_time : ndarray, shape (N,)
    """
    y = np.atleast_2d(y)
    rms = np.atleast_1d(rms_metric(t, y, window))
    over = np.full(y.shape[0], np.inf)
    settle = np.full(y.shape[0], np.inf)
    finals = (None,) * y.shape[0] if final is None else np.broadcast_to(final, y.shape[:1])
    for k in range(y.shape[0]):
        if not np.all(np.isfinite(y[k])):
            continue
        try:
            with np.errstate(invalid="ignore", divide="ignore"):
                m = step_metrics(t, y[k], final_value=finals[k],
                                 settling_threshold=settling_threshold, tail=tail)
        except ValueError:
            continue
        over[k], settle[k] = m.overshoot_pct, m.settling_time
    return rms, over, settle


@dataclass(frozen=True)
class _Batch:
    """Step-response figures of a batch of gains (all arrays of shape (N,))."""

    rms: np.ndarray
    overshoot: np.ndarray
    settling: np.ndarray
    stable: np.ndarray
    final: np.ndarray
    peak_force: np.ndarray
    peak_force_rate: np.ndarray


class _Evaluator:
    """Batched closed-loop step responses for arrays of gains (cached per batch).

    The final value of each loop's response is its DC gain times the step (from the
    model); the settling rule is :func:`suspctl.analysis.metrics.settling`."""

    def __init__(self, plant, measurement, actuators, output_map, response, step_input,
                 height, window, tau, dt, settling_threshold, ki):
        self.plant, self.measurement = plant, measurement
        self.actuators, self.map = list(actuators), np.asarray(output_map, dtype=float)
        self.response, self.tau = response, tau
        self.window, self.threshold, self.ki = window, settling_threshold, ki
        self.t = time_vector(window[1], dt)
        self.u = _step_inputs(plant, step_input, height, self.t)
        roads = road_inputs_of(plant.input_labels)
        self.i_step, self.height = roads.index(step_input), float(height)
        self.evaluations = 0
        self._memo: dict[tuple, tuple] = {}

    def __call__(self, kp, kd, ki=None) -> _Batch:
        """Figures of the loops with gains (kp, kd, ki); each gain triple is simulated
        once (differential evolution asks for the constraints and the objective of
        overlapping populations)."""
        ki = self.ki if ki is None else ki
        kp, kd, ki = np.broadcast_arrays(*(np.atleast_1d(np.asarray(v, float)) for v in (kp, kd, ki)))
        keys = [(a, b, c) for a, b, c in zip(kp.tolist(), kd.tolist(), ki.tolist())]
        todo = [i for i, k in enumerate(keys) if k not in self._memo]
        if todo:
            todo = list(dict.fromkeys(todo))
            new = self._simulate(kp[todo], kd[todo], ki[todo])
            for j, i in enumerate(todo):
                self._memo[keys[i]] = tuple(getattr(new, f)[j] for f in _Batch.__dataclass_fields__)
        rows = [self._memo[k] for k in keys]
        cols = list(zip(*rows)) if rows else [()] * len(_Batch.__dataclass_fields__)
        return _Batch(*(np.asarray(c, dtype=bool if f == "stable" else float)
                        for f, c in zip(_Batch.__dataclass_fields__, cols)))

    def _simulate(self, kp, kd, ki) -> _Batch:
        A, B, C, D = pid_matrices(kp, ki, kd, self.tau)
        Cm = self.map[None, :, None] * C  # (N, a, q)
        Dm = self.map[None, :, None] * D
        batch = closed_loop_batch(self.plant, A, B, Cm, Dm, [self.measurement], self.actuators)
        lam = silent_modes(batch.A, states=batch.states).eigenvalues(batch.A)
        stable = lam.real.max(axis=1) < 0  # the road-warp integrator by structure
        io = batch.output_index(self.response)
        final = np.full(len(stable), np.nan)
        if np.any(stable):  # DC gain D - C A^-1 B of the step's channel, stable loops only
            As, Bs = batch.A[stable], batch.B[stable][:, :, [self.i_step]]
            x = np.linalg.solve(As, Bs)[..., 0]
            final[stable] = self.height * (batch.D[stable][:, io, self.i_step]
                                           - np.einsum("nj,nj->n", batch.C[stable][:, io], x))
        sim = simulate_batch(batch, self.t, self.u, outputs=[self.response, *self.actuators])
        y = sim[self.response]
        ok = stable[:, None] & np.isfinite(y)
        y = np.where(ok, y, 0.0)  # unstable: judged below
        rms, over, settle = step_response_metrics(self.t, y, self.window, self.threshold,
                                                  final=np.where(stable, final, 0.0))
        forces = np.stack([sim[a] for a in self.actuators], axis=1)  # (N, a, T)
        forces = np.where(stable[:, None, None] & np.isfinite(forces), forces, np.inf)
        peak_force = np.abs(forces).max(axis=(1, 2))
        with np.errstate(invalid="ignore"):
            rate = np.abs(np.diff(forces, axis=2)).max(axis=(1, 2)) / (self.t[1] - self.t[0])
        rate = np.where(stable, rate, np.inf)
        rms, over, settle = (np.where(stable, v, np.inf) for v in (rms, over, settle))
        self.evaluations += len(stable)
        return _Batch(rms, over, settle, stable, final, peak_force, rate)


@dataclass(frozen=True)
class PidStudy:
    """Parametric study of one gain (004 figs. 10-12).

    A sweep has many loops; its ``controller`` and ``closed_loop`` are those of
    :attr:`best`, the swept value with the lowest RMS among the stable loops (the
    design the sweep points to).  When no swept value is stable they do not exist.

    Attributes
    ----------
    gain : str
        "kp", "ki" or "kd".
    values : ndarray
        The swept values of ``gain`` (its unit, e.g. N/m for kp on a travel).
    rms, overshoot_pct, settling_time : ndarray
        Of the step response, per value (inf where unstable or never settled).
    stable : ndarray of bool
        Closed-loop stability per value.
    base : dict
        The other gains, held fixed.
    peak_force : ndarray
        Peak |actuator force| of the step response [N] (inf where unstable).
    plant : control.StateSpace
        The plant the caller passed.
    measurement : str
        The output the PID regulates.
    actuators : tuple of str
        The force inputs it drives.
    output_map : ndarray
        Actuator force per unit command.
    tau : float
        Derivative filter time constant [s].
    timings : dict
        ``{"wall_s": seconds of the sweep}``.
    """

    gain: str
    values: np.ndarray
    rms: np.ndarray
    overshoot_pct: np.ndarray
    settling_time: np.ndarray
    stable: np.ndarray
    base: dict
    peak_force: np.ndarray
    plant: control.StateSpace
    measurement: str
    actuators: tuple
    output_map: np.ndarray
    tau: float
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def best(self) -> int:
        """Index of the stable value with the lowest RMS.

        Raises
        ------
        UnstableSystemError
            No swept value gives a stable loop.
        """
        if not np.any(self.stable):
            raise UnstableSystemError(
                f"no {self.gain} in the sweep gives a stable loop, so the study has no "
                "controller; sweep other values")
        return int(np.argmin(np.where(self.stable, self.rms, np.inf)))

    def controller_at(self, index: int) -> control.StateSpace:
        """The PID of one swept value.

        Parameters
        ----------
        index : int
            Position in :attr:`values`.

        Returns
        -------
        control.StateSpace
        """
        gains = {"kp": 0.0, "ki": 0.0, "kd": 0.0, **self.base,
                 self.gain: float(self.values[index])}
        return pid_controller(gains["kp"], gains["ki"], gains["kd"], self.tau,
                              self.measurement, self.actuators, self.output_map,
                              name=f"pid_{self.gain}_{index}")

    @property
    def controller(self) -> control.StateSpace:
        """The PID at :attr:`best`; a sweep without a stable loop has none (the
        attribute does not exist: ``AttributeError`` saying why)."""
        try:
            return self.controller_at(self.best)
        except UnstableSystemError as err:
            raise AttributeError(str(err)) from err

    @property
    def closed_loop(self) -> control.StateSpace:
        """The loop of :attr:`controller` on :attr:`plant` (absent, like it, when no
        swept value is stable)."""
        return close_loop(self.plant, self.controller, name=f"pid_{self.gain}_closed")

    def close(self, plant) -> control.StateSpace:
        """The PID at :attr:`best` closed on another plant with the same signals.

        Parameters
        ----------
        plant : control.StateSpace or CarModel
            The other plant.

        Returns
        -------
        control.StateSpace

        Raises
        ------
        UnstableSystemError
            No swept value gives a stable loop (there is no controller to close).
        """
        return close_loop(as_plant(plant), self.controller_at(self.best),
                          name=f"pid_{self.gain}_closed")


# The road step both the gain sweep and the PD tuning judge a loop by.
_step_test = fill_doc(step="""
    step_input : str
        Road input stepped by ``step_height`` [m] at t = 0.
    step_height : float
        Step height [m].
    window : (float, float)
        Simulation and RMS window [s].
    """)

@_step_test
def pid_sweep(model, gain: str, values, *, measurement: str, actuators, output_map=None,
              response: str, step_input: str, step_height: float = 0.1,
              window=(0.0, 3.0), base=None, tau: float = 0.005, dt: float = 1e-3,
              settling_threshold: float = 0.02) -> PidStudy:
    """Sweep one gain (others at ``base``, default 0) and record the step metrics.

    Parameters
    ----------
    model : CarModel or control.StateSpace
        The car, or a bare named plant.
    gain : {"kp", "ki", "kd"}
        The gain swept.
    values : array_like
        Its values (e.g. N/m, N/(m·s), N·s/m for a travel measurement).
    measurement : str
        Plant output the PID regulates.
    actuators : sequence of str
        Force inputs it drives.
    output_map : array_like, optional
        Actuator force per unit command (default 1 each).
    response : str
        Output whose step response is judged.
    {step}
    base : dict, optional
        The other gains (default 0).
    tau : float
        Derivative filter time constant [s].
    dt : float
        Simulation step [s].
    settling_threshold : float
        Settling band as a fraction of the final value.

    Returns
    -------
    PidStudy
    """
    start = time.perf_counter()
    plant = as_plant(model)
    if gain not in ("kp", "ki", "kd"):
        raise ValueError(f"gain = {gain!r}: must be 'kp', 'ki' or 'kd'")
    base = {"kp": 0.0, "ki": 0.0, "kd": 0.0, **(base or {})}
    values = np.asarray(values, dtype=float)
    gains = {k: np.full(values.size, v) for k, v in base.items()}
    gains[gain] = values
    out_map = np.ones(len(actuators)) if output_map is None else output_map
    ev = _Evaluator(plant, measurement, actuators, out_map, response, step_input, step_height,
                    window, tau, dt, settling_threshold, 0.0)
    r = ev(gains["kp"], gains["kd"], gains["ki"])
    return PidStudy(gain, values, r.rms, r.overshoot, r.settling, r.stable,
                    {k: v for k, v in base.items() if k != gain}, r.peak_force,
                    plant=plant, measurement=measurement, actuators=tuple(actuators),
                    output_map=np.asarray(out_map, dtype=float), tau=float(tau),
                    timings={"wall_s": time.perf_counter() - start})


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
