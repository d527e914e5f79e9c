"""Passive-parameter optimisation by genetic algorithms (studies 002 and 000).

Design variables are parameter fields (dotted paths such as ``"unsprung_mass"`` or
``"absorber.stiffness"``) with bounds; *ties* set other fields in proportion
(``{"sprung_mass": ("unsprung_mass", 10.0)}`` means m1 = 10 m2).  Objectives and
constraints (metrics of named outputs on a road) are those of
:mod:`suspctl.design.passive.objectives`.

A whole population is one batch (:func:`suspctl.plants.plant_batch`), so a
generation is a few vectorised operations.  Multi-objective runs use pymoo's NSGA-II,
single-objective runs pymoo's GA; every run takes a seed (same seed, same result) and
shows a progress bar.  :func:`optimise_passive` returns a :class:`PassiveResult`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ...errors import unknown
from ...model import CarModel, car_model, require_model
from ...plants.batch import field_unit, replace_field
from ..result import empty_controller
from .objectives import _evaluate_metrics

__all__ = ["PassiveResult", "optimise_passive", "knee_point"]


@dataclass(frozen=True)
class PassiveResult:
    """Outcome of :func:`optimise_passive`.

    A passive car has no controller: :attr:`controller` is an empty static
    controller (no sensors, no actuators, no states) and :attr:`closed_loop` is the
    plant of the chosen car, :attr:`chosen` (the knee of the front; the optimum of a
    single-objective run), in the template model's road form.  :meth:`close` puts the
    chosen design's parameters on another car (a perturbed one) and returns its plant.

    Attributes
    ----------
    X : ndarray, shape (n, n_var)
        The Pareto set (or the single optimum) in design-variable units.
    F : ndarray, shape (n, n_obj)
        Objective values of ``X``.
    G : ndarray, shape (n, n_con)
        Constraint values minus limits (<= 0 is satisfied).
    variables : tuple of str
        The design variables' field paths.
    objectives : tuple of str
        The objectives' labels.
    params : list
        The parameter sets of the Pareto set (ties applied, validated).
    history : list of dict
        Per generation: evaluations so far, best value of each objective, front size.
    evaluations : int
        Designs evaluated.
    seed : int
        The run's seed.
    algorithm : str
        ``"nsga2"`` or ``"ga"``.
    model : CarModel
        The template car model (its road form is the closed loop's).
    timings : dict
        ``{"wall_s": seconds of the GA run}``.
    ties : dict
        ``{field_path: (variable_path, factor)}`` applied to every design.
    """

    X: np.ndarray
    F: np.ndarray
    G: np.ndarray
    variables: tuple
    objectives: tuple
    params: list
    history: list
    evaluations: int
    seed: int
    algorithm: str
    model: CarModel
    timings: dict = field(default_factory=dict, compare=False)
    ties: dict = field(default_factory=dict)

    def knee(self) -> int:
        """Index of the knee of the front (see :func:`knee_point`).

        Returns
        -------
        int
        """
        return knee_point(self.F)

    def best(self, objective: int = 0) -> int:
        """Index of the design with the lowest value of one objective.

        Parameters
        ----------
        objective : int
            Position of the objective in :attr:`objectives`.

        Returns
        -------
        int
        """
        return int(np.argmin(self.F[:, objective]))

    @property
    def chosen(self) -> int:
        """Index of the car :attr:`closed_loop` shows: the knee of the front."""
        return self.knee()

    def car(self, index: int | None = None) -> CarModel:
        """One optimised car as a model, in the template's road form.

        Parameters
        ----------
        index : int, optional
            Position in :attr:`params` (default :attr:`chosen`).

        Returns
        -------
        CarModel
        """
        return car_model(self.params[self.chosen if index is None else index],
                         road=self.model.road)

    @property
    def controller(self):
        """An empty static controller: a passive car has no sensors or actuators."""
        return empty_controller("passive")

    @property
    def closed_loop(self):
        """The plant of the chosen car (a passive car's loop is its plant)."""
        return self.car().plant

    def close(self, plant):
        """The chosen passive design on another car (a perturbed one): its design
        variables and their ties replace those fields of that car's parameters, every
        other field (the perturbation) is kept.

        A passive design's "controller" is its parameters, so it needs the car's
        parameters, not only its plant.  A perturbation of a designed or tied field is
        overwritten by the design's value.

        Parameters
        ----------
        plant : CarModel
            The other car (same structure as the template).

        Returns
        -------
        control.StateSpace
            The plant of that car with the chosen design's parameters, in the given
            model's road form.

        Raises
        ------
        TypeError
            ``plant`` is a bare plant or parameter set (wrap it: ``car_model(params)``).
        """
        other = require_model(plant, "PassiveResult.close")
        x = self.X[self.chosen]
        return car_model(_params_of(other.params, x, list(self.variables), self.ties),
                         road=other.road).plant


def knee_point(F: np.ndarray) -> int:
    """Knee of a Pareto front: after normalising each objective to [0, 1] over the
    front, the point farthest from the straight line joining the two extremes (where
    a unit of one objective buys the most of the other); with more than two
    objectives, the point closest to the ideal point.

    Parameters
    ----------
    F : array_like, shape (n, n_obj)
        Objective values of a front.

    Returns
    -------
    int
        Index of the knee (0 for fronts of one or two points).
    """
    F = np.asarray(F, dtype=float)
    if F.shape[0] <= 2:
        return 0
    lo, hi = F.min(axis=0), F.max(axis=0)
    span = np.where(hi > lo, hi - lo, 1.0)
    Z = (F - lo) / span
    if F.shape[1] != 2:
        return int(np.argmin(np.linalg.norm(Z, axis=1)))
    a, b = Z[np.argmin(Z[:, 0])], Z[np.argmin(Z[:, 1])]
    d = b - a
    if np.linalg.norm(d) == 0:
        return 0
    dist = np.abs(d[0] * (Z[:, 1] - a[1]) - d[1] * (Z[:, 0] - a[0])) / np.linalg.norm(d)
    below = (Z - a) @ np.array([d[1], -d[0]]) > 0  # on the ideal side of the chord
    return int(np.argmax(np.where(below | (dist == 0), dist, -1.0)))


def _check_design(template, variables: dict, ties: dict):
    if not variables:
        raise ValueError("variables must name at least one parameter field")
    for path, bounds in variables.items():
        if len(bounds) != 2:
            raise ValueError(f"variables[{path!r}] = {bounds!r}: need (lower, upper)")
        lo, hi = (float(v) for v in bounds)
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise ValueError(f"variables[{path!r}] bounds {bounds!r} must be finite")
        if lo > hi:
            raise ValueError(f"variables[{path!r}]: lower bound {lo} > upper bound {hi}")
        field_unit(template, path)  # unknown field -> UnknownNameError
        replace_field(template, path, lo)  # bound outside the field's rule -> ValueError
        replace_field(template, path, hi)
    for path, (source, factor) in ties.items():
        field_unit(template, path)
        if source not in variables:
            raise unknown("tie source (a design variable)", source, variables)
        if not (np.isfinite(factor) and factor > 0):
            raise ValueError(f"ties[{path!r}] factor {factor!r} must be finite and > 0")
        if path in variables:
            raise ValueError(f"{path!r} is both a design variable and tied")


def _fields(X: np.ndarray, variables: list[str], ties: dict) -> dict:
    """Field values of design variables (columns of X, or entries of one design x)
    with the tied fields added: ``ties[path] = (source, factor)`` sets
    ``path = factor * source``."""
    values = {v: X[..., k] for k, v in enumerate(variables)}
    for path, (source, factor) in ties.items():
        values[path] = factor * values[source]
    return values


def _params_of(template, x, variables, ties):
    p = template
    vals = _fields(np.asarray(x), variables, ties)
    for path, v in vals.items():
        p = replace_field(p, path, float(v))
    return p


def optimise_passive(model, variables: dict, objectives: list, *, ties: dict | None = None,
                     constraints: list | None = None, pop_size: int = 100,
                     generations: int = 100, seed: int = 0, progress: bool = True,
                     algorithm: str | None = None) -> PassiveResult:
    """Optimise passive parameters with a genetic algorithm (pymoo).

    Parameters
    ----------
    model : CarModel
        The template car: fields not optimised keep its values.  The objectives
        choose their own plant forms; the model's road form is the result's
        ``closed_loop``'s.
    variables : dict
        ``{field_path: (lower, upper)}`` in the field's SI unit.
    objectives : list of Objective
        One -> single-objective GA; two or more -> NSGA-II Pareto front.
    ties : dict, optional
        ``{field_path: (variable_path, factor)}``.
    constraints : list of Constraint, optional
        ``metric <= limit`` conditions every design must meet.
    pop_size : int
        Population size.
    generations : int
        Generations to run.
    seed : int
        Same seed -> identical result.
    progress : bool
        Show a tqdm progress bar (one tick per generation) when stderr is a terminal
        (never in a log or a pipe).
    algorithm : {"nsga2", "ga"}, optional
        Default by the number of objectives.

    Returns
    -------
    PassiveResult

    Raises
    ------
    TypeError
        ``model`` is not a :class:`~suspctl.model.CarModel` (wrap the parameters with
        :func:`suspctl.model.car_model`).
    """
    model = require_model(model, "optimise_passive")
    template = model.params
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.algorithms.soo.nonconvex.ga import GA
    from pymoo.core.callback import Callback
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    ties = dict(ties or {})
    constraints = list(constraints or [])
    if not objectives:
        raise ValueError("give at least one Objective")
    _check_design(template, variables, ties)
    names = list(variables)
    xl = np.array([float(variables[v][0]) for v in names])
    xu = np.array([float(variables[v][1]) for v in names])
    items = list(objectives) + constraints
    counter = {"n": 0}

    class _Problem(Problem):
        def __init__(self):
            super().__init__(n_var=len(names), n_obj=len(objectives),
                             n_ieq_constr=len(constraints), xl=xl, xu=xu)

        def _evaluate(self, X, out, *args, **kwargs):
            vals = _evaluate_metrics(template, _fields(np.atleast_2d(X), names, ties), items)
            counter["n"] += X.shape[0]
            bad = ~np.all(np.isfinite(vals), axis=1)
            vals[bad] = 1e12
            out["F"] = vals[:, :len(objectives)]
            if constraints:
                limits = np.array([c.limit for c in constraints])
                out["G"] = vals[:, len(objectives):] - limits

    history: list[dict] = []
    bar = None
    if progress:
        from tqdm.auto import tqdm

        # disable=None: no bar when stderr is not a terminal (a log stays readable)
        bar = tqdm(total=generations, desc="GA generations", unit="gen", leave=False,
                   disable=None)

    class _Track(Callback):
        def notify(self, algorithm):
            opt = algorithm.opt
            F = opt.get("F")
            history.append({"generation": int(algorithm.n_gen),
                            "evaluations": int(algorithm.evaluator.n_eval),
                            "best": np.min(F, axis=0).tolist(), "front_size": len(F)})
            if bar is not None:
                bar.update(1)

    algo_name = algorithm or ("nsga2" if len(objectives) > 1 else "ga")
    if algo_name == "nsga2":
        algo = NSGA2(pop_size=pop_size)
    elif algo_name == "ga":
        algo = GA(pop_size=pop_size, eliminate_duplicates=True)
    else:
        raise ValueError(f"algorithm = {algorithm!r}: must be 'nsga2' or 'ga'")
    start = time.perf_counter()
    try:
        res = minimize(_Problem(), algo, ("n_gen", generations), seed=seed, verbose=False,
                       callback=_Track())
    finally:
        if bar is not None:
            bar.close()
    wall = time.perf_counter() - start
    X = np.atleast_2d(res.X if res.X is not None else res.pop.get("X")[:1])
    F = np.atleast_2d(res.F if res.F is not None else res.pop.get("F")[:1])
    if res.X is None:
        raise ValueError("no design satisfies the constraints; relax them or widen the bounds")
    order = np.argsort(F[:, 0], kind="stable")
    X, F = X[order], F[order]
    G = np.atleast_2d(res.G)[order] if constraints and res.G is not None else np.zeros((len(X), 0))
    params = [_params_of(template, x, names, ties) for x in X]
    return PassiveResult(X=X, F=F, G=G, variables=tuple(names),
                         objectives=tuple(o.label for o in objectives), params=params,
                         history=history, evaluations=int(res.algorithm.evaluator.n_eval),
                         seed=seed, algorithm=algo_name, model=model,
                         timings={"wall_s": wall}, ties=ties)
