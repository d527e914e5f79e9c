"""Exact time simulation of linear plants, one at a time or whole batches at once.

Discretisation is exact for an input that is linear between samples (first-order
hold, ``method="foh"``, the default and what :func:`control.forced_response` does):
with ``dt`` the sample time,

    [x(k+1)]         [A dt  B dt  0] [   x(k)      ]
    [u(k+1)]  =  exp [ 0     0    I] [   u(k)      ]
    [  Δu  ]         [ 0     0    0] [u(k+1) - u(k)]

gives ``x(k+1) = Ad x(k) + Bd0 u(k) + Bd1 u(k+1)``.  ``method="zoh"`` holds the input
constant over each step instead (``x(k+1) = Ad x(k) + Bd u(k)``), as a sampled
controller would.

:func:`simulate_batch` discretises N plants with one stacked matrix exponential and
runs the recursion for all of them together.  The recursion is done in the modal
coordinates of ``Ad`` (eigenvectors of ``A``, eigenvalues ``exp(lam dt)``: each step is
one complex multiply-add per mode); where an eigenvector basis is ill-conditioned
(1-norm condition number >= 1e4, as near critical damping) it falls back to the dense
recursion.  The recursion only fills regressors ``[z, u]``; the outputs are BLAS
products ``y = [CV, D] [z; u]``.  With numba installed the compiled recursion runs one
design at a time (four modes in registers) and each time tile's outputs are one
product from regressors still in cache, written straight into the result (or an
``out=`` buffer); the pure-numpy route advances all designs of a chunk together, one
vector operation per sample, and tiles feed the products (or the streaming metrics).
Either way the result agrees with ``control.forced_response`` to rounding (tested to
1e-9 relative on every output; the two engines to 1e-12).

The package holds one job per module: :mod:`~suspctl.sim.discrete` (the time grid,
the exact discretisation and its recursions), :mod:`~suspctl.sim.batch` (the batched
simulator), :mod:`~suspctl.sim.sinks` (where each output tile goes),
:mod:`~suspctl.sim.response` (the result types) and :mod:`~suspctl.sim.single` (one
system on a road).  Every name is importable from ``suspctl.sim`` as before.
"""

from .batch import simulate_batch
from .discrete import check_time, discretise, time_vector
from .discrete import recursion_groups as recursion_groups  # streaming's weighting filter
from .response import BatchResponse, Response
from .single import MIN_FEATURE_SAMPLES as MIN_FEATURE_SAMPLES  # the bump-sampling rule
from .single import input_array, simulate

__all__ = [
    "BatchResponse",
    "Response",
    "discretise",
    "simulate",
    "simulate_batch",
    "time_vector",
    "check_time",
    "input_array",
]
