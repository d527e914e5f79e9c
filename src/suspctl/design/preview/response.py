"""The response of a sampled preview controller: outputs plus the solver's record.

Shared by the preview LQR's sampled simulation (:func:`.lq.simulate_sampled`) and the
MPC (:mod:`.mpc`), so neither imports the other for it.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ...sim import Response

__all__ = ["MpcResponse"]


@dataclass(frozen=True)
class MpcResponse(Response):
    """A closed-loop MPC response: outputs at the samples plus the solver's record.

    Attributes
    ----------
    t : numpy.ndarray
        Times (T,) [s].
    outputs : numpy.ndarray
        Outputs (p, T).
    output_names : tuple of str
        Output names (plant outputs and forces; nonlinear car: its outputs).
    inputs : numpy.ndarray
        Road heights under the wheels (nr, T) [m].
    input_names : tuple of str
        Road input names.
    name : str
        Response name.
    final_state : numpy.ndarray or None
        Plant state at the end.
    solve_times : numpy.ndarray
        Wall-clock seconds of each step's QP update and solve (T,).
    cpu_times : numpy.ndarray
        The same in thread CPU seconds (T,).
    iterations : numpy.ndarray
        OSQP iterations per step (T,).
    events : list of dict
        Steps whose QP did not solve: ``{"t", "status", "applied", "fallback"}``.
    before_update : numpy.ndarray
        Outputs at each sample just before its force update (p, T), the left limits of
        the outputs a force step moves (accelerations): with them a peak between two
        steps of a run at a finer step than the samples is not missed (empty where not
        recorded).
    """

    solve_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cpu_times: np.ndarray = field(default_factory=lambda: np.zeros(0))
    iterations: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    events: list = field(default_factory=list)
    before_update: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))

    def solve_stats(self) -> dict:
        """Median and 99th percentile of the per-step solve time [s] (wall and thread
        CPU) and the event count."""
        st, ct = self.solve_times, self.cpu_times
        return {"median_s": float(np.median(st)), "p99_s": float(np.percentile(st, 99)),
                "max_s": float(st.max()), "cpu_median_s": float(np.median(ct)),
                "cpu_p99_s": float(np.percentile(ct, 99)), "events": len(self.events)}
