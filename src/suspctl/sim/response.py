"""The results of a time simulation: :class:`Response` and :class:`BatchResponse`.

:class:`Response` holds one system, every signal by name; :class:`BatchResponse` holds N
systems, outputs of shape (N, p, T).

Moved verbatim from the former ``sim.py`` (issue 25); :mod:`suspctl.sim` re-exports
both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import unknown

__all__ = ["BatchResponse", "Response"]


@dataclass(frozen=True)
class Response:
    """Time response of one system: every output (and input) by name.

    Attributes
    ----------
    t : ndarray, shape (T,)
        Times [s].
    outputs : ndarray, shape (p, T)
    output_names : tuple of str
    inputs : ndarray, shape (m, T)
    input_names : tuple of str
    name : str
    final_state : ndarray
    """

    t: np.ndarray
    outputs: np.ndarray
    output_names: tuple
    inputs: np.ndarray
    input_names: tuple
    name: str = ""
    final_state: np.ndarray | None = None

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.output_names:
            return self.outputs[self.output_names.index(name)]
        if name in self.input_names:
            return self.inputs[self.input_names.index(name)]
        raise unknown("signal", name, self.output_names + self.input_names)

    def __contains__(self, name: str) -> bool:
        return name in self.output_names or name in self.input_names

    def __repr__(self) -> str:
        from ..display import response_repr

        return response_repr(self)

    def _repr_html_(self) -> str:
        from ..display import response_html

        return response_html(self)

    def plot(self, *outputs: str, ax=None, **kwargs):
        """Time histories of the named outputs (default: every output), one axis
        each (:func:`suspctl.plotting.plot_responses`); returns the Figure.

        Parameters
        ----------
        *outputs : str
            Output names to plot (none: all).
        ax : matplotlib Axes or sequence of Axes, optional
            Where to draw (default a new figure).
        **kwargs
            Passed on to :func:`suspctl.plotting.plot_response`.
        """
        from ..plotting import plot_response

        names = list(outputs) or list(self.output_names)
        return plot_response(self, names, ax=ax, **kwargs)

    def to_dataframe(self, inputs: bool = False):
        """Every output (and input if ``inputs``) as a column, indexed by ``t`` [s]
        (pandas is an optional extra).

        Parameters
        ----------
        inputs : bool
            Add the inputs as columns too.
        """
        from ..display import require_pandas

        pd = require_pandas()
        data = {n: self.outputs[k] for k, n in enumerate(self.output_names)}
        if inputs:
            data.update({n: self.inputs[k] for k, n in enumerate(self.input_names)})
        return pd.DataFrame(data, index=pd.Index(self.t, name="t"))

    def window(self, t0: float | None = None, t1: float | None = None) -> Response:
        """The part of the response with ``t0 <= t <= t1``.

        Parameters
        ----------
        t0, t1 : float, optional
            First and last time kept [s] (None: the start or the end).
        """
        keep = np.ones(self.t.shape, bool)
        if t0 is not None:
            keep &= self.t >= t0 - 1e-12
        if t1 is not None:
            keep &= self.t <= t1 + 1e-12
        return Response(self.t[keep], self.outputs[:, keep], self.output_names,
                        self.inputs[:, keep], self.input_names, self.name, None)


@dataclass(frozen=True)
class BatchResponse:
    """Time responses of N systems: ``outputs`` has shape (N, p, T).

    ``np.asarray(response)`` is ``outputs``; ``response["heave_acc"]`` is (N, T).

    Attributes
    ----------
    t : ndarray, shape (T,)
        Times [s].
    outputs : ndarray, shape (N, p, T)
        Every output of every design, in SI units.
    output_names : tuple of str
        Names of the p outputs, in order.
    final_state : ndarray, shape (N, n), optional
        State of every design at ``t[-1]``.
    """

    t: np.ndarray
    outputs: np.ndarray
    output_names: tuple
    final_state: np.ndarray | None = None

    def __array__(self, dtype=None, copy=None):
        return self.outputs if dtype is None else self.outputs.astype(dtype)

    def __len__(self) -> int:
        return self.outputs.shape[0]

    @property
    def shape(self) -> tuple:
        return self.outputs.shape

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.outputs[:, self.output_names.index(name)]
        except ValueError:
            raise unknown("output", name, self.output_names) from None
