"""The batched simulator: N plants of one structure in one vectorised pass.

:func:`simulate_batch` runs design chunk by design chunk and time tile by time tile.

Moved verbatim from the former ``sim.py`` (issue 25); :mod:`suspctl.sim` re-exports
:func:`simulate_batch`.
"""

from __future__ import annotations

import numpy as np

from .. import _kernels
from ..errors import MissingDependencyError
from ..plants.batch import as_batch
from .discrete import _check_time, discretise, recursion_groups
from .response import BatchResponse
from .sinks import _ArraySink

__all__ = ["simulate_batch"]

# designs discretised and simulated together, and the regressor buffer of one time
# tile: measured (CPU time, N = 1000 full cars) the compiled kernel likes small chunks
# that stay in cache, the numpy loop long ones (fewer interpreted steps per design)
_CHUNK = {"numba": 128, "numpy": 1024}
_TILE_BYTES = {"numba": 4 * 2**20, "numpy": 8 * 2**20}
# regressors of ONE design when the compiled kernel writes straight into an output
# array: a tile that stays in the core's L2 cache while BLAS reads it (measured 25-30 %
# faster than tiles of many designs, whose regressors fall out to L3)
_DESIGN_TILE_BYTES = 2**20


def _resolve_engine(engine: str) -> str:
    if engine not in ("auto", "numba", "numpy"):
        raise ValueError(f"engine = {engine!r}: must be 'auto' (numba when installed), "
                         "'numba' or 'numpy'")
    if engine == "numba" and not _kernels.HAVE_NUMBA:
        raise MissingDependencyError("engine='numba' needs the numba package: "
                                     "python3 -m pip install numba (or use engine='numpy')")
    if engine == "auto":
        return "numba" if _kernels.HAVE_NUMBA else "numpy"
    return engine


def _design_by_design(grp, u, shared, designs, out, Z):
    """The compiled modal recursion one design at a time, each time tile's outputs one
    BLAS product ``out[i, :, s:e] = W_i Z_i`` from regressors still in cache; returns
    the (possibly grown) regressor buffer ``Z``."""
    T = u.shape[-1]
    K = grp.W.shape[2]
    L = int(max(16, min(T, _DESIGN_TILE_BYTES // (8 * K))))
    if Z is None or Z.size < L * K:
        Z = np.empty(L * K)
    Zt = Z[:L * K].reshape(1, K, L)
    for d, i in enumerate(designs):
        one = slice(d, d + 1)
        lam, G0, G1, state = grp.lam[one], grp.G0[one], grp.G1[one], grp.state[one]
        u_prev = None
        for s in range(0, T, L):
            e = min(T, s + L)
            ut = u[None, :, s:e] if shared else u[i:i + 1, :, s:e]
            _kernels.modal_numba(lam, G0, G1, ut, u_prev, s > 0, state, Zt, e - s)
            np.matmul(grp.W[d], Zt[0, :, :e - s], out=out[i, :, s:e])
            u_prev = ut[:, :, -1]
    return Z


def _run(A, B, C, D, u, x0, dt, method, engine, sink, chunk) -> np.ndarray:
    """Discretise and simulate design chunk by design chunk, time tile by time tile,
    handing each output tile (designs, p, samples) to ``sink``; returns final states."""
    N, n = A.shape[:2]
    T = u.shape[-1]
    shared = u.ndim == 2
    if shared:  # inputs that stay zero contribute nothing: drop them (exact)
        active = np.flatnonzero(np.any(u != 0, axis=1))
        if active.size < u.shape[0]:
            u, B, D = u[active], B[..., active], D[..., active]
    p = C.shape[1]
    x_final = np.empty((N, n))
    Z = None
    for a in range(0, N, chunk):
        b = min(N, a + chunk)
        Ad, Bd0, Bd1 = discretise(A[a:b], B[a:b], dt, method)
        for sel, grp in recursion_groups(A[a:b], dt, Ad, Bd0, Bd1, C[a:b], D[a:b], x0[a:b]):
            glob = slice(a + sel.start, a + sel.stop) if isinstance(sel, slice) else a + sel
            Ng, K = grp.W.shape[0], grp.W.shape[2]
            if engine == "numba" and not grp.dense and isinstance(sink, _ArraySink):
                Z = _design_by_design(grp, u, shared, np.arange(N)[glob], sink.out, Z)
                x_final[glob] = grp.final_state()
                continue
            L = int(max(16, min(T, _TILE_BYTES[engine] // max(1, 8 * Ng * K))))
            if Z is None or Z.size < L * Ng * K:  # one buffer, reused: no fresh pages
                Z = np.empty(L * Ng * K)
            u_prev = None
            for s in range(0, T, L):
                e = min(T, s + L)
                nb = e - s
                ut = u[None, :, s:e] if shared else u[glob, :, s:e]
                Zop = grp.advance(engine, ut, u_prev, s > 0, Z, L, nb)
                tile = sink.target(glob, s, e, (Ng, p, nb))
                np.matmul(grp.W, Zop, out=tile)
                sink.done(glob, s, e, tile)
                u_prev = ut[:, :, -1]
            x_final[glob] = grp.final_state()
    return x_final


def simulate_batch(plants, t, u, x0=None, method: str = "foh",
                   outputs: list[str] | None = None, *, out: np.ndarray | None = None,
                   reduce=None, engine: str = "auto", chunk: int | None = None):
    """Simulate N plants of identical structure in one vectorised pass.

    Parameters
    ----------
    plants : PlantBatch or list of control.StateSpace
        Same inputs, outputs and number of states.
    t : array_like, shape (T,)
        Evenly spaced times [s].
    u : array_like, shape (m, T) or (N, m, T)
        Inputs in the plants' input order, shared by all or one set per plant.
    x0 : array_like, shape (n,) or (N, n), optional
        Initial states (default zero).
    method : {"foh", "zoh"}
        Input interpolation between samples (``"foh"`` as ``forced_response``).
    outputs : list of str, optional
        Compute only these outputs (saves memory and time on large batches).
    out : ndarray, shape (N, p, T), float64, optional
        Write the outputs here instead of into a new array (reusing one buffer
        across calls saves the first touch of fresh memory, 0.4-2.5 s per GiB).
    reduce : list of streaming metrics, optional
        Per-design metrics (:class:`suspctl.streaming.Rms`, ``Peak``, ``FirstPeak``,
        ``WeightedRms``, ``TyreLoadRatio``) computed tile by tile, without ever
        holding N x p x T outputs; returns a :class:`suspctl.streaming.ReducedResponse`.
    engine : {"auto", "numba", "numpy"}
        Recursion kernel: numba when installed (``"auto"``), or pure numpy; both
        give the same result to rounding.
    chunk : int, optional
        Designs discretised and simulated together (memory ~ chunk; default 128
        with numba, 1024 with numpy).

    Returns
    -------
    BatchResponse or streaming.ReducedResponse
        ``outputs`` of shape (N, p, T) (``out`` itself when given).

    Raises
    ------
    suspctl.errors.SimulationDivergedError
        When a design's final state is not finite (it diverged: inf/NaN never stay
        finite in the linear recursion, so the final state tells).
    suspctl.errors.TooLargeError
        When the outputs asked for cannot fit in memory (see
        :data:`MAX_OUTPUT_BYTES`), before anything is allocated.
    """
    batch = as_batch(plants)
    t, dt = _check_time(t)
    N, n = len(batch), batch.nstates
    m = len(batch.inputs)
    u = np.asarray(u, dtype=float)
    if u.ndim == 1 and m == 1:
        u = u[None, :]
    if u.shape not in ((m, t.size), (N, m, t.size)):
        raise ValueError(
            f"u must have shape ({m}, {t.size}) or ({N}, {m}, {t.size}) for inputs "
            f"{list(batch.inputs)}, got {u.shape}"
        )
    if not np.all(np.isfinite(u)):
        raise ValueError("u contains NaN or infinite values")
    if x0 is None:
        x0 = np.zeros((N, n))
    else:
        x0 = np.asarray(x0, dtype=float)
        if x0.shape not in ((n,), (N, n)):
            raise ValueError(f"x0 must have shape ({n},) or ({N}, {n}) for the states "
                             f"{list(batch.states)}, got {x0.shape}")
        if not np.all(np.isfinite(x0)):
            raise ValueError("x0 contains NaN or infinite values")
        x0 = np.broadcast_to(x0, (N, n)).copy()
    engine = _resolve_engine(engine)
    if chunk is None:
        chunk = _CHUNK[engine]
    if not (isinstance(chunk, (int, np.integer)) and chunk >= 1):
        raise ValueError(f"chunk = {chunk!r}: must be an integer >= 1 (designs per chunk)")
    if reduce is not None:
        if out is not None or outputs is not None:
            raise ValueError("reduce= computes its own outputs: give no out= or outputs=")
        from .sinks import ReduceSink

        sink = ReduceSink(reduce, batch, t)
        idx = [batch.output_index(o) for o in sink.outputs]
        xf = _run(batch.A, batch.B, batch.C[:, idx], batch.D[:, idx], u, x0, dt, method,
                  engine, sink, int(chunk))
        _check_finite(t, None, (), xf, tuple(batch.states), "simulate_batch")
        return sink.result(xf)
    C, D, names = batch.C, batch.D, batch.outputs
    if outputs is not None:
        idx = [batch.output_index(o) for o in outputs]
        C, D, names = C[:, idx], D[:, idx], tuple(outputs)
    shape = (N, len(names), t.size)
    if out is None:
        from ..memory import check_fits

        check_fits(8.0 * N * len(names) * t.size,
                   f"simulate_batch of {N} designs x {len(names)} outputs x {t.size} times",
                   "Stream per-design metrics with reduce= (suspctl.streaming: Rms, Peak, "
                   "...), ask only the outputs= you need, simulate the designs in chunks "
                   "(a slice of the batch at a time, reusing one out= buffer), or spread "
                   "them over a Dask scheduler (suspctl.robustness.run_chunks).")
        out = np.empty(shape)
    elif not (isinstance(out, np.ndarray) and out.shape == shape and out.dtype == np.float64
              and out.flags.writeable):
        raise ValueError(f"out must be a writeable float64 array of shape {shape} (designs, "
                         f"outputs, times), got {getattr(out, 'dtype', type(out).__name__)} "
                         f"{getattr(out, 'shape', '')}")
    xf = _run(batch.A, batch.B, C, D, u, x0, dt, method, engine, _ArraySink(out), int(chunk))
    _check_finite(t, out, tuple(names), xf, tuple(batch.states), "simulate_batch")
    return BatchResponse(t, out, tuple(names), xf)


def _check_finite(t, outputs, names, xf, states, what: str) -> None:
    """:class:`SimulationDivergedError` naming the first non-finite time and signal.

    ``xf`` (N, n) is the final state of each design (inf/NaN never become finite again
    in the linear recursion, so it tells which designs diverged); ``outputs`` (N, p, T)
    of those designs, when kept, tell when and in which output."""
    from ..errors import SimulationDivergedError

    fix = ("the system is unstable or its parameters are extreme; check its poles "
           "(suspctl.analysis.modes) or shorten the window")
    xf = np.atleast_2d(xf)
    bad_designs = np.flatnonzero(~np.all(np.isfinite(xf), axis=1))
    if bad_designs.size == 0:
        return
    j = int(bad_designs[0])
    design = f" design {j} (of {xf.shape[0]})" if xf.shape[0] > 1 else ""
    if outputs is not None:
        bad = ~np.isfinite(outputs[j])
        if bad.any():
            k = int(np.argmax(bad.any(axis=0)))
            name = names[int(np.flatnonzero(bad[:, k])[0])]
            raise SimulationDivergedError(
                f"{what}:{design} output {name!r} is not finite from t = {t[k]:.6g} s (the "
                f"response grew beyond float64): {fix}")
    i = int(np.flatnonzero(~np.isfinite(xf[j]))[0])
    raise SimulationDivergedError(
        f"{what}:{design} state {states[i]!r} is not finite at t = {t[-1]:.6g} s (the "
        f"response grew beyond float64): {fix}")
