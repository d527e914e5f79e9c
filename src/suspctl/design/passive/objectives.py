"""Objectives and constraints of the passive GA: metrics of named outputs on a road.

Each is evaluated for a whole population at once.

The roads they are measured on:

* :class:`Bump` -- RMS of an output over a window after a bump, computed exactly
  without time stepping (:func:`suspctl.covariance.bump_energy`, Van Loan);
* a :class:`suspctl.scenario.Scenario` (built by :func:`TimeRoad`) -- RMS or peak over
  a simulated road (any profile, wheelbase delay, independent tracks), all designs in
  one :func:`suspctl.simulate_batch`;
* a Scenario with travel limits (built by :func:`NonlinearRoad`) -- RMS or peak on the
  nonlinear car (tyre lift-off, travel stops: :mod:`suspctl.nonlinear`), the
  population in one batched simulation;
* :class:`RandomRoad` -- stationary RMS on an ISO 8608 road by the Lyapunov equation.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ...analysis.metrics import peak as peak_metric
from ...analysis.metrics import rms as rms_metric
from ...plants.batch import plant_batch
from ...roads import Profile
from ...scenario import NonlinearRoad, Scenario, TimeRoad
from ...sim import simulate_batch, time_vector

__all__ = ["Bump", "TimeRoad", "NonlinearRoad", "RandomRoad", "Objective", "Constraint",
           "output_name", "evaluate_objectives"]


@dataclass(frozen=True)
class Bump:
    """A bump driven at ``speed``; RMS over ``[0, t_end]`` computed exactly.

    Attributes
    ----------
    profile : Profile
        The bump (a road profile of finite length).
    t_end : float
        End of the RMS window [s].
    speed : float, optional
        Driving speed [m/s] (for a profile in distance).
    road : {"displacement", "velocity"}
        Plant form the RMS is computed on.
    """

    profile: Profile
    t_end: float
    speed: float | None = None
    road: str = "displacement"


@dataclass(frozen=True)
class RandomRoad:
    """Stationary ISO 8608 road (velocity-form plant, Lyapunov RMS).

    Attributes
    ----------
    road_class : str
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed : float
        Driving speed [m/s].
    tracks : str
        How the left and right tracks relate (see :func:`suspctl.covariance.iso8608_rms`).
    wheelbase : float, optional
        Wheelbase [m] for the rear-wheel delay.
    """

    road_class: str
    speed: float
    tracks: str = "identical"
    wheelbase: float | None = None


def output_name(output) -> str:
    """Name of an objective's output: a plant output, or a linear combination
    ``{output: coefficient}`` named like ``"travel+tyre_defl"``.

    Parameters
    ----------
    output : str or dict
        A plant output name, or ``{output name: coefficient}``.

    Returns
    -------
    str
    """
    if isinstance(output, str):
        return output
    return "+".join(n if w == 1 else f"{w:g}*{n}" for n, w in output.items())


@dataclass(frozen=True)
class Objective:
    """Minimise ``metric`` of ``output`` on ``road``.

    Attributes
    ----------
    label : str
        The objective's name in results.
    output : str or dict
        A plant output name, or ``{output: coefficient}`` (a linear combination, e.g.
        body minus road ``{"travel": 1, "tyre_defl": 1}``).
    road : Bump, TimeRoad, NonlinearRoad or RandomRoad
        Where it is measured.
    metric : {"rms", "peak"}
        RMS or peak |value| (Bump and RandomRoad give RMS only).
    scale : float
        Factor to the reported unit (e.g. rad -> deg: 180/π).
    """

    label: str
    output: str
    road: object
    metric: str = "rms"
    scale: float = 1.0

    def __post_init__(self):
        if self.metric not in ("rms", "peak"):
            raise ValueError(f"Objective.metric = {self.metric!r}: must be 'rms' or 'peak'")
        if isinstance(self.road, (Bump, RandomRoad)) and self.metric != "rms":
            raise ValueError(f"{type(self.road).__name__} roads give RMS values only")


@dataclass(frozen=True)
class Constraint(Objective):
    """``metric(output) <= limit`` on a road.

    Attributes
    ----------
    label : str
        The constraint's name.
    output : str or dict
        A plant output name or a linear combination (see :class:`Objective`).
    road : Bump, TimeRoad, NonlinearRoad or RandomRoad
        Where it is measured.
    metric : {"rms", "peak"}
        RMS or peak |value|.
    scale : float
        Factor to the unit of ``limit``.
    limit : float
        Upper limit, in the scaled unit.
    """

    limit: float = float("inf")


def _evaluate_metrics(template, field_values: dict, items: list, params_list=None) -> np.ndarray:
    """(N, len(items)) metric values for the designs given by field arrays (or, with
    ``params_list``, by explicit parameter sets)."""
    N = len(params_list) if params_list is not None else len(next(iter(field_values.values())))
    out = np.zeros((N, len(items)))
    groups: dict[int, list[int]] = {}
    for k, item in enumerate(items):
        groups.setdefault(id(item.road), []).append(k)
    batches: dict[str, object] = {}

    combos = {output_name(i.output): i.output for i in items if not isinstance(i.output, str)}

    def batch(road_form):
        if road_form not in batches:
            b = (plant_batch(params_list, road_form) if params_list is not None
                 else plant_batch(template, road_form, fields=field_values))
            batches[road_form] = b.with_combinations(combos) if combos else b
        return batches[road_form]

    from ...covariance import bump_energy, iso8608_rms

    for ks in groups.values():
        road = items[ks[0]].road
        outputs = [output_name(items[k].output) for k in ks]
        if isinstance(road, Bump):
            b = batch(road.road)
            energy = bump_energy(b, road.profile, outputs, road.t_end, speed=road.speed)
            vals = np.sqrt(np.maximum(energy, 0.0) / road.t_end)
        elif isinstance(road, Scenario) and not road.nonlinear:
            b = batch(road.form)
            t, u = _time_road_inputs(road, tuple(b.inputs))
            res = simulate_batch(b, t, u, outputs=sorted(set(outputs)))
            vals = np.zeros((N, len(ks)))
            for j, k in enumerate(ks):
                y = res[output_name(items[k].output)]
                if items[k].metric == "rms":
                    vals[:, j] = rms_metric(t, y, road.window)
                else:
                    vals[:, j] = peak_metric(t, y, road.window)[0]
        elif isinstance(road, Scenario):  # with travel limits: the nonlinear car
            from ...nonlinear import simulate_batch as nonlinear_batch
            from ...plants.batch import mechanics_batch

            if any(not isinstance(items[k].output, str) for k in ks):
                raise ValueError("NonlinearRoad objectives take output names, not combinations")
            cars = mechanics_batch(params_list if params_list is not None else template,
                                   None if params_list is not None else field_values)
            t = time_vector(road.duration, road.dt)
            res = nonlinear_batch(cars, road.road, t, limits=road.limits, speed=road.speed,
                                  wheelbase=road.wheelbase, right=road.right,
                                  outputs=sorted(set(outputs)))
            vals = np.zeros((N, len(ks)))
            for j, k in enumerate(ks):
                y = res[items[k].output]
                if items[k].metric == "rms":
                    vals[:, j] = rms_metric(t, y, road.window)
                else:
                    vals[:, j] = peak_metric(t, y, road.window)[0]
        elif isinstance(road, RandomRoad):
            b = batch("velocity")
            # one batched Lyapunov solve for the population (Padé wheelbase delay included)
            r = iso8608_rms(b, road.road_class, road.speed, outputs=outputs,
                            tracks=road.tracks, wheelbase=road.wheelbase)
            vals = np.column_stack([r[o] for o in outputs])
        else:
            raise TypeError(f"unknown road type {type(road).__name__}")
        for j, k in enumerate(ks):
            out[:, k] = vals[:, j] * items[k].scale
    return out


def evaluate_objectives(params_list, objectives) -> np.ndarray:
    """Objective (or constraint) values of explicit parameter sets -- e.g. published
    designs on a front's axes.

    Parameters
    ----------
    params_list : iterable of parameter sets
        Cars of one type.
    objectives : iterable of Objective
        What to evaluate.

    Returns
    -------
    ndarray, shape (len(params_list), len(objectives))
    """
    params_list = list(params_list)
    return _evaluate_metrics(params_list[0], {}, list(objectives), params_list=params_list)


@functools.lru_cache(maxsize=16)
def _time_road_inputs(road: Scenario, inputs: tuple):
    """Sampled road inputs of a linear Scenario (cached: a GA evaluates the same road every
    generation, and an ISO 8608 profile is costly to synthesise)."""
    from ...roads import road_inputs

    t = time_vector(road.duration, road.dt)
    sig = road_inputs(list(inputs), t, road.road, **road.road_kwargs())
    u = np.zeros((len(inputs), t.size))
    for name, y in sig.items():
        u[inputs.index(name)] = y
    u.setflags(write=False)
    return t, u
