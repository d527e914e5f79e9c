"""Where :func:`suspctl.sim.simulate_batch` puts each output tile: the sink protocol
(``target(designs, s, e, shape)`` then ``done(designs, s, e, tile)``) and its sinks.

Moved verbatim from the former ``sim.py`` (issue 25).
"""

from __future__ import annotations

import numpy as np

__all__: list[str] = []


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
