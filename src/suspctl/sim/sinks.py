"""The sinks that take each output tile of :func:`suspctl.sim.simulate_batch`.

The sink protocol is ``target(designs, s, e, shape)`` then
``done(designs, s, e, tile)``.

An array sink writes the tiles into the (N, p, T) outputs; :class:`ReduceSink` folds
them into per-design metrics (the protocol ``bind``/``update``/``result`` of
``_Metric``; the metrics themselves are :mod:`suspctl.streaming`'s) and returns a
:class:`ReducedResponse`.  Moved verbatim from the former ``sim.py`` and from
``streaming.py`` (issue 25): the simulator needs its sinks, so they live beside it and
``sim`` imports nothing above it; :mod:`suspctl.streaming` re-exports both classes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import unknown

__all__ = ["ReduceSink", "ReducedResponse"]


class _ArraySink:
    """Writes every output tile straight into an (N, p, T) array."""

    def __init__(self, out):
        self.out = out
        self._scratch = None

    def target(self, designs, s, e, shape):
        if isinstance(designs, slice):
            return self.out[designs, :, s:e]
        if self._scratch is None or self._scratch.size < np.prod(shape):
            self._scratch = np.empty(int(np.prod(shape)))
        return self._scratch[:int(np.prod(shape))].reshape(shape)

    def done(self, designs, s, e, tile):
        if not isinstance(designs, slice):
            self.out[designs, :, s:e] = tile


class _Metric:
    """One streaming metric of one output (subclasses implement bind/update/result)."""

    def __init__(self, output: str, name: str | None = None):
        if not isinstance(output, str):
            raise TypeError(f"output must be an output name (str), got {output!r}")
        self.output = output
        self.name = name

    def bind(self, N: int, t: np.ndarray) -> None:
        """Prepare for a batch of ``N`` designs sampled at times ``t`` [s] (clears any
        earlier accumulation)."""
        self.N, self.t = N, t
        self._bind(N, t)

    def update(self, designs, s: int, e: int, y: np.ndarray) -> None:
        """Fold one tile in: ``y`` (designs, e - s) holds the output of ``designs`` (a
        slice or index array) at samples ``s .. e - 1``, in the output's SI unit."""
        self._update(designs, s, e, y)

    def result(self) -> dict:
        """The metric of every design: ``{name: (N,) array, ...}`` (SI units, times in s)."""
        return self._result()

    def _bind(self, N, t):
        pass

    def _update(self, designs, s, e, y):  # pragma: no cover
        raise NotImplementedError

    def _result(self):  # pragma: no cover
        raise NotImplementedError


@dataclass(frozen=True)
class ReducedResponse:
    """Per-design metrics of a batch simulation: ``response["rms_heave_acc"]`` has
    shape (N,); ``metrics`` holds them all by name.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Times of the simulation [s].
    metrics : dict of str to ndarray
        Each metric by name, shape (N,), in its output's SI unit (times in s).
    final_state : ndarray, shape (N, n), optional
        State of every design at ``t[-1]``.
    """

    t: np.ndarray
    metrics: dict
    final_state: np.ndarray | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.metrics[name]
        except KeyError:
            raise unknown("metric", name, self.metrics) from None

    def __contains__(self, name: str) -> bool:
        return name in self.metrics

    @property
    def names(self) -> tuple:
        return tuple(self.metrics)


class ReduceSink:
    """Hands each output tile of :func:`suspctl.simulate_batch` to the metrics.

    Parameters
    ----------
    metrics : list of streaming metrics
        :class:`Rms`, :class:`Peak`, :class:`FirstPeak`, :class:`WeightedRms`,
        :class:`TyreLoadRatio` (bound here to the batch and ``t``).
    batch : suspctl.plants.PlantBatch
        The designs simulated (checks the output names).
    t : ndarray, shape (T,)
        Times [s].
    """

    def __init__(self, metrics, batch, t):
        metrics = list(metrics)
        if not metrics or not all(isinstance(m, _Metric) for m in metrics):
            raise TypeError("reduce must be a non-empty list of suspctl.streaming metrics "
                            "(Rms, Peak, FirstPeak, WeightedRms, TyreLoadRatio)")
        self.outputs = []
        for m in metrics:
            batch.output_index(m.output)  # unknown names fail here, listing the valid ones
            if m.output not in self.outputs:
                self.outputs.append(m.output)
        self.metrics = metrics
        self.t = t
        for m in metrics:
            m.bind(len(batch), t)
        self._col = [self.outputs.index(m.output) for m in metrics]
        self._buf = np.empty(0)

    def target(self, designs, s, e, shape):
        """A scratch array of ``shape`` (designs, outputs, e - s) for one tile.

        Parameters
        ----------
        designs : slice or ndarray of int
            Designs of the tile (unused: every tile shares one buffer).
        s, e : int
            First and one-past-last sample of the tile.
        shape : tuple of int
            (designs, outputs, samples).
        """
        size = int(np.prod(shape))
        if self._buf.size < size:
            self._buf = np.empty(size)
        return self._buf[:size].reshape(shape)

    def done(self, designs, s, e, tile):
        """Fold a finished tile into every metric.

        Parameters
        ----------
        designs : slice or ndarray of int
            Designs of the tile (rows of ``tile``).
        s, e : int
            First and one-past-last sample of the tile.
        tile : ndarray, shape (designs, outputs, e - s)
            The outputs of :attr:`outputs`, in SI units.
        """
        for m, c in zip(self.metrics, self._col):
            m.update(designs, s, e, tile[:, c])

    def result(self, final_state) -> ReducedResponse:
        """Every metric's result, as one :class:`ReducedResponse`.

        Parameters
        ----------
        final_state : ndarray, shape (N, n)
            State of every design at the last time.
        """
        out: dict = {}
        for m in self.metrics:
            r = m.result()
            clash = set(r) & set(out)
            if clash:
                raise ValueError(f"two metrics are named {sorted(clash)}: give name=")
            out.update(r)
        return ReducedResponse(self.t, out, final_state)
