"""Batched closed-loop road-step responses of PD/PID gains, and their figures.

These are the figures a gain is judged by: RMS over a window, overshoot, settling time,
peak force and force rate.

The final value of each loop's response is its DC gain times the step (from the model);
the settling rule is :func:`suspctl.analysis.metrics.settling`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...analysis.metrics import rms as rms_metric
from ...analysis.metrics import step_metrics
from ...closedloop import closed_loop_batch
from ...docstrings import fill_doc
from ...errors import unknown
from ...plants.silent import silent_modes
from ...signals import road_inputs_of
from ...sim import simulate_batch, time_vector
from .controller import pid_matrices

__all__ = ["step_response_metrics"]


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


# The road step both the gain sweep and the PD tuning judge a loop by.
_step_test = fill_doc(step="""
    step_input : str
        Road input stepped by ``step_height`` [m] at t = 0.
    step_height : float
        Step height [m].
    window : (float, float)
        Simulation and RMS window [s].
    """)
