"""Worst-case search over the uncertainty box: vertices, then a batched pattern search.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..errors import unknown
from ..uncertain import (
    Samples,
    UncertainCar,
    structured_rows,
)

__all__ = ["WorstCase", "worst_case", "worst_versus"]


from .jobs import _analyse_values, _job
from .montecarlo import analyse
from .requirements import GROUPS, METRICS
from .settings import Analysis


@dataclass(frozen=True)
class WorstCase:
    """The worst value of a metric over the uncertainty box and where it occurs.

    Attributes
    ----------
    metric : str
        The metric (:data:`METRICS`).
    value : float
        Its worst (largest) value, in the metric's unit.
    params : dict
        ``{uncertain quantity: value}`` where it occurs.
    how : str
        Which step found it (a vertex, or the local search from one).
    vertex_value : float
        The worst value over the vertices alone.
    evaluations : int
        Number of points evaluated.
    """

    metric: str
    value: float
    params: dict
    how: str
    vertex_value: float
    evaluations: int



def worst_case(design, car: UncertainCar, metric: str, analysis: Analysis | None = None,
               local_search: bool = True, maxfev: int = 80, executor=None,
               chunk_size: int = 256) -> WorstCase:
    """Worst (largest) value of ``metric`` over the uncertainty box.

    Every vertex of the box (and every road class) is evaluated -- on ``executor`` --
    then, from the worst vertex, a bounded pattern search over the continuous
    quantities (in-process; each poll is one batch of ``2 d`` points, at most
    ``maxfev`` evaluations) looks for a worse interior or edge point.  ``how`` says
    which step found the returned value.

    Parameters
    ----------
    design : DesignResult
        The design analysed.
    car : UncertainCar
        The uncertainty box.
    metric : str
        The metric to maximise (:data:`METRICS`).
    analysis : Analysis, optional
        Roads and settings of the metrics (only the metric's group is computed).
    local_search : bool
        Search from the worst vertex (False: vertices only).
    maxfev : int
        Largest number of local-search evaluations.
    executor : None, "local", scheduler address or dask.distributed.Client
        Where the vertices are evaluated (:func:`suspctl.robustness.run_chunks`).
    chunk_size : int
        Vertices per task.
    """
    if metric not in METRICS:
        raise unknown("metric", metric, METRICS)
    needed = tuple(g for g, ms in GROUPS.items() if metric in ms)
    if "stability" in GROUPS and "stability" not in needed:
        needed += ("stability",)  # to say why a worst value is infinite
    analysis = dataclasses.replace(analysis or Analysis(), groups=needed)
    res = analyse(design, car, method="vertices", analysis=analysis, executor=executor,
                  chunk_size=chunk_size, progress=False)
    v = np.where(np.isfinite(res.metrics[metric]), res.metrics[metric], np.inf)
    k = int(np.argmax(v))
    nv = len(res)
    best_row, best = res.values[k].copy(), float(v[k])
    how = f"vertex {k + 1} of {nv}"
    if not np.isfinite(best):
        stable = res.metrics.get("stable")
        if stable is not None and bool(np.asarray(stable)[k]):
            how += " (infinite there although the loop is stable; no local search)"
        else:
            how += " (infinite there: the closed loop is unstable; no local search)"
    evals = nv
    cont = [i for i, d in enumerate(car.dims) if not d.discrete and d.high > d.low]
    if local_search and cont and np.isfinite(best):
        job = _job(design, car, analysis)
        lo = np.array([car.dims[i].low for i in cont])
        hi = np.array([car.dims[i].high for i in cont])
        x = (best_row[cont] - lo) / (hi - lo)  # unit box
        step, polls, moved = 0.25, 0, False
        while step >= 1e-3 and polls < maxfev:
            # poll +-step along every continuous axis, all in one batch
            cand = np.repeat(x[None], 2 * len(cont), axis=0)
            for j in range(len(cont)):
                cand[2 * j, j] += step
                cand[2 * j + 1, j] -= step
            cand = np.unique(np.clip(cand, 0.0, 1.0), axis=0)
            cand = cand[np.any(np.abs(cand - x) > 0, axis=1)]
            rows = np.repeat(best_row[None], len(cand), axis=0)
            rows[:, cont] = lo + cand * (hi - lo)
            val = _analyse_values(job, rows)[metric]
            val = np.where(np.isfinite(val), val, np.inf)
            polls += len(cand)
            j = int(np.argmax(val))
            if val[j] > best * (1 + 1e-9):
                best, x, moved = float(val[j]), cand[j], True
                best_row = rows[j].copy()
            else:
                step /= 2
        evals += polls
        if moved:
            gain = best / float(v[k]) - 1 if v[k] > 0 else float("inf")
            how = (f"local search (batched pattern search, {polls} evaluations) from vertex "
                   f"{k + 1} of {nv}: {gain:+.2%} over the vertex")
        else:
            how += f"; a local search ({polls} evaluations) found nothing worse"
    return WorstCase(metric, best, car.describe(best_row), how, float(v[k]), evals)


def worst_versus(design, car: UncertainCar, quantity: str, metric: str, levels: int = 9,
                 analysis: Analysis | None = None, executor=None) -> tuple:
    """Worst ``metric`` over the vertices of the other quantities, at ``levels``
    values of ``quantity`` spanning its range.  Returns (values, worst) arrays.

    Parameters
    ----------
    design, car
        The design and the uncertainty box, as in :func:`worst_case`.
    quantity : str
        The uncertain quantity swept (one of ``car.names``).
    metric : str
        The metric whose worst (largest) value is taken (:data:`METRICS`).
    levels : int
        Number of evenly spaced values of ``quantity``.
    analysis : Analysis, optional
        Roads and settings of the metrics.
    executor : None, "local", scheduler address or dask.distributed.Client
        Where the batches run.
    """
    if quantity not in car.names:
        raise unknown("uncertain quantity", quantity, car.names)
    j = car.names.index(quantity)
    d = car.dims[j]
    xs = np.linspace(d.low, d.high, levels)
    verts = structured_rows(car, "vertices", 2)
    verts = np.unique(np.delete(verts, j, axis=1), axis=0)
    rows = np.concatenate([np.insert(verts, j, x, axis=1) for x in xs])
    needed = tuple(g for g, ms in GROUPS.items() if metric in ms)
    analysis = dataclasses.replace(analysis or Analysis(), groups=needed)
    res = analyse(design, car, samples=Samples(car, rows, "grid"), analysis=analysis,
                  executor=executor, progress=False)
    v = res.metrics[metric].reshape(levels, -1)
    return xs, v.max(axis=1)
