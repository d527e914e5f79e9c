"""Orchestration of a Monte Carlo analysis: samples to chunks to :class:`RobustResult`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InvalidRangeError, UnknownNameError, unknown
from ..uncertain import (
    Samples,
    UncertainCar,
    positive_count,
    sample_count,
)

__all__ = ["RobustResult", "analyse", "evaluate", "analysis_bytes", "check_analysis_memory"]


from .jobs import _analyse_values, _job, _run
from .requirements import GROUPS
from .settings import Analysis


@dataclass(frozen=True)
class RobustResult:
    """Per-sample metrics of one design over samples of an uncertain car.

    Attributes
    ----------
    design : str
        Name of the design analysed.
    car : UncertainCar
        The uncertain car sampled.
    values : numpy.ndarray
        Sample rows (N, d), one column per uncertain quantity (``car.names``).
    metrics : dict
        ``{metric: array (N,)}``, each in its unit (:data:`METRICS`).
    method : str
        Sampling method (``"random"``, ``"lhs"``, ``"vertices"``, ``"grid"``).
    seed : int or None
        Seed of random or Latin-hypercube samples.
    info : dict
        Diagnostics of the run (e.g. ``"road_form"``, ``"hinf_fallbacks"``).
    """

    design: str
    car: UncertainCar
    values: np.ndarray
    metrics: dict
    method: str
    seed: int | None
    info: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return self.values.shape[0]

    def percentiles(self, metric: str, q=(5, 50, 95)) -> dict:
        """``{q: value}`` over the samples (unstable samples count as +inf); each
        percentile is a sample value (inverted CDF, no interpolation across inf).

        Parameters
        ----------
        metric : str
            A computed metric.
        q : sequence of float
            Percentiles [%].
        """
        v = self._metric(metric)
        return {p: float(np.percentile(v, p, method="inverted_cdf")) for p in q}

    def yield_of(self, requirements) -> dict:
        """Fraction of samples meeting each requirement, and ``"all"`` of them.

        Parameters
        ----------
        requirements : iterable of Requirement
            The specs; the result is keyed by each one's ``text``.
        """
        out, every = {}, np.ones(len(self), bool)
        for r in requirements:
            ok = r.passes(self._metric(r.metric))
            out[r.text] = float(ok.mean())
            every &= ok
        out["all"] = float(every.mean())
        return out

    def worst(self, metric: str, sense: str = "max") -> tuple:
        """(value, ``{quantity: value}``) of the worst sample.

        Parameters
        ----------
        metric : str
            A computed metric.
        sense : {"max", "min"}
            Whether the largest or the smallest value is the worst.
        """
        v = self._metric(metric)
        k = int(np.argmax(v) if sense == "max" else np.argmin(v))
        return float(v[k]), self.car.describe(self.values[k])

    def _metric(self, metric: str) -> np.ndarray:
        if metric not in self.metrics:
            raise unknown("computed metric", metric, self.metrics)
        v = self.metrics[metric]
        if v.size and np.all(np.isnan(v)):
            # a metric the car does not have (rms_pitch_acc of a quarter car): an error,
            # not a NaN that would fail every sample of a requirement in silence
            have = [m for m, x in self.metrics.items()
                    if not m.startswith("_") and not (x.size and np.all(np.isnan(x)))]
            raise UnknownNameError(
                f"metric {metric!r} does not exist on {self.car.name or 'this car'} (it has "
                f"no such signal, e.g. no pitch on a quarter car); use one of: "
                f"{', '.join(have)}")
        return v



def analysis_bytes(car: UncertainCar, n: int, analysis: Analysis | None = None) -> int:
    """Memory of the result of :func:`analyse` on ``n`` samples [bytes]: the sample
    rows and one float64 per metric and sample, twice (the chunks and their
    concatenation).

    Parameters
    ----------
    car : UncertainCar
        The uncertain car (its number of quantities).
    n : int
        Number of samples.
    analysis : Analysis, optional
        The metric groups computed (default: every group).
    """
    analysis = analysis or Analysis()
    metrics = len({m for g in analysis.groups for m in GROUPS[g]} | set(GROUPS["stability"]))
    return 2 * 8 * int(n) * (len(car.dims) + metrics)


def check_analysis_memory(car: UncertainCar, n: int, analysis: Analysis | None = None,
                          designs: int = 1) -> None:
    """Refuse (:class:`suspctl.errors.TooLargeError`) an analysis whose results cannot
    fit in memory, before any work.

    Parameters
    ----------
    car : UncertainCar
        The uncertain car.
    n : int
        Samples per design.
    analysis : Analysis, optional
        The metric groups.
    designs : int
        Designs whose results are held together.
    """
    from ..memory import check_fits

    check_fits(designs * analysis_bytes(car, n, analysis),
               f"analysing {designs} design(s) over {n} samples",
               "Use fewer samples (the yield's standard error falls as 1/sqrt(n): 20 000 "
               "samples give +-0.35 %), fewer metric groups (Analysis(groups=...)), or analyse "
               "the samples in slices (samples=) and keep only what you need.")


def analyse(design, car: UncertainCar, n: int | None = None, method: str = "random",
            seed: int = 0, samples: Samples | None = None, analysis: Analysis | None = None,
            chunk_size: int = 2048, levels: int = 5, executor=None,
            progress: bool | None = None) -> RobustResult:
    """Metrics of ``design`` on every sample of ``car`` (see module docstring).

    Parameters
    ----------
    design : DesignResult
        Its controller is closed on each sampled plant (same signal names; plants in
        the design's road form, displacement or velocity).
    car : UncertainCar
        The uncertain car sampled.
    n, method, seed, levels :
        The samples, as :func:`suspctl.uncertain.sample` (ignored with ``samples``).
    samples : Samples, optional
        Given samples instead.
    analysis : Analysis, optional
        What to compute and on which roads (default: every metric group).
    chunk_size : int
        Samples per task; bounds the memory of a chunk (not of the result).
    executor : None, "local", scheduler address or dask.distributed.Client
        Where the chunks run (:func:`suspctl.robustness.run_chunks`).
    progress : bool, optional
        Show a progress bar (default: runs of at least
        :data:`suspctl.executor.PROGRESS_MIN_CHUNKS` chunks).


    Returns
    -------
    RobustResult

    Raises
    ------
    InvalidRangeError
        Zero samples.
    UnknownNameError
        The controller's sensors or actuators are not signals of the sampled plant.
    """
    analysis = analysis or Analysis()
    job = _job(design, car, analysis)
    chunk_size = positive_count(chunk_size, "samples per chunk")
    if samples is not None:
        if len(samples) == 0:
            raise InvalidRangeError("no samples to analyse")
        if samples.car.names != car.names:
            raise InvalidRangeError(f"the samples are of quantities {samples.car.names}, the "
                                    f"car's are {car.names}; sample this car")
        tasks = [(job, None, None, None, levels, a, a + chunk_size,
                  samples.values[a:a + chunk_size]) for a in range(0, len(samples), chunk_size)]
        method, seed = samples.method, samples.seed
    else:
        total = sample_count(car, n, method, levels)
        check_analysis_memory(car, total, analysis)
        tasks = [(job, total, method, seed, levels, a, min(a + chunk_size, total))
                 for a in range(0, total, chunk_size)]
    values, metrics, fb = _run(job, tasks, executor, progress, f"{design.name}: {method}")
    return RobustResult(design.name, car, values, metrics, method, seed,
                        info={"hinf_fallbacks": fb, "road_form": job.road_form,
                              "performance": job.performance})


def evaluate(design, car: UncertainCar, values, analysis: Analysis | None = None) -> dict:
    """Metrics of ``design`` at given sample rows ``values`` (N, d), in-process.

    Parameters
    ----------
    design : DesignResult
        The design whose controller is closed on each sampled plant.
    car : UncertainCar
        The uncertain car the rows sample.
    values : array_like
        Sample rows (N, d), one column per uncertain quantity (``car.names``).
    analysis : Analysis, optional
        What to compute (default: every metric group).

    Returns
    -------
    dict
        ``{metric: array (N,)}``.
    """
    job = _job(design, car, analysis or Analysis())
    res = _analyse_values(job, np.atleast_2d(np.asarray(values, float)))
    res.pop("_fallbacks")
    return res
