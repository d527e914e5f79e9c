"""Reproducible samples of an uncertain car: random, Latin-hypercube, vertices and grid.

Sampling (:func:`sample`): ``"random"`` (seeded Monte Carlo), ``"lhs"`` (Latin
hypercube, :class:`scipy.stats.qmc.LatinHypercube`), ``"vertices"`` (every corner of
the box, every choice) and ``"grid"``.  Random and Latin-hypercube samples are drawn
in fixed blocks of :data:`SEED_BLOCK` samples, block ``k`` from the ``k``-th child of
``numpy.random.SeedSequence(seed)``; samples ``[a, b)`` are therefore the same bits
whichever chunks compute them and on whichever worker.  Each Latin-hypercube block is
a Latin hypercube of its own size (so the whole set is stratified in every block).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidRangeError, unknown
from .car import UncertainCar, _check_sample_memory, _structured_axes, structured_rows

__all__ = [
    "Samples",
    "sample",
    "sample_rows",
    "sample_count",
    "positive_count",
    "SEED_BLOCK",
    "METHODS",
]

#: Samples drawn from one child SeedSequence (the unit of reproducibility).
SEED_BLOCK = 1024
#: Sampling methods of :func:`sample`.
METHODS = ("random", "lhs", "vertices", "grid")


@dataclass(frozen=True)
class Samples:
    """Sample rows of an uncertain car.

    Attributes
    ----------
    car : UncertainCar
    values : ndarray, shape (N, d)
        One row per sample, columns ``car.names`` (SI units; road class as an index).
    method : str
    seed : int or None
    """

    car: UncertainCar
    values: np.ndarray
    method: str
    seed: int | None = None

    def __len__(self) -> int:
        return self.values.shape[0]


def positive_count(n, what: str = "samples") -> int:
    """``n`` as an int; :class:`~suspctl.errors.InvalidRangeError` unless it is a positive
    integer.

    Parameters
    ----------
    n : int
        The count to check.
    what : str
        What is counted, for the message (``"samples"``, ``"grid levels"``).
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise InvalidRangeError(f"number of {what} = {n!r}: must be a positive integer")
    if n <= 0:
        raise InvalidRangeError(f"number of {what} = {n}: need at least one sample")
    return int(n)


def _block_unit(method: str, seed: int, block: int, size: int, d: int) -> np.ndarray:
    """Unit-interval draws (size, d) of one seed block."""
    ss = np.random.SeedSequence(int(seed), spawn_key=(int(block),))
    rng = np.random.default_rng(ss)
    if method == "random":
        return rng.random((SEED_BLOCK, d))[:size]
    from scipy.stats import qmc

    return qmc.LatinHypercube(d=d, rng=rng).random(size)


def sample_rows(car: UncertainCar, n: int, method: str = "random", seed: int = 0,
                start: int = 0, stop: int | None = None, levels: int = 5) -> np.ndarray:
    """Rows ``[start, stop)`` of the ``n`` samples of ``car`` (see :func:`sample`):
    the same rows whichever chunk computes them.

    Parameters
    ----------
    car : UncertainCar
        The uncertain car.
    n : int
        Total number of random or Latin-hypercube samples.
    method : {"random", "lhs", "vertices", "grid"}
        Sampling method.
    seed : int
        Seed of the random and Latin-hypercube samples.
    start, stop : int
        First and one-past-last row (``stop`` None: to the end).
    levels : int
        Grid values per continuous quantity.
    """

    if method not in METHODS:
        raise unknown("sampling method", method, METHODS)
    if method in ("vertices", "grid"):
        rows = structured_rows(car, method, positive_count(levels, "grid levels"))
        return rows[start:stop]
    n = positive_count(n)
    stop = n if stop is None else min(int(stop), n)
    d = len(car.dims)
    if d == 0:
        return np.zeros((max(stop - start, 0), 0))
    out = []
    for block in range(start // SEED_BLOCK, (stop - 1) // SEED_BLOCK + 1 if stop > start else 0):
        b0 = block * SEED_BLOCK
        size = min(SEED_BLOCK, n - b0)
        u = _block_unit(method, seed, block, size, d)
        lo, hi = max(start, b0) - b0, min(stop, b0 + size) - b0
        out.append(u[lo:hi])
    u = np.concatenate(out) if out else np.zeros((0, d))
    return np.column_stack([dim.from_unit(u[:, k]) for k, dim in enumerate(car.dims)])


def sample_count(car: UncertainCar, n: int | None, method: str = "random",
                 levels: int = 5) -> int:
    """How many samples :func:`sample` draws: ``n`` for ``"random"`` and ``"lhs"``, the
    number of rows of the structured design for ``"vertices"`` and ``"grid"``.

    Parameters
    ----------
    car : UncertainCar
        The uncertain car.
    n : int or None
        Requested number of random or Latin-hypercube samples.
    method : {"random", "lhs", "vertices", "grid"}
        Sampling method.
    levels : int
        Grid values per continuous quantity.

    Raises
    ------
    InvalidRangeError
        ``n`` (or ``levels``) is not a positive integer.
    """
    if method in ("vertices", "grid"):
        axes = _structured_axes(car, method, positive_count(levels, "grid levels"))
        return math.prod(a.size for a in axes)
    return positive_count(n)


def _rows_task(car, n, method, seed, start, stop, levels):
    return sample_rows(car, n, method, seed, start, stop, levels)


def sample(car: UncertainCar, n: int | None = None, method: str = "random", seed: int = 0,
           levels: int = 5, chunk_size: int = 8 * SEED_BLOCK, executor=None,
           progress: bool | None = None) -> Samples:
    """Samples of an uncertain car.

    Parameters
    ----------
    car : UncertainCar
        The uncertain car.
    n : int
        Number of samples (``"random"``, ``"lhs"``); ignored by ``"vertices"`` and
        ``"grid"`` (``levels`` values per continuous quantity).
    method : {"random", "lhs", "vertices", "grid"}
        Sampling method (see the module docstring).
    seed : int
        Seed of the random and Latin-hypercube samples.
    levels : int
        Grid values per continuous quantity (``"grid"``).
    chunk_size : int
        Samples per task; any value gives the same samples.
    executor : None, "local", a scheduler address or a dask.distributed.Client
        See :func:`suspctl.robustness.run_chunks`.
    progress : bool, optional
        Show a progress bar (default: for many chunks).


    Returns
    -------
    Samples

    Raises
    ------
    InvalidRangeError
        ``n`` < 1 (zero samples).
    suspctl.errors.TooLargeError
        When the samples cannot fit in memory (:func:`sample_bytes` against the budget
        of :mod:`suspctl.memory`), before anything is drawn.
    """
    from ..executor import run_chunks

    total = sample_count(car, n, method, levels)
    chunk_size = positive_count(chunk_size, "samples per chunk")
    _check_sample_memory(car, total, f"sample(method={method!r})")
    tasks = [(car, total, method, seed, a, min(a + chunk_size, total), levels)
             for a in range(0, total, chunk_size)]
    parts = run_chunks(_rows_task, tasks, executor=executor, progress=progress,
                       label="sampling")
    return Samples(car, np.concatenate(parts), method, seed if method in ("random", "lhs")
                   else None)
