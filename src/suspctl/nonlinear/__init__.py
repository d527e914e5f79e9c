"""The nonlinear car: tyre lift-off, travel stops and actuator limits on any plant.

The limits are tyre lift-off, travel stops, actuator saturation, rate limit and
bandwidth, and semi-active damper bounds -- for every plant, open loop or closed by any
suspctl design (:func:`simulate`, batched: :func:`simulate_batch`), with a ``solve_ivp``
reference (:func:`reference_simulate`) that the tests hold it to."""

from .limits import Limits, Stop
from .reference import reference_simulate
from .response import NonlinearBatchResponse, NonlinearResponse, crossing_times, negative_time
from .simulate import DIVERGENCE_LIMIT, simulate, simulate_batch
from .system import NonlinearSystem, assemble, static_tyre_loads

__all__ = [
                       "DIVERGENCE_LIMIT",
                       "Limits",
                       "NonlinearBatchResponse",
                       "NonlinearResponse",
                       "NonlinearSystem",
                       "Stop",
                       "assemble",
                       "crossing_times",
                       "negative_time",
                       "reference_simulate",
                       "simulate",
                       "simulate_batch",
                       "static_tyre_loads",
]
